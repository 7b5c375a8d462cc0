# A real checkpoint for the corpus: `segflux dem EXPERIMENT -o OUT --checkpoint-every 0.1`
# on a tiny cell, leaving OUT/checkpoint.bin (and OUT/experiment.toml, the text it belongs to).
foreach(v SEGFLUX EXPERIMENT OUT)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "make_checkpoint.cmake: -D${v}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")
execute_process(COMMAND "${SEGFLUX}" dem "${EXPERIMENT}" -o "${OUT}" --checkpoint-every 0.1 -q
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0 OR NOT EXISTS "${OUT}/checkpoint.bin")
  message(FATAL_ERROR "the tiny DEM run failed (exit ${rc}) or left no checkpoint.bin")
endif()
file(SIZE "${OUT}/checkpoint.bin" size)
message("checkpoint: ${OUT}/checkpoint.bin, ${size} bytes")
