# Issue 4's stiff and extreme cases through the whole pipeline scene -> laws -> solver
# (the solver-only extremes are in tests/solvers/test_extreme.cpp).
segflux_add_gtest(test_extreme_scenes unit
  SOURCES test_extreme_scenes.cpp
  LIBS segflux::scenes segflux::solvers segflux_bench_solvers)

# `segflux bench dem --quick` end to end (issue 4; needs the segflux executable).
if(TARGET segflux)
  segflux_add_gtest(test_bench_dem regression
    SOURCES test_bench_dem.cpp
    LIBS tomlplusplus::tomlplusplus)
  add_dependencies(test_bench_dem segflux)
endif()
