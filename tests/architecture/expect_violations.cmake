# Runs check_modules.cmake on a fixture and passes only when the check FAILS
# with exactly the expected messages: each non-empty, non-'#' line of EXPECTED
# must occur in its output, and the count it reports ("N violation(s)" or
# "N error(s)") must equal the number of those lines (nothing else flagged).
#   cmake -DCHECKER=… -DGRAPH=… -DROOT=… -DEXPECTED=… -P expect_violations.cmake
execute_process(COMMAND ${CMAKE_COMMAND} -DGRAPH=${GRAPH} -DROOT=${ROOT} -P ${CHECKER}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(text "${out}${err}")
message("${text}")
if(rc EQUAL 0)
  message(FATAL_ERROR "FAILED: the check passed on a fixture that breaks the graph")
endif()
file(STRINGS ${EXPECTED} wanted ENCODING UTF-8)
set(n 0)
foreach(w IN LISTS wanted)
  if(w STREQUAL "" OR w MATCHES "^#")
    continue()
  endif()
  math(EXPR n "${n} + 1")
  string(FIND "${text}" "${w}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "FAILED: expected message not found: ${w}")
  endif()
endforeach()
# the count in the summary (CMake may wrap the FATAL_ERROR text over lines)
string(REGEX REPLACE "[ \t\r\n]+" " " flat "${text}")
if(NOT flat MATCHES "([0-9]+) (violation|error)\\(s\\)")
  message(FATAL_ERROR "FAILED: no 'N violation(s)' / 'N error(s)' summary in the output")
endif()
if(NOT CMAKE_MATCH_1 EQUAL n)
  message(FATAL_ERROR "FAILED: the check reported ${CMAKE_MATCH_1} problem(s), ${EXPECTED} lists ${n}")
endif()
message("expect_violations: the check failed as expected, with the ${n} expected message(s)")
