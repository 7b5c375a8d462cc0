# Run one DEM example with a short [run] table (so that it finishes in seconds):
# the [run] table of the example is replaced, everything else is kept. Then its
# summary.toml is compared with the answer file ANSWER by CHECK_ANSWER
# (check_answer; it rewrites ANSWER instead with SEGFLUX_REGENERATE=1).
if(NOT DEFINED MEASURE)
  set(MEASURE 1)
endif()
file(READ ${IN} text)
string(REGEX REPLACE "\n\\[run\\][^[]*" "\n" text "${text}")
string(APPEND text "\n[run]\nsteady_window = 0.5\nsteady_min = 1\nsteady_max = 1.5\nmeasure_strain = ${MEASURE}\nsample_strain = 0.02\n")
get_filename_component(name ${IN} NAME)
file(MAKE_DIRECTORY ${OUT})
file(WRITE ${OUT}/${name} "${text}")
execute_process(COMMAND ${SEGFLUX} dem ${OUT}/${name} -o ${OUT} -q RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "segflux dem ${name} failed (${rc})")
endif()
execute_process(COMMAND ${CHECK_ANSWER} ${ANSWER} ${OUT}/summary.toml RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${name}: the short run differs from its answer file (see above)")
endif()
