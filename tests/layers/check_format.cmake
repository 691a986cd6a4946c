# Fails when a C++ file of the project is not laid out as .clang-format says.
# Run as: cmake -DCLANG_FORMAT=<clang-format> -DROOT=<source dir> -P check_format.cmake
file(GLOB_RECURSE files "${ROOT}/include/*.h" "${ROOT}/src/*.h" "${ROOT}/src/*.cpp" "${ROOT}/tests/*.h"
     "${ROOT}/tests/*.cpp" "${ROOT}/bench/*.h" "${ROOT}/bench/*.cpp")
list(FILTER files EXCLUDE REGEX "/tests/js/node_modules/")
list(LENGTH files count)
if(count EQUAL 0)
  message(FATAL_ERROR "no C++ files under ${ROOT}: wrong ROOT?")
endif()
execute_process(COMMAND ${CLANG_FORMAT} --dry-run --Werror ${files} RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${err}\nnot laid out as .clang-format says: run clang-format -i on the files named above")
endif()
message(STATUS "format: ${count} files laid out as .clang-format says")
