# ctest driver of one libFuzzer target: a fresh corpus directory seeded with SEEDS,
# SECONDS of fuzzing (seeded, so a run can be repeated), the statistics printed. A
# crash fails the test; libFuzzer leaves the input as WORK/crash-* — copy it into
# tests/fuzz/regressions/<kind>/ once fixed.
cmake_minimum_required(VERSION 3.25)
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}/corpus")
foreach(s ${SEEDS})
  file(COPY "${s}" DESTINATION "${WORK}/corpus")
endforeach()
execute_process(COMMAND "${FUZZER}" -max_total_time=${SECONDS} -seed=1 -print_final_stats=1 -max_len=65536
                        -rss_limit_mb=2048 -timeout=10 -artifact_prefix=${WORK}/ "${WORK}/corpus"
                WORKING_DIRECTORY "${WORK}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(REGEX MATCH "stat::number_of_executed_units: *[0-9]+" execs "${err}")
string(REGEX MATCH "stat::new_units_added: *[0-9]+" units "${err}")
file(GLOB crashes "${WORK}/crash-*" "${WORK}/leak-*" "${WORK}/timeout-*" "${WORK}/oom-*")
message("${FUZZER}: ${SECONDS} s, ${execs}, ${units}, exit ${rc}")
if(NOT rc EQUAL 0 OR crashes)
  string(LENGTH "${err}" n)
  if(n GREATER 6000)
    math(EXPR start "${n} - 6000")
    string(SUBSTRING "${err}" ${start} 6000 err)
  endif()
  message(FATAL_ERROR "fuzzing found a failure (${crashes}):\n${err}")
endif()
