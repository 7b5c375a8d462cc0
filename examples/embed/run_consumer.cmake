# Runs an embed consumer EXE, prints its output (the ctest test matches it), and
# compares the profile it prints (the rows of six numbers z, mu, I, F_seg, w, D)
# with the answer file ANSWER by CHECK_ANSWER (check_answer; SEGFLUX_REGENERATE=1
# rewrites ANSWER instead). The rows are written to OUT/profile.csv for it.
# Inputs: EXE, ANSWER, CHECK_ANSWER, OUT. Also include()d by pkgconfig_consumer.cmake.
execute_process(COMMAND ${EXE} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${EXE} FAILED with exit code ${rc}")
endif()
set(num "[-+]?[0-9.]+([eE][-+]?[0-9]+)?")
string(REGEX MATCHALL "[ \t]*${num}[ \t]+${num}[ \t]+${num}[ \t]+${num}[ \t]+${num}[ \t]+${num}[ \t]*\n" rows "${out}")
set(csv "z,mu,I,F_seg,w,D\n")
foreach(r ${rows})
  string(STRIP "${r}" r)
  string(REGEX REPLACE "[ \t]+" "," r "${r}")
  string(APPEND csv "${r}\n")
endforeach()
file(MAKE_DIRECTORY ${OUT})
file(WRITE ${OUT}/profile.csv "${csv}")
execute_process(COMMAND ${CHECK_ANSWER} ${ANSWER} ${OUT}/profile.csv RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${EXE}: the printed profile differs from its answer file: FAILED")
endif()
