# Runs `autorig rig MESH --skeleton auto -o OUT` (the automatic skeleton, issue 10), then
# the Khronos validator and the three.js skinning check on the file it wrote.
include(${CMAKE_CURRENT_LIST_DIR}/run_checked.cmake)
require_npm_packages()
get_filename_component(out_dir ${OUT} DIRECTORY)
file(MAKE_DIRECTORY ${out_dir})
file(REMOVE ${OUT})
run_checked("autorig rig --skeleton auto exited with an error" ${CLI} rig ${MESH} --skeleton auto -o ${OUT} -q)
check_gltf(${OUT})
