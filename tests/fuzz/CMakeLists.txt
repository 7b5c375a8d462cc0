# Fuzz targets for the readers of every input kind (issue 15). Each fuzz_<kind>.cpp
# defines LLVMFuzzerTestOneInput; it is built twice:
#   replay_<kind>  with standalone_main.cpp in every build: ctest fuzz_replay.<kind>
#                  (label unit) runs it on the seeds and on every committed input under
#                  regressions/<kind>/ (a crash found by fuzzing goes there);
#   fuzz_<kind>    with libFuzzer when SEGFLUX_FUZZ=ON (clang): ctest fuzz.<kind>
#                  (label fuzz) fuzzes for SEGFLUX_FUZZ_SECONDS from the seeds.
set(_seeds_scene ${PROJECT_SOURCE_DIR}/examples/scenes/chute.toml ${PROJECT_SOURCE_DIR}/examples/scenes/plane_shear_vertical.toml
  ${PROJECT_SOURCE_DIR}/examples/scenes/vertical_chute.toml ${PROJECT_SOURCE_DIR}/examples/scenes/profile.toml
  ${PROJECT_SOURCE_DIR}/tests/cli/scenes/steep_chute_clamp.toml ${PROJECT_SOURCE_DIR}/tests/cli/scenes/other_scene_table.toml)
set(_seeds_profile_csv ${PROJECT_SOURCE_DIR}/examples/scenes/profile.csv ${PROJECT_SOURCE_DIR}/tests/cli/scenes/bad_profile.csv)
set(_seeds_experiment ${PROJECT_SOURCE_DIR}/examples/dem/rheology_small.toml ${PROJECT_SOURCE_DIR}/examples/dem/drag_small.toml
  ${PROJECT_SOURCE_DIR}/examples/dem/diffusion_small.toml ${PROJECT_SOURCE_DIR}/examples/dem/segregation_soft_clamped.toml)
set(_seeds_campaign ${PROJECT_SOURCE_DIR}/examples/calibrate/smoke.toml ${PROJECT_SOURCE_DIR}/tests/calibrate/fake_campaign.toml)
set(_seeds_law_image ${PROJECT_SOURCE_DIR}/laws/data/default_laws.h5)
set(_libs_scene segflux::scenes segflux::common)
set(_libs_profile_csv segflux::scenes)
set(_libs_experiment segflux::dem)
set(_libs_campaign segflux::calibrate)
set(_libs_law_image segflux::laws)

set(SEGFLUX_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz.<kind> test fuzzes")
foreach(kind scene profile_csv experiment campaign law_image)
  file(GLOB _regress CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${kind}/*)
  list(FILTER _regress EXCLUDE REGEX "/\\.keep$")
  add_executable(replay_${kind} fuzz_${kind}.cpp standalone_main.cpp)
  target_link_libraries(replay_${kind} PRIVATE ${_libs_${kind}} segflux_warnings)
  add_test(NAME fuzz_replay.${kind} COMMAND replay_${kind} ${_seeds_${kind}} ${_regress})
  set_tests_properties(fuzz_replay.${kind} PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "inputs replayed, no crash")
  if(SEGFLUX_FUZZ)
    add_executable(fuzz_${kind} fuzz_${kind}.cpp)
    target_link_libraries(fuzz_${kind} PRIVATE ${_libs_${kind}} segflux_warnings)
    target_link_options(fuzz_${kind} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all fuzz_${kind})
    add_test(NAME fuzz.${kind}
      COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:fuzz_${kind}> -DSECONDS=${SEGFLUX_FUZZ_SECONDS}
              -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work/${kind} "-DSEEDS=${_seeds_${kind}}"
              -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.cmake)
    set_tests_properties(fuzz.${kind} PROPERTIES LABELS fuzz TIMEOUT 600)
  endif()
endforeach()
