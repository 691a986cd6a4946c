# Runs `autorig rig MESH --motion MOTION -o OUT`, then the validator and the three.js
# check (which requires the animation to play with finite, moving vertices).
include(${CMAKE_CURRENT_LIST_DIR}/run_checked.cmake)
require_npm_packages()
file(REMOVE ${OUT})
run_checked("autorig rig exited with an error" ${CLI} rig ${MESH} --motion ${MOTION} -o ${OUT} -q)
check_gltf(${OUT} ANIMATED)
