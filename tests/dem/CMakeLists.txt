# Unit tests of the DEM statistics and coarse-graining module.
segflux_add_gtest(test_dem_stats unit SOURCES test_stats.cpp test_profiles.cpp LIBS segflux::dem)
# Unit tests of the DEM engine (analytic collisions, friction history, trap, periodicity).
segflux_add_gtest(test_dem_engine unit SOURCES test_engine.cpp LIBS segflux::dem)
# Experiment driver: checkpoint/resume bit for bit, bad files, blow-ups.
segflux_add_gtest(test_dem_experiment unit SOURCES test_experiment.cpp LIBS segflux::dem segflux::common)
# Physics validation: a smoke version in CI (label validation, < 60 s) and the
# full one (labels validation;slow), one ctest test per case so that
# `ctest -L slow -j2` runs them side by side (the trap-stiffness case is the
# longest, ≈ 25 min on one core).
segflux_add_gtest(test_dem_validation validation SOURCES test_validation.cpp LIBS segflux::dem tomlplusplus::tomlplusplus)
add_executable(test_dem_validation_full test_validation.cpp)
target_link_libraries(test_dem_validation_full PRIVATE segflux::dem tomlplusplus::tomlplusplus GTest::gtest_main segflux_warnings)
target_compile_definitions(test_dem_validation_full PRIVATE SEGFLUX_DEM_FULL=1
  SEGFLUX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SEGFLUX_BINARY_DIR="${PROJECT_BINARY_DIR}")
foreach(case TrapStiffness1em5 TrapStiffness3em5 TrapStiffness1em4 TrapStiffness1em3
        SegregationForceDoesNotDependOnTrapStiffness Fig1cPointGivesAboutTwiceTheWeightByBothEstimators
        SegregationForceVanishesWithoutGravity PlaneShearAtZeroGravityHasLinearVelocityAndUniformStress
        ProfilesOfPlaneShearAreLinearAndUniformInTheBulk)
  add_test(NAME dem_validation_full.${case} COMMAND test_dem_validation_full --gtest_filter=DemValidation.${case})
  set_tests_properties(dem_validation_full.${case} PROPERTIES LABELS "validation;slow" TIMEOUT 7200)
endforeach()
# the trap-stiffness cases (one per k, the softest ≈ 1 h on a core) write summaries that
# the comparison reads; COST starts the longest first under ctest -j
foreach(case TrapStiffness1em5 TrapStiffness3em5 TrapStiffness1em4 TrapStiffness1em3)
  set_tests_properties(dem_validation_full.${case} PROPERTIES FIXTURES_SETUP dem_trap_stiffness)
endforeach()
set_tests_properties(dem_validation_full.TrapStiffness1em5 PROPERTIES COST 60)
set_tests_properties(dem_validation_full.TrapStiffness3em5 PROPERTIES COST 28)
set_tests_properties(dem_validation_full.TrapStiffness1em4 PROPERTIES COST 17)
set_tests_properties(dem_validation_full.TrapStiffness1em3 PROPERTIES COST 7)
set_tests_properties(dem_validation_full.SegregationForceDoesNotDependOnTrapStiffness PROPERTIES
  FIXTURES_REQUIRED dem_trap_stiffness)
