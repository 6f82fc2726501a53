# Runs one fuzz target for a fixed number of inputs from a fixed seed, on a
# fresh work corpus (so every run is the same run), and fails on any crash,
# sanitizer report or invariant violation.
#   cmake -DFUZZER=... -DSEEDS=... -DWORK=... -DRUNS=... -DMAX_LEN=... -P run_fuzz_target.cmake
foreach(var FUZZER SEEDS WORK RUNS MAX_LEN)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_fuzz_target.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT EXISTS ${FUZZER})
  message(FATAL_ERROR "fuzz target ${FUZZER} was not built (is clang++ with libclang-rt-14-dev installed?)")
endif()
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
execute_process(
  COMMAND ${FUZZER} -seed=1 -runs=${RUNS} -max_len=${MAX_LEN} -timeout=10 -print_final_stats=1
          -artifact_prefix=${WORK}/ ${WORK} ${SEEDS}
  RESULT_VARIABLE rc
  OUTPUT_VARIABLE out
  ERROR_VARIABLE err)
string(REGEX MATCH "stat::number_of_executed_units: [0-9]+" executed "${err}")
string(REGEX MATCH "Done [0-9]+ runs in [0-9]+ second" done "${err}")
message(STATUS "${FUZZER}: ${done}s; ${executed}")
if(NOT rc EQUAL 0)
  message("${err}")
  message(FATAL_ERROR "fuzz target failed (exit ${rc}); the crashing input is in ${WORK}")
endif()
