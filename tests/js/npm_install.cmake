# The js:npm_install fixture: `npm ci` of the two pinned packages into PREFIX. When the npm
# registry cannot be reached, npm would retry for minutes and then fail with a network
# error that names no test; instead this says which registry, and the checks are skipped:
# it prints "skipped: npm registry ..." (SKIP_REGULAR_EXPRESSION) and leaves PREFIX/npm-unavailable.txt,
# which npm_ready.mjs and require_npm_packages() read. Packages installed by an earlier
# run at the pinned versions are used as they are.
# Run as: cmake -DNPM=<npm> -DPREFIX=<folder holding package.json and package-lock.json> -P npm_install.cmake
set(marker ${PREFIX}/npm-unavailable.txt)
file(REMOVE ${marker})
execute_process(COMMAND ${NPM} config get registry OUTPUT_VARIABLE registry OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE rc ERROR_QUIET TIMEOUT 60)
if(NOT rc EQUAL 0 OR registry STREQUAL "")
  set(registry "the npm registry")
endif()
execute_process(COMMAND ${NPM} ping --registry ${registry} --fetch-retries=0 --fetch-timeout=20000
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 60)
# An HTTP status (E404, E405...) is a registry that answered, only not to ping (some mirrors).
if(rc EQUAL 0 OR "${err}${out}" MATCHES "(npm error|npm ERR!) code E[0-9][0-9][0-9]")
  execute_process(COMMAND ${NPM} ci --prefix ${PREFIX} --ignore-scripts --no-audit --no-fund RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "npm ci of ${PREFIX}/package-lock.json from ${registry} failed (exit ${rc})")
  endif()
  return()
endif()

# Unreachable: the packages of an earlier run, when both are there at the pinned versions.
file(READ ${PREFIX}/package.json manifest)
set(have_all TRUE)
foreach(package gltf-validator three)
  string(JSON wanted GET "${manifest}" dependencies ${package})
  set(installed "")
  if(EXISTS ${PREFIX}/node_modules/${package}/package.json)
    file(READ ${PREFIX}/node_modules/${package}/package.json installed_manifest)
    string(JSON installed ERROR_VARIABLE json_error GET "${installed_manifest}" version)
  endif()
  if(NOT installed STREQUAL wanted)
    set(have_all FALSE)
  endif()
endforeach()
if(have_all)
  message(STATUS "npm registry ${registry} cannot be reached: using the packages installed before in ${PREFIX}")
  return()
endif()

# npm's own words for it: "reason: connect ECONNREFUSED ..." of its FetchError, else its error code.
set(reason "npm ping: exit ${rc}")
if("${err}${out}" MATCHES "reason: ([^\n]*)")
  set(reason "npm ping: ${CMAKE_MATCH_1}")
elseif("${err}${out}" MATCHES "(npm error|npm ERR!) code ([A-Za-z0-9_]+)")
  set(reason "npm ping: ${CMAKE_MATCH_2}")
endif()
set(text "skipped: npm registry ${registry} cannot be reached (${reason}); the glTF JavaScript checks need gltf-validator and three from it")
file(WRITE ${marker} "${text}\n")
message(STATUS "${text}")
