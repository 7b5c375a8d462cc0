# bench_embed: evaluations/s/core of eq. (3.3) + w + D with table interpolation
# through the C ABI, batch path against a one-point-at-a-time loop, same run.
add_executable(bench_embed bench_embed.cpp)
target_link_libraries(bench_embed PRIVATE segflux::capi segflux_warnings)
if(SEGFLUX_BUILD_TESTS)
  # Short run: checks that both paths agree; the numbers are printed, not judged.
  add_test(NAME bench_embed_quick COMMAND bench_embed --quick)
  set_tests_properties(bench_embed_quick PROPERTIES LABELS regression PASS_REGULAR_EXPRESSION "agree = yes")
endif()
