# segflux calibrate examples run as tests (label validation): the smoke campaign
# end to end (run_smoke.sh), then a check that the law file it wrote has finite
# tables with errors (tests/calibrate/check_laws.cpp) and the answer file of the
# predict run on it (smoke.answer.toml). paper.toml is the full
# campaign (~2 h on 2 cores) and is not run by ctest.
if(TARGET segflux AND TARGET check_calibrated_laws AND TARGET check_answer)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/smoke)
  add_test(NAME calibrate_smoke_chain
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_smoke.sh $<TARGET_FILE:segflux> ${CMAKE_CURRENT_SOURCE_DIR} ${_out})
  set_tests_properties(calibrate_smoke_chain PROPERTIES LABELS validation TIMEOUT 900
                       FIXTURES_SETUP calibrate_smoke PASS_REGULAR_EXPRESSION "smoke chain OK")
  add_test(NAME calibrate_smoke_laws COMMAND check_calibrated_laws ${_out}/laws.h5 F G drag diffusivity)
  set_tests_properties(calibrate_smoke_laws PROPERTIES LABELS validation FIXTURES_REQUIRED calibrate_smoke)
  # The chain's key numbers: the predict run on the smoke laws (smoke_scene.toml)
  # against its answer file (tests/cli/check_answer.cpp; regenerate: cmake --build
  # build --target regenerate_answers).
  add_test(NAME calibrate_smoke_answer
           COMMAND check_answer ${CMAKE_CURRENT_SOURCE_DIR}/smoke.answer.toml ${_out}/predict/summary.toml
                   profile=${_out}/predict/profile.csv)
  set_tests_properties(calibrate_smoke_answer PROPERTIES LABELS "validation;answer" FIXTURES_REQUIRED calibrate_smoke)
endif()

# The figure scripts (figs 2–6 of GFP 2016) on the smoke outputs: they must run
# and write their PNGs (Debian's /usr/bin/python3 with python3-h5py/matplotlib).
if(TARGET segflux AND EXISTS /usr/bin/python3)
  foreach(f 2 3 4 5 6)
    add_test(NAME calibrate_smoke_fig${f}
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fig${f}.py ${CMAKE_CURRENT_BINARY_DIR}/smoke/laws.h5)
    set_tests_properties(calibrate_smoke_fig${f} PROPERTIES LABELS validation FIXTURES_REQUIRED calibrate_smoke
                         PASS_REGULAR_EXPRESSION "wrote .*laws.fig${f}.png")
  endforeach()
endif()
