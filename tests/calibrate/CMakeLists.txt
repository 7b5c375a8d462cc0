# segflux calibrate: fits (unit), campaign parsing (unit), runner and the fit
# chain against a fake `segflux dem` with known laws (unit), and the CLI end to
# end on the fake (validation of the wiring, not of physics).
add_executable(fake_dem fake_dem.cpp)
target_link_libraries(fake_dem PRIVATE segflux::dem tomlplusplus::tomlplusplus)

segflux_add_gtest(test_calibrate_fits unit SOURCES test_fits.cpp LIBS segflux::calibrate)
segflux_add_gtest(test_calibrate_ensemble unit SOURCES test_ensemble.cpp LIBS segflux::calibrate)
segflux_add_gtest(test_calibrate_campaign unit SOURCES test_campaign.cpp LIBS segflux::calibrate)
segflux_add_gtest(test_calibrate_runner unit SOURCES test_runner.cpp LIBS segflux::calibrate)
target_compile_definitions(test_calibrate_runner PRIVATE FAKE_DEM="$<TARGET_FILE:fake_dem>")
add_dependencies(test_calibrate_runner fake_dem)

# Law-file checker shared with examples/calibrate (smoke chain).
add_executable(check_calibrated_laws check_laws.cpp)
target_link_libraries(check_calibrated_laws PRIVATE segflux::laws segflux_warnings)

# The command line end to end on the fake dem: calibrate → law file → check.
if(TARGET segflux)
  set(_fake_out ${CMAKE_CURRENT_BINARY_DIR}/cli_fake)
  add_test(NAME calibrate_cli_fake_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${_fake_out})
  set_tests_properties(calibrate_cli_fake_clean PROPERTIES LABELS unit FIXTURES_SETUP calibrate_fake_clean)
  add_test(NAME calibrate_cli_fake
           COMMAND ${CMAKE_COMMAND} -E env SEGFLUX_CALIBRATE_DEM=$<TARGET_FILE:fake_dem>
                   $<TARGET_FILE:segflux> calibrate ${CMAKE_CURRENT_SOURCE_DIR}/fake_campaign.toml
                   -o ${_fake_out}/laws.h5 --runs-dir ${_fake_out}/runs)
  set_tests_properties(calibrate_cli_fake PROPERTIES LABELS unit FIXTURES_SETUP calibrate_fake
                       PASS_REGULAR_EXPRESSION "provisional: no" FIXTURES_REQUIRED calibrate_fake_clean)
  add_test(NAME calibrate_cli_fake_laws COMMAND check_calibrated_laws ${_fake_out}/laws.h5 F G drag diffusivity)
  set_tests_properties(calibrate_cli_fake_laws PROPERTIES LABELS unit FIXTURES_REQUIRED calibrate_fake)
  # Refusals, checked by their message (PASS_REGULAR_EXPRESSION ignores the exit status).
  add_test(NAME calibrate_cli_bad_campaign
           COMMAND $<TARGET_FILE:segflux> calibrate ${CMAKE_CURRENT_SOURCE_DIR}/test_campaign.cpp -o ${_fake_out}/x.h5)
  set_tests_properties(calibrate_cli_bad_campaign PROPERTIES LABELS unit WILL_FAIL TRUE)
  add_test(NAME calibrate_cli_bad_experiment
           COMMAND $<TARGET_FILE:segflux> calibrate ${CMAKE_CURRENT_SOURCE_DIR}/bad_experiment.toml
                   -o ${_fake_out}/bad.h5 --dry-run)
  set_tests_properties(calibrate_cli_bad_experiment PROPERTIES LABELS unit
                       PASS_REGULAR_EXPRESSION "sweep 'neg', run neg_P0=-5_.*cell.P0' = -5")
  add_test(NAME calibrate_cli_too_many_jobs
           COMMAND $<TARGET_FILE:segflux> calibrate ${CMAKE_CURRENT_SOURCE_DIR}/fake_campaign.toml
                   -o ${_fake_out}/j.h5 --jobs 1000 --dry-run)
  set_tests_properties(calibrate_cli_too_many_jobs PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "exceeds the [0-9]+ cores")
endif()

# The shipped default law is what `segflux calibrate --fit-only` makes of the run
# summaries committed beside it (laws/data/default_laws.runs) with the committed
# campaign file: re-fit here and compare table by table (label regression).
if(TARGET segflux)
  set(_refit ${CMAKE_CURRENT_BINARY_DIR}/refit_default)
  add_test(NAME calibrate_refit_default
           COMMAND $<TARGET_FILE:segflux> calibrate ${PROJECT_SOURCE_DIR}/examples/calibrate/paper.toml
                   -o ${_refit}/laws.h5 --runs-dir ${PROJECT_SOURCE_DIR}/laws/data/default_laws.runs --fit-only)
  set_tests_properties(calibrate_refit_default PROPERTIES LABELS regression FIXTURES_SETUP refit_default
                       PASS_REGULAR_EXPRESSION "provisional: (yes|no)")
  add_test(NAME calibrate_refit_default_same
           COMMAND check_calibrated_laws ${_refit}/laws.h5 --same-as ${PROJECT_SOURCE_DIR}/laws/data/default_laws.h5
                   F G drag diffusivity)
  set_tests_properties(calibrate_refit_default_same PROPERTIES LABELS regression FIXTURES_REQUIRED refit_default)
endif()
