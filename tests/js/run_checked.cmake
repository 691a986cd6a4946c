# Shared by the cli_*.cmake scripts: run a command, fail the test with `what` when it
# exits non-zero; and the validator + three.js check of written glTF files.
function(run_checked what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} (exit ${rc})")
  endif()
endfunction()

# check_gltf(FILE... [ANIMATED]): Khronos validator, then the three.js skinning check
# (with ANIMATED it also requires a clip that plays with finite, moving vertices).
function(check_gltf)
  set(files ${ARGN})
  set(flags)
  list(FIND files ANIMATED at)
  if(at GREATER -1)
    list(REMOVE_ITEM files ANIMATED)
    set(flags --require-animation)
  endif()
  run_checked("validator failed on ${files}" ${NODE} ${SCRIPTS}/validate.mjs ${files})
  run_checked("three.js check failed on ${files}" ${NODE} ${SCRIPTS}/skin_check.mjs ${flags} ${files})
endfunction()

# Ends the calling script with js:npm_install's "skipped: npm registry ..." line when it
# found the registry unreachable (its marker in $ENV{AUTORIG_NODE_PREFIX}), before any
# rigging is done for checks that cannot run. A macro, so that return() leaves the script.
macro(require_npm_packages)
  if(EXISTS "$ENV{AUTORIG_NODE_PREFIX}/npm-unavailable.txt")
    file(READ "$ENV{AUTORIG_NODE_PREFIX}/npm-unavailable.txt" npm_unavailable)
    string(STRIP "${npm_unavailable}" npm_unavailable)
    message(STATUS "${npm_unavailable}")
    return()
  endif()
endmacro()
