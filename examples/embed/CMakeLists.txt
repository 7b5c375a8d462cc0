# Consumers of the INSTALLED library, each a separate small CMake project that
# calls find_package(segflux): c (C ABI), cpp (C++ API), fortran (Fortran module).
# ctest installs this build into a staging prefix (fixture embed_install), then
# configures, builds and runs each consumer against it and checks its output.
# All three compute the same plane-shear profile and check it against the
# published formulas; each prints "4 of 4 checks passed" only when all pass. The
# profile each prints is also compared with one answer file, plane_shear.answer.toml
# (run_consumer.cmake, tests/cli/check_answer.cpp; labels regression, answer).
set(SEGFLUX_EMBED_STAGE ${PROJECT_BINARY_DIR}/embed-stage)
add_test(NAME embed_install
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${SEGFLUX_EMBED_STAGE})
set_tests_properties(embed_install PROPERTIES FIXTURES_SETUP segflux_stage LABELS regression)
# In the installed package, neither the static C ABI nor the local evaluator
# links the solvers or SUNDIALS (tests/flux/check_link_closure.cmake).
add_test(NAME capi.no_solvers_linked
  COMMAND ${CMAKE_COMMAND} -DTARGETS=${SEGFLUX_EMBED_STAGE}/${CMAKE_INSTALL_LIBDIR}/cmake/segflux/segfluxTargets.cmake
          -P ${PROJECT_SOURCE_DIR}/tests/flux/check_link_closure.cmake)
set_tests_properties(capi.no_solvers_linked PROPERTIES FIXTURES_REQUIRED segflux_stage LABELS regression)

function(segflux_embed_consumer name)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${name})
  set(bin ${CMAKE_CURRENT_BINARY_DIR}/${name})
  add_test(NAME embed_${name}
    COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test ${src} ${bin}
      --build-generator ${CMAKE_GENERATOR}
      --build-project segflux_embed_${name}
      --build-options -DCMAKE_PREFIX_PATH=${SEGFLUX_EMBED_STAGE} -DCMAKE_BUILD_TYPE=Release
        -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
        ${ARGN}
      --test-command ${CMAKE_COMMAND} -DEXE=${bin}/segflux_embed_${name} -DOUT=${bin}/answer
        -DANSWER=${CMAKE_CURRENT_SOURCE_DIR}/plane_shear.answer.toml -DCHECK_ANSWER=${SEGFLUX_CHECK_ANSWER}
        -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
  set_tests_properties(embed_${name} PROPERTIES
    FIXTURES_REQUIRED segflux_stage LABELS "regression;answer"
    PASS_REGULAR_EXPRESSION "segflux-embed-${name}: 4 of 4 checks passed"
    FAIL_REGULAR_EXPRESSION "FAILED")
endfunction()

segflux_embed_consumer(c)
segflux_embed_consumer(cpp)
if(SEGFLUX_HAVE_FORTRAN)
  segflux_embed_consumer(fortran -DCMAKE_Fortran_COMPILER=${CMAKE_Fortran_COMPILER})
endif()

# pkg-config path: the C consumer compiled by hand with `pkg-config --cflags --libs segflux`.
find_program(SEGFLUX_PKG_CONFIG pkg-config)
if(SEGFLUX_PKG_CONFIG)
  add_test(NAME embed_c_pkgconfig
    COMMAND ${CMAKE_COMMAND} -DPKG_CONFIG=${SEGFLUX_PKG_CONFIG} -DCC=${CMAKE_C_COMPILER}
      -DSTAGE=${SEGFLUX_EMBED_STAGE} -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
      -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/c/main.c -DOUT=${CMAKE_CURRENT_BINARY_DIR}/c_pkgconfig
      -DANSWER=${CMAKE_CURRENT_SOURCE_DIR}/plane_shear.answer.toml -DCHECK_ANSWER=${SEGFLUX_CHECK_ANSWER}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/pkgconfig_consumer.cmake)
  set_tests_properties(embed_c_pkgconfig PROPERTIES
    FIXTURES_REQUIRED segflux_stage LABELS "regression;answer"
    PASS_REGULAR_EXPRESSION "segflux-embed-c: 4 of 4 checks passed"
    FAIL_REGULAR_EXPRESSION "FAILED")
endif()
