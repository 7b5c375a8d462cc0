# Builds examples/embed/c/main.c with the flags of the installed segflux.pc and
# runs it and checks its answer (run_consumer.cmake; ctest test embed_c_pkgconfig).
# Inputs: PKG_CONFIG, CC, STAGE, LIBDIR, SRC, OUT, ANSWER, CHECK_ANSWER.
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
set(EXE ${OUT}/segflux_embed_c)
include(${CMAKE_CURRENT_LIST_DIR}/run_consumer.cmake)
