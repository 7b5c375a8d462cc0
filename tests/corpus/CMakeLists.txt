# The bad-input corpus (issue 15): several hundred bad inputs over every input kind,
# one manifest per kind (tests/corpus/<kind>.toml), one ctest per manifest run by
# corpus_run (label `unit`). See tests/corpus/README.md.
add_executable(corpus_run corpus_run.cpp)
target_link_libraries(corpus_run PRIVATE tomlplusplus::tomlplusplus segflux_warnings)
add_executable(make_bad_laws make_bad_laws.cpp)
target_link_libraries(make_bad_laws PRIVATE segflux::laws HDF5::HDF5 segflux_warnings)

set(CORPUS_DATA ${CMAKE_CURRENT_BINARY_DIR}/data)
set(CORPUS_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)

# Fixtures: the law files (valid.h5 and its HDF5-level mutations) and a real
# checkpoint of a tiny DEM run (120 disks, 0.8 strain, ≈ 0.3 s).
add_test(NAME corpus.fixture_laws COMMAND make_bad_laws ${CORPUS_DATA}/laws)
set_tests_properties(corpus.fixture_laws PROPERTIES LABELS unit FIXTURES_SETUP corpus_laws TIMEOUT 30)
add_test(NAME corpus.fixture_checkpoint
  COMMAND ${CMAKE_COMMAND} -DSEGFLUX=$<TARGET_FILE:segflux> -DEXPERIMENT=${CMAKE_CURRENT_SOURCE_DIR}/inputs/tiny_dem.toml
          -DOUT=${CORPUS_DATA}/ckpt -P ${CMAKE_CURRENT_SOURCE_DIR}/make_checkpoint.cmake)
set_tests_properties(corpus.fixture_checkpoint PROPERTIES LABELS unit FIXTURES_SETUP corpus_ckpt TIMEOUT 60)

# One ctest per input kind.
foreach(kind cli scene profile_csv laws dem checkpoint campaign output found)
  add_test(NAME corpus.${kind}
    COMMAND corpus_run --segflux $<TARGET_FILE:segflux> --manifest ${CMAKE_CURRENT_SOURCE_DIR}/${kind}.toml
            --data ${CORPUS_DATA} --src ${PROJECT_SOURCE_DIR} --work ${CORPUS_WORK})
  set_tests_properties(corpus.${kind} PROPERTIES LABELS unit TIMEOUT 120
    FIXTURES_REQUIRED "corpus_laws;corpus_ckpt")
endforeach()
add_dependencies(corpus_run segflux)

# The runner's own test: each of its checks must be able to fail (selftest.toml).
add_test(NAME corpus.runner_selftest
  COMMAND ${CMAKE_COMMAND} -DRUNNER=$<TARGET_FILE:corpus_run> -DMANIFEST=${CMAKE_CURRENT_SOURCE_DIR}/selftest.toml
          -DWORK=${CORPUS_WORK} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_selftest.cmake)
set_tests_properties(corpus.runner_selftest PROPERTIES LABELS unit TIMEOUT 60)
