# predict the matching scene, then compare with the committed free-intruder runs
file(REMOVE_RECURSE "${WORKDIR}")
file(MAKE_DIRECTORY "${WORKDIR}")
execute_process(COMMAND ${SEGFLUX} predict ${SRC}/paper_cell.toml -o ${WORKDIR}/predict
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "segflux predict ${SRC}/paper_cell.toml failed (${rc})")
endif()
file(GLOB runs ${SRC}/runs/seed*/trajectory.h5)
execute_process(COMMAND /usr/bin/python3 ${SRC}/free_intruder.py ${WORKDIR}/predict/profile.h5 ${runs}
                        -o ${WORKDIR}/free_intruder.png
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0 OR NOT EXISTS ${WORKDIR}/free_intruder.png)
  message(FATAL_ERROR "free_intruder.py failed (${rc})")
endif()
if(NOT out MATCHES "ratio measured/predicted: [0-9.]+ ± [0-9.]+")
  message(FATAL_ERROR "free_intruder.py printed no ratio")
endif()
