# Rigs every shared character (raw OBJ) and every Pinocchio demo mesh with `autorig rig`
# and default options, rigs the CraGL cylinder with `autorig from-animation`, then runs
# the validator and the three.js check over all the files written (issues 6 and 9).
# MESHES: |-separated mesh paths, FRAMES: a frame pattern (optional), OUTDIR: where files go.
include(${CMAKE_CURRENT_LIST_DIR}/run_checked.cmake)
require_npm_packages()
file(MAKE_DIRECTORY ${OUTDIR})
string(REPLACE "|" ";" MESHES "${MESHES}")
set(outputs)
foreach(mesh ${MESHES})
  get_filename_component(name ${mesh} NAME)
  string(REGEX REPLACE "[^A-Za-z0-9_.-]" "_" name "${name}")
  set(out ${OUTDIR}/rig_${name}.glb)
  file(REMOVE ${out})
  run_checked("autorig rig ${mesh} exited with an error" ${CLI} rig ${mesh} -o ${out} -q)
  list(APPEND outputs ${out})
endforeach()
check_gltf(${outputs})
if(FRAMES)
  set(anim ${OUTDIR}/from_animation_cylinder.glb)
  file(REMOVE ${anim})
  run_checked("autorig from-animation exited with an error" ${CLI} from-animation --frames ${FRAMES} -o ${anim} -q)
  check_gltf(${anim} ANIMATED)
endif()
