# scenes: against hand-derived formulas, sign conventions, missing tables; the
# scene types' names, readers and echoes (SceneTraits).
segflux_add_gtest(test_scenes unit SOURCES test_scenes.cpp test_traits.cpp LIBS segflux::scenes Boost::headers)
# Acceptance at R = 1: every shipped scene stays uniform with a law that has the exact
# constraints (regression).
segflux_add_gtest(test_unit_ratio regression SOURCES test_unit_ratio.cpp
  LIBS segflux::scenes segflux::solvers segflux::common)
# The law's errors propagated to a scene (Monte Carlo, delta method, a closed form,
# reproducibility, failures counted; a few thousand scene solves: regression).
segflux_add_gtest(test_uncertainty regression SOURCES test_uncertainty.cpp LIBS segflux::scenes)
