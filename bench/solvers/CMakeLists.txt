# segflux_bench_solvers — the work–precision and convergence bench of the
# transient back ends (header-only, work_precision.hpp): used by `segflux bench
# solvers` (cli/bench_solvers.cpp) and by the tests (tests/solvers), which also
# take its rel_l1 (the relative L1 norm of a concentration). Not installed.
add_library(segflux_bench_solvers INTERFACE)
target_include_directories(segflux_bench_solvers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(segflux_bench_solvers INTERFACE segflux::solvers)
