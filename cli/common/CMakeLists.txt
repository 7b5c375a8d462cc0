# segflux_common — strict TOML reading, atomic outputs, HDF5 helpers. Shared by
# the command-line front ends (predict, dem, calibrate, bench); not installed.
add_library(segflux_common STATIC src/config.cpp src/output.cpp src/h5.cpp)
add_library(segflux::common ALIAS segflux_common)
target_include_directories(segflux_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(segflux_common PUBLIC tomlplusplus::tomlplusplus HDF5::HDF5 PRIVATE segflux_warnings)
