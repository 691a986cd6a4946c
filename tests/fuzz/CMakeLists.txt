# libFuzzer targets (clang only): configure with the "fuzz" preset or
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DAUTORIG_FUZZ=ON -DAUTORIG_BUILD_TESTS=OFF -DAUTORIG_BUILD_BENCH=OFF
# Each target links a small library of just the parsers it exercises, compiled with
# coverage instrumentation, ASan and UBSan, so building a target does not build the
# whole rigging pipeline.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "AUTORIG_FUZZ needs clang (CXX=clang++)")
endif()

set(AUTORIG_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
set(src ${PROJECT_SOURCE_DIR}/src)
# One small library per parser group, so building one target builds only what it needs.
function(autorig_fuzz_lib name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/include)
  target_compile_definitions(${name} PUBLIC AUTORIG_VERSION="${PROJECT_VERSION}" PRIVATE _USE_MATH_DEFINES)
  target_compile_options(${name} PRIVATE ${AUTORIG_FUZZ_FLAGS})
  target_link_libraries(${name} PUBLIC Eigen3::Eigen Threads::Threads
    PRIVATE OpenMeshCore TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
endfunction()
autorig_fuzz_lib(autorig_fuzz_core ${src}/core/file_util.cpp)
autorig_fuzz_lib(autorig_fuzz_skeleton ${src}/io/skeleton_io.cpp ${src}/core/skeleton.cpp)
autorig_fuzz_lib(autorig_fuzz_motion ${src}/io/motion.cpp)
autorig_fuzz_lib(autorig_fuzz_mesh ${src}/io/mesh_io.cpp ${src}/io/gltf_document.cpp)
autorig_fuzz_lib(autorig_fuzz_gltf ${src}/io/gltf_export.cpp ${src}/core/frame.cpp ${src}/core/types.cpp)
# The rigged-glTF reader reads through gltf_document.cpp, which autorig_fuzz_mesh holds.
target_link_libraries(autorig_fuzz_gltf PUBLIC autorig_fuzz_mesh)

function(autorig_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE ${AUTORIG_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARGN} autorig_fuzz_core)
endfunction()
autorig_fuzz_target(fuzz_skeleton autorig_fuzz_skeleton)
autorig_fuzz_target(fuzz_motion autorig_fuzz_motion)
autorig_fuzz_target(fuzz_mesh autorig_fuzz_mesh)
autorig_fuzz_target(fuzz_obj autorig_fuzz_mesh) # autorig's OBJ reader against OpenMesh's
autorig_fuzz_target(fuzz_gltf autorig_fuzz_gltf autorig_fuzz_mesh autorig_fuzz_skeleton)
