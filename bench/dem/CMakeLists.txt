# DEM throughput against LAMMPS: build dem_bench, then run bench/dem/run_bench.sh BUILD_DIR.
add_executable(dem_bench dem_bench.cpp)
target_link_libraries(dem_bench PRIVATE segflux::dem segflux_warnings)
# The same cell in segflux (4 contact-law variants) and LAMMPS, measured alike:
# bench/dem/compare_lammps.sh BUILD_DIR (not in CI; dem/README.md "Against LAMMPS").
add_executable(lammps_compare lammps_compare.cpp)
target_link_libraries(lammps_compare PRIVATE segflux::dem segflux_warnings)
