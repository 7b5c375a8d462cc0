# solvers tests: unit (SG flux, steady state, back ends), and the bench smoke test.
segflux_add_gtest(test_solvers_unit unit
  SOURCES test_problem.cpp test_steady.cpp test_transient.cpp test_extreme.cpp test_expm.cpp
  LIBS segflux::solvers segflux_bench_solvers Eigen3::Eigen)

# End-to-end run of `segflux bench solvers --quick` (needs the segflux executable).
if(TARGET segflux)
  segflux_add_gtest(test_solvers_bench regression
    SOURCES test_bench.cpp
    LIBS segflux::solvers segflux_bench_solvers)
  add_dependencies(test_solvers_bench segflux)
endif()
