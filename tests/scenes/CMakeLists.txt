# scenes: against hand-derived formulas, sign conventions, missing tables; the
# scene types' names, readers and echoes (SceneTraits).
segflux_add_gtest(test_scenes unit SOURCES test_scenes.cpp test_traits.cpp LIBS segflux::scenes Boost::headers)
