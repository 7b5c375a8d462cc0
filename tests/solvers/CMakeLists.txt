# solvers tests: unit (SG flux, steady state, back ends), and the bench smoke test.
segflux_add_gtest(test_solvers_unit unit
  SOURCES test_problem.cpp test_steady.cpp test_transient.cpp test_extreme.cpp
  LIBS segflux::solvers Eigen3::Eigen)
