# segflux calibrate examples run as tests (label validation): the smoke campaign
# end to end (run_smoke.sh), then a check that the law file it wrote has finite
# tables with errors (tests/calibrate/check_laws.cpp). paper.toml is the full
# campaign (~2 h on 2 cores) and is not run by ctest.
if(TARGET segflux AND TARGET check_calibrated_laws)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/smoke)
  add_test(NAME calibrate_smoke_chain
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_smoke.sh $<TARGET_FILE:segflux> ${CMAKE_CURRENT_SOURCE_DIR} ${_out})
  set_tests_properties(calibrate_smoke_chain PROPERTIES LABELS validation TIMEOUT 900
                       FIXTURES_SETUP calibrate_smoke PASS_REGULAR_EXPRESSION "smoke chain OK")
  add_test(NAME calibrate_smoke_laws COMMAND check_calibrated_laws ${_out}/laws.h5 F G drag diffusivity)
  set_tests_properties(calibrate_smoke_laws PROPERTIES LABELS validation FIXTURES_REQUIRED calibrate_smoke)
endif()
