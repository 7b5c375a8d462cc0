# Fails when the shared library LIB lists a SUNDIALS library among its NEEDED
# entries (readelf -d), or has none at all (readelf did not read it).
# Inputs: READELF, LIB.
execute_process(COMMAND ${READELF} -d ${LIB} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${READELF} -d ${LIB} failed (${rc}): ${err}")
endif()
string(REGEX MATCHALL "\\(NEEDED\\)[^\n]*\\[[^]\n]+\\]" needed "${out}")
if(NOT needed)
  message(FATAL_ERROR "${LIB}: no NEEDED entry found in the output of readelf -d:\n${out}")
endif()
message("${LIB} NEEDED:")
foreach(n ${needed})
  message("  ${n}")
endforeach()
string(TOLOWER "${needed}" lower)
if(lower MATCHES "sundials")
  message(FATAL_ERROR "${LIB} needs SUNDIALS: the C ABI must link only the local law")
endif()
