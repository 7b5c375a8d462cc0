# Builds examples/embed/c/main.c with the flags of the installed segflux.pc and
# runs it (ctest test embed_c_pkgconfig). Inputs: PKG_CONFIG, CC, STAGE, LIBDIR, SRC, OUT.
set(ENV{PKG_CONFIG_PATH} "${STAGE}/${LIBDIR}/pkgconfig")
execute_process(COMMAND ${PKG_CONFIG} --cflags --libs segflux
  OUTPUT_VARIABLE flags OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pkg-config --cflags --libs segflux FAILED: ${err}")
endif()
separate_arguments(flags UNIX_COMMAND "${flags}")
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${CC} ${SRC} -o ${OUT}/segflux_embed_c ${flags} -lm -Wl,-rpath,${STAGE}/${LIBDIR}
  RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "compiling with pkg-config flags (${flags}) FAILED: ${err}")
endif()
execute_process(COMMAND ${OUT}/segflux_embed_c RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "segflux_embed_c FAILED with exit code ${rc}")
endif()
