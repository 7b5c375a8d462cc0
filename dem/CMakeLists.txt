# segflux::dem — 2D DEM engine, experiments, measurements.
add_library(segflux_dem
  src/stats.cpp src/profiles.cpp
  src/system.cpp src/build.cpp src/experiment.cpp)
add_library(segflux::dem ALIAS segflux_dem)
set_target_properties(segflux_dem PROPERTIES EXPORT_NAME dem OUTPUT_NAME segflux_dem)
target_include_directories(segflux_dem PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(segflux_dem PUBLIC segflux::laws PRIVATE OpenMP::OpenMP_CXX HDF5::HDF5 Eigen3::Eigen Boost::headers tomlplusplus::tomlplusplus segflux_warnings
  # TOML/HDF5 helpers of the CLI, for the experiment driver (build tree only; not installed)
  $<BUILD_INTERFACE:segflux::common>)
# Not installed: the DEM is used through `segflux dem` / `segflux calibrate`; the
# installed package is the embeddable laws (segflux::laws, segflux::flux, segflux::capi).
# Its experiment driver needs the CLI-side segflux::common, which is not installed either.
