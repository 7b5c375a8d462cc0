# DEM throughput against LAMMPS: build dem_bench, then run bench/dem/run_bench.sh BUILD_DIR.
add_executable(dem_bench dem_bench.cpp)
target_link_libraries(dem_bench PRIVATE segflux::dem segflux_warnings)
