# The installed package, from outside the tree (label regression):
#   install.stage     cmake --install of this build into a fresh prefix
#                     (stage.cmake: the prefix is emptied first);
#   install.consumer  configures, builds and runs consumer/ against that prefix:
#                     find_package(segflux REQUIRED CONFIG COMPONENTS dem common),
#                     links segflux::dem and segflux::common, and checks that the
#                     package and the targets' include directories come from the
#                     prefix; it prints "5 of 5 checks passed" when all pass.
# The same approach as examples/embed (ctest --build-and-test on a staged
# prefix), with a prefix of its own so that both can run in parallel.
set(SEGFLUX_INSTALL_STAGE ${CMAKE_CURRENT_BINARY_DIR}/stage)
add_test(NAME install.stage
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DPREFIX=${SEGFLUX_INSTALL_STAGE}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/stage.cmake)
set_tests_properties(install.stage PROPERTIES
  FIXTURES_SETUP segflux_install_stage LABELS regression TIMEOUT 60)

set(_bin ${CMAKE_CURRENT_BINARY_DIR}/consumer)
set(_launcher "")
if(CMAKE_CXX_COMPILER_LAUNCHER)
  set(_launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
endif()
add_test(NAME install.consumer
  COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${_bin}
    --build-generator ${CMAKE_GENERATOR}
    --build-project segflux_install_consumer
    --build-options -DCMAKE_PREFIX_PATH=${SEGFLUX_INSTALL_STAGE} -DCMAKE_BUILD_TYPE=Release
      -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
      -DSEGFLUX_EXPECTED_PREFIX=${SEGFLUX_INSTALL_STAGE} ${_launcher}
    --test-command ${_bin}/segflux_install_consumer)
set_tests_properties(install.consumer PROPERTIES
  FIXTURES_REQUIRED segflux_install_stage LABELS regression TIMEOUT 120
  PASS_REGULAR_EXPRESSION "segflux-install-consumer: 5 of 5 checks passed"
  FAIL_REGULAR_EXPRESSION "FAILED")
