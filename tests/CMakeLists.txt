find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(autorig_test_main OBJECT catch_main.cpp)
target_link_libraries(autorig_test_main PUBLIC Catch2::Catch2 autorig::autorig)

# Paths the tests read from and write to: data/ holds only files the project wrote; the
# third-party ones are in AUTORIG_SHARED_DATA_DIR (test_util.h: shared_data, require_shared).
set(AUTORIG_TEST_DEFS
  AUTORIG_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  AUTORIG_SHARED_DATA_DIR="${AUTORIG_SHARED_DATA_DIR}"
  AUTORIG_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  AUTORIG_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/out"
  AUTORIG_CLI="$<TARGET_FILE:autorig_cli>")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/out)

# Tests that rig many whole files through the CLI: labelled "slow" (`ctest -LE slow` for a
# quick local run); both .ci/run suites, Release and ASan, run them.
set(AUTORIG_SLOW_TESTS test_batch test_rig_cli)
# Tests that time how fast the program reacts (a signal): run alone, so that no other test
# takes the cores they measure on.
set(AUTORIG_TIMED_TESTS test_interrupt)

# Every tests/<folder>/test_<name>.cpp is one executable; each TEST_CASE is one ctest entry.
# `--warn NoTests` makes an entry whose filter matches no test case fail instead of
# passing with nothing run (a ';' in a test name once split ten entries that way).
file(GLOB AUTORIG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
foreach(src ${AUTORIG_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} $<TARGET_OBJECTS:autorig_test_main>)
  target_link_libraries(${name} PRIVATE Catch2::Catch2 autorig::autorig nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ${AUTORIG_TEST_DEFS})
  add_dependencies(${name} autorig_cli)
  if(name IN_LIST AUTORIG_TIMED_TESTS)
    catch_discover_tests(${name} TEST_PREFIX "${name}:" EXTRA_ARGS --warn NoTests PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
                         SKIP_REGULAR_EXPRESSION "skipped: shared data")
  elseif(name IN_LIST AUTORIG_SLOW_TESTS)
    catch_discover_tests(${name} TEST_PREFIX "${name}:" EXTRA_ARGS --warn NoTests PROPERTIES TIMEOUT 600 LABELS slow
                         SKIP_REGULAR_EXPRESSION "skipped: shared data")
  else()
    catch_discover_tests(${name} TEST_PREFIX "${name}:" EXTRA_ARGS --warn NoTests PROPERTIES TIMEOUT 300
                         SKIP_REGULAR_EXPRESSION "skipped: shared data")
  endif()
endforeach()

# JavaScript checks of written glTF files (Khronos validator, three.js), when node exists.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/js/CMakeLists.txt)
  add_subdirectory(js)
endif()

# The include graph runs one way between the library's layers (tests/layers/check_layers.cmake);
# the other entries prove the check rejects a tree with an include that runs back up and a
# CLI source that reaches into a stage.
add_test(NAME layers:one_way COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.cmake)
add_test(NAME layers:rejects_upward_include COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/layers/upward
         -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.cmake)
set_tests_properties(layers:rejects_upward_include PROPERTIES
  PASS_REGULAR_EXPRESSION "layer violation: include/autorig/core/upward.h \\(core\\) includes embed/")
add_test(NAME layers:cli_reaches_no_stage COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/layers/upward
         -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.cmake)
set_tests_properties(layers:cli_reaches_no_stage PROPERTIES
  PASS_REGULAR_EXPRESSION "layer violation: src/cli/reach.cpp \\(cli\\) includes field/")

# Layout: every C++ file as .clang-format says. Major versions of clang-format lay code out
# differently, so only Debian 12's (14) is trusted; with another the check is not registered.
find_program(AUTORIG_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(AUTORIG_CLANG_FORMAT)
  execute_process(COMMAND ${AUTORIG_CLANG_FORMAT} --version OUTPUT_VARIABLE clang_format_version)
  if(clang_format_version MATCHES "version 14\\.")
    add_test(NAME format:check COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${AUTORIG_CLANG_FORMAT} -DROOT=${PROJECT_SOURCE_DIR}
             -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_format.cmake)
  else()
    message(STATUS "format:check not registered: ${AUTORIG_CLANG_FORMAT} is not clang-format 14")
  endif()
endif()
