# JavaScript checks of the glTF files autorig writes: the Khronos glTF-Validator and
# three.js skinning (GLTFLoader under Node). Needs node and npm; the two packages are
# installed into the build tree with `npm ci` from the pinned package-lock.json.
find_program(AUTORIG_NODE node)
find_program(AUTORIG_NPM npm)
if(NOT AUTORIG_NODE OR NOT AUTORIG_NPM)
  message(STATUS "node/npm not found: skipping the glTF JavaScript checks")
  return()
endif()
# A registry that cannot be reached makes js:npm_install a skip that names the registry, and
# every check that needs its packages skips with that line (npm_install.cmake); proved here
# against a local port where nothing listens.
set(AUTORIG_JS_UNREACHABLE ${CMAKE_CURRENT_BINARY_DIR}/npm_unreachable)
configure_file(package.json ${AUTORIG_JS_UNREACHABLE}/package.json COPYONLY)
configure_file(package-lock.json ${AUTORIG_JS_UNREACHABLE}/package-lock.json COPYONLY)
add_test(NAME js:npm_unreachable_registry_skips
  COMMAND ${CMAKE_COMMAND} -DNPM=${AUTORIG_NPM} -DPREFIX=${AUTORIG_JS_UNREACHABLE}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/npm_install.cmake)
set_tests_properties(js:npm_unreachable_registry_skips PROPERTIES
  ENVIRONMENT "npm_config_registry=http://127.0.0.1:9/"
  PASS_REGULAR_EXPRESSION "skipped: npm registry http://127.0.0.1:9/ cannot be reached \\(npm ping: [^)]+\\)"
  TIMEOUT 120)

# Every check here reads third-party files (characters, Pinocchio meshes, motions).
foreach(folder characters pinocchio anim motion)
  if(NOT IS_DIRECTORY ${AUTORIG_SHARED_DATA_DIR}/${folder})
    message(STATUS "${AUTORIG_SHARED_DATA_DIR}/${folder} not found: skipping the glTF JavaScript checks")
    return()
  endif()
endforeach()
set(AUTORIG_JS_DATA ${AUTORIG_SHARED_DATA_DIR})

