# The end-to-end comparisons (issue: end to end), run as tests on their committed DEM
# trajectories: segflux predict on the matching scene, then the comparison script.
# The regular expression checks the chain (the script reads both and prints the ratio),
# not the physics: the ratio is the measured result the README reports.
add_test(NAME example.validate_free_intruder
  COMMAND ${CMAKE_COMMAND}
    -DSEGFLUX=$<TARGET_FILE:segflux>
    -DSRC=${CMAKE_CURRENT_SOURCE_DIR}
    -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/work/free_intruder
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_free_intruder.cmake)
set_tests_properties(example.validate_free_intruder PROPERTIES LABELS regression)
