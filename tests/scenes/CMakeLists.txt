# scenes: against hand-derived formulas, sign conventions, missing tables.
segflux_add_gtest(test_scenes unit SOURCES test_scenes.cpp LIBS segflux::scenes Boost::headers)