set(AUTORIG_JS_PREFIX ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(AUTORIG_JS_OUT ${CMAKE_CURRENT_BINARY_DIR}/files)

# Small program writing the test files from the artist rigs of the shared characters.
add_executable(make_gltf_test_files make_test_files.cpp)
target_link_libraries(make_gltf_test_files PRIVATE autorig::autorig nlohmann_json::nlohmann_json)
target_compile_definitions(make_gltf_test_files PRIVATE AUTORIG_SHARED_DATA_DIR="${AUTORIG_JS_DATA}")

# Fixtures: npm packages, then the files; each check requires both. `npm ci --prefix`
# reads the lock file from the prefix, so both manifests are copied there. Without the
# registry, js:npm_install and the checks needing it are skipped (npm_install.cmake).
configure_file(package.json ${AUTORIG_JS_PREFIX}/package.json COPYONLY)
configure_file(package-lock.json ${AUTORIG_JS_PREFIX}/package-lock.json COPYONLY)
add_test(NAME js:npm_install
  COMMAND ${CMAKE_COMMAND} -DNPM=${AUTORIG_NPM} -DPREFIX=${AUTORIG_JS_PREFIX}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/npm_install.cmake)
set_tests_properties(js:npm_install PROPERTIES FIXTURES_SETUP autorig_npm TIMEOUT 600
                     SKIP_REGULAR_EXPRESSION "skipped: npm registry")

add_test(NAME js:make_files COMMAND make_gltf_test_files ${AUTORIG_JS_OUT})
set_tests_properties(js:make_files PROPERTIES FIXTURES_SETUP autorig_gltf_files TIMEOUT 300)

set(AUTORIG_JS_FILES
  ${AUTORIG_JS_OUT}/cesiumman.glb ${AUTORIG_JS_OUT}/brainstem.glb ${AUTORIG_JS_OUT}/riggedfigure.glb
  ${AUTORIG_JS_OUT}/fox.glb ${AUTORIG_JS_OUT}/cesiumman_zup.glb ${AUTORIG_JS_OUT}/cesiumman_7influences.glb
  ${AUTORIG_JS_OUT}/cesiumman_animated.glb ${AUTORIG_JS_OUT}/riggedfigure_319joints.glb
  ${AUTORIG_JS_OUT}/cesiumman_ground.glb)

add_test(NAME js:validate
  COMMAND ${AUTORIG_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/validate.mjs ${AUTORIG_JS_FILES}
          ${AUTORIG_JS_OUT}/riggedfigure.gltf ${AUTORIG_JS_OUT}/riggedfigure_materials.glb)
add_test(NAME js:skin_check
  COMMAND ${AUTORIG_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/skin_check.mjs ${AUTORIG_JS_FILES} ${AUTORIG_JS_OUT}/riggedfigure.gltf)
set_tests_properties(js:validate js:skin_check PROPERTIES
  FIXTURES_REQUIRED "autorig_npm;autorig_gltf_files"
  SKIP_REGULAR_EXPRESSION "skipped: npm registry"
  ENVIRONMENT "AUTORIG_NODE_PREFIX=${AUTORIG_JS_PREFIX}"
  TIMEOUT 600)

# The CLI end to end (issue 6): rig a Pinocchio demo mesh with walk.txt, then check it.
add_test(NAME js:cli_rig_walk
  COMMAND ${CMAKE_COMMAND}
          -DCLI=$<TARGET_FILE:autorig_cli> -DNODE=${AUTORIG_NODE}
          -DMESH=${AUTORIG_JS_DATA}/pinocchio/meshes/test.obj
          -DMOTION=${AUTORIG_JS_DATA}/pinocchio/motions/walk.txt
          -DOUT=${AUTORIG_JS_OUT}/cli_test_walk.glb
          -DSCRIPTS=${CMAKE_CURRENT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_rig_walk.cmake)
set_tests_properties(js:cli_rig_walk PROPERTIES
  FIXTURES_REQUIRED autorig_npm
  SKIP_REGULAR_EXPRESSION "skipped: npm registry"
  ENVIRONMENT "AUTORIG_NODE_PREFIX=${AUTORIG_JS_PREFIX}"
  TIMEOUT 900)

# Every shared character and Pinocchio demo mesh rigged by the CLI, and a
# from-animation output, through the validator and three.js (issues 6 and 9).
file(GLOB AUTORIG_DEMO_MESHES ${AUTORIG_JS_DATA}/pinocchio/meshes/*.obj)
set(AUTORIG_RIG_ALL_MESHES
  ${AUTORIG_JS_DATA}/characters/cesiumman.obj ${AUTORIG_JS_DATA}/characters/brainstem.obj
  ${AUTORIG_JS_DATA}/characters/riggedfigure.obj ${AUTORIG_JS_DATA}/characters/fox.obj
  ${AUTORIG_DEMO_MESHES})
string(REPLACE ";" "|" AUTORIG_RIG_ALL_ARG "${AUTORIG_RIG_ALL_MESHES}")
add_test(NAME js:cli_rig_all
  COMMAND ${CMAKE_COMMAND}
          -DCLI=$<TARGET_FILE:autorig_cli> -DNODE=${AUTORIG_NODE}
          "-DMESHES=${AUTORIG_RIG_ALL_ARG}"
          "-DFRAMES=${AUTORIG_JS_DATA}/anim/cragl-cylinder/*.obj"
          -DOUTDIR=${AUTORIG_JS_OUT}/rig_all
          -DSCRIPTS=${CMAKE_CURRENT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_rig_all.cmake)
set_tests_properties(js:cli_rig_all PROPERTIES
  FIXTURES_REQUIRED autorig_npm
  SKIP_REGULAR_EXPRESSION "skipped: npm registry"
  ENVIRONMENT "AUTORIG_NODE_PREFIX=${AUTORIG_JS_PREFIX}"
  LABELS slow
  TIMEOUT 900)

# Every shared character's original file (FBX, COLLADA, glTF) and the characters of Debian's
# assimp-testmodels (X, B3D, IQM, MD5, MDL, 3DS, FBX, COLLADA and OBJ+MTL with textures) rigged by the CLI
# with default options, through the validator and three.js (issue 30).
file(GLOB AUTORIG_ORIGINALS ${AUTORIG_JS_DATA}/characters/*.orig.*)
set(AUTORIG_ASSIMP_MODELS /usr/share/assimp/models)
if(IS_DIRECTORY ${AUTORIG_ASSIMP_MODELS})
  foreach(m OBJ/spider.obj FBX/spider.fbx Collada/human.zae Collada/duck.dae X/Testwuson.X X/BCN_Epileptic.X B3D/WusonBlitz.b3d
            IQM/mrfixit.iqm MD5/SimpleCube.md5mesh "MDL/MDL (HL1)/man.mdl" 3DS/test1.3ds)
    list(APPEND AUTORIG_ORIGINALS "${AUTORIG_ASSIMP_MODELS}/${m}")
  endforeach()
else()
  message(STATUS "${AUTORIG_ASSIMP_MODELS} not found (assimp-testmodels): js:cli_rig_originals rigs the shared originals only")
endif()
string(REPLACE ";" "|" AUTORIG_ORIGINALS_ARG "${AUTORIG_ORIGINALS}")
add_test(NAME js:cli_rig_originals
  COMMAND ${CMAKE_COMMAND}
          -DCLI=$<TARGET_FILE:autorig_cli> -DNODE=${AUTORIG_NODE}
          "-DMESHES=${AUTORIG_ORIGINALS_ARG}"
          -DOUTDIR=${AUTORIG_JS_OUT}/rig_originals
          -DSCRIPTS=${CMAKE_CURRENT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_rig_all.cmake)
set_tests_properties(js:cli_rig_originals PROPERTIES
  FIXTURES_REQUIRED autorig_npm
  SKIP_REGULAR_EXPRESSION "skipped: npm registry"
  ENVIRONMENT "AUTORIG_NODE_PREFIX=${AUTORIG_JS_PREFIX}"
  LABELS slow
  TIMEOUT 900)

# The automatic skeleton end to end (issue 10): rig a shared character with --skeleton auto, then check it.
add_test(NAME js:cli_rig_auto
  COMMAND ${CMAKE_COMMAND}
          -DCLI=$<TARGET_FILE:autorig_cli> -DNODE=${AUTORIG_NODE}
          -DMESH=${AUTORIG_JS_DATA}/characters/cesiumman.obj
          -DOUT=${AUTORIG_JS_OUT}/cli_test_auto.glb
          -DSCRIPTS=${CMAKE_CURRENT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_rig_auto.cmake)
set_tests_properties(js:cli_rig_auto PROPERTIES
  FIXTURES_REQUIRED autorig_npm
  SKIP_REGULAR_EXPRESSION "skipped: npm registry"
  ENVIRONMENT "AUTORIG_NODE_PREFIX=${AUTORIG_JS_PREFIX}"
  TIMEOUT 900)

# Blender's glTF importer (optional: only when a `blender` executable exists).
find_program(AUTORIG_BLENDER blender)
if(AUTORIG_BLENDER)
  add_test(NAME blender:import
    COMMAND ${AUTORIG_BLENDER} -b --factory-startup --python ${CMAKE_CURRENT_SOURCE_DIR}/../blender_check.py --
            ${AUTORIG_JS_OUT}/cesiumman.glb ${AUTORIG_JS_OUT}/fox.glb ${AUTORIG_JS_OUT}/cesiumman_animated.glb
            ${AUTORIG_JS_OUT}/riggedfigure.gltf)
  set_tests_properties(blender:import PROPERTIES FIXTURES_REQUIRED autorig_gltf_files TIMEOUT 600)
else()
  message(STATUS "blender not found: skipping the Blender import check (tests/blender_check.py)")
endif()

# The CLI with broken motion files: exit 2, no output file (issue 6).
add_test(NAME js:cli_rig_bad_motion
  COMMAND ${CMAKE_COMMAND}
          -DCLI=$<TARGET_FILE:autorig_cli>
          -DMESH=${AUTORIG_JS_DATA}/pinocchio/meshes/test.obj
          -DBVH=${AUTORIG_JS_DATA}/motion/cmu1_jumping_jacks.bvh
          -DWORK=${AUTORIG_JS_OUT}/bad_motion
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_rig_bad_motion.cmake)
set_tests_properties(js:cli_rig_bad_motion PROPERTIES TIMEOUT 600)
