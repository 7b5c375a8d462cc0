# Issue 4's stiff and extreme cases through the whole pipeline scene -> laws -> solver
# (the solver-only extremes are in tests/solvers/test_extreme.cpp).
segflux_add_gtest(test_extreme_scenes unit
  SOURCES test_extreme_scenes.cpp
  LIBS segflux::flux segflux::solvers)
