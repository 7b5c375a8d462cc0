# Unit tests of the DEM statistics and coarse-graining module.
segflux_add_gtest(test_dem_stats unit SOURCES test_stats.cpp test_profiles.cpp LIBS segflux::dem)
# Unit tests of the DEM engine (analytic collisions, friction history, trap, periodicity).
segflux_add_gtest(test_dem_engine unit SOURCES test_engine.cpp LIBS segflux::dem)
# Experiment driver: checkpoint/resume bit for bit, bad files, blow-ups.
segflux_add_gtest(test_dem_experiment unit SOURCES test_experiment.cpp LIBS segflux::dem segflux::common)
