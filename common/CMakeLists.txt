# segflux::common — the ground floor: strict TOML reading (common::Section), atomic
# output sets, HDF5 helpers, child processes that die with their parent, and (header
# only) the number formats, the FNV-1a hash and the binary checkpoint records. Used by
# dem, calibrate, scenes and the command line; installed with its headers so that an
# installed segflux::dem can be linked.
add_library(segflux_common STATIC src/config.cpp src/output.cpp src/h5.cpp src/process.cpp
  include/segflux/common/format.hpp include/segflux/common/hash.hpp include/segflux/common/binary.hpp)
add_library(segflux::common ALIAS segflux_common)
set_target_properties(segflux_common PROPERTIES EXPORT_NAME common OUTPUT_NAME segflux_common)
target_include_directories(segflux_common PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(segflux_common PUBLIC tomlplusplus::tomlplusplus HDF5::HDF5 PRIVATE segflux_warnings)
install(TARGETS segflux_common EXPORT segfluxTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
