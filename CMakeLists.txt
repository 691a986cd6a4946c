cmake_minimum_required(VERSION 3.20)
project(autorig VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(AUTORIG_BUILD_TESTS "Build the test suite" ON)
option(AUTORIG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AUTORIG_FUZZ "Build libFuzzer targets (clang only)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# Assimp reads FBX, COLLADA and the older game formats (docs/dependencies.md).
find_package(assimp 5.2 REQUIRED)

if(AUTORIG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

set(AUTORIG_WARNINGS -Wall -Wextra -Wpedantic -Wno-unused-parameter)

# One library: every stage is one src/<folder>/<stage>.cpp (picked up automatically); the
# folders are the pipeline's layers (docs/pipeline.md), src/cli/ is the executable.
file(GLOB AUTORIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*/*.cpp)
list(FILTER AUTORIG_SOURCES EXCLUDE REGEX "/src/cli/")
add_library(autorig STATIC ${AUTORIG_SOURCES})
if(AUTORIG_SANITIZE)
  # Third-party code: stb_image_write's JPEG encoder shifts negative values left (defined in
  # C++20, arithmetic on every compiler); the check stays on everywhere else.
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/tools/preview_encode.cpp PROPERTIES
    COMPILE_OPTIONS "-fno-sanitize=shift-base")
endif()
add_library(autorig::autorig ALIAS autorig)
target_include_directories(autorig PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_compile_definitions(autorig PUBLIC AUTORIG_VERSION="${PROJECT_VERSION}"
  PRIVATE _USE_MATH_DEFINES)
target_compile_options(autorig PRIVATE ${AUTORIG_WARNINGS})
# OpenMesh's exported targets carry no include path on Debian; it lives in /usr/include.
target_link_libraries(autorig
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE OpenMeshCore TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json assimp::assimp)
set_target_properties(autorig PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The command-line tool: one file per subcommand under src/cli/.
file(GLOB AUTORIG_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cpp)
add_executable(autorig_cli ${AUTORIG_CLI_SOURCES})
set_target_properties(autorig_cli PROPERTIES OUTPUT_NAME autorig)
target_compile_options(autorig_cli PRIVATE ${AUTORIG_WARNINGS})
target_link_libraries(autorig_cli PRIVATE autorig::autorig CLI11::CLI11 nlohmann_json::nlohmann_json)

install(TARGETS autorig_cli RUNTIME DESTINATION bin)

# Third-party meshes, rigs and motions are never in the repository: the tests and benchmarks
# read them from here (tests without them are skipped).
get_filename_component(AUTORIG_SHARED_DATA_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(AUTORIG_SHARED_DATA_DIR "${AUTORIG_SHARED_DATA_DEFAULT}" CACHE PATH "Folder of the shared third-party data")

if(AUTORIG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(AUTORIG_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Benchmarks: bench/*.cpp are small programs the bench/ scripts run; never part of ctest.
option(AUTORIG_BUILD_BENCH "Build benchmark programs" ON)
if(AUTORIG_BUILD_BENCH)
  file(GLOB AUTORIG_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  foreach(src ${AUTORIG_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE autorig::autorig nlohmann_json::nlohmann_json)
    target_compile_definitions(${name} PRIVATE AUTORIG_SHARED_DATA_DIR="${AUTORIG_SHARED_DATA_DIR}")
  endforeach()
endif()
