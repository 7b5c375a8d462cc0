segflux_add_gtest(test_common unit SOURCES test_config.cpp test_output.cpp LIBS segflux::common)
