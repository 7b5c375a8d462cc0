# segflux::scenes — the scenes: the 1D fields of a steady dense flow (plane shear,
# chute, vertical chute, a user profile) turned into a solvers::Problem by the
# local law (segflux::flux); each scene type's name, TOML reader and echo in
# traits.hpp.
add_library(segflux_scenes
  src/scene.cpp
  src/traits.cpp
  src/mechanics.cpp
  src/profile.cpp
  src/uncertainty.cpp)
add_library(segflux::scenes ALIAS segflux_scenes)
set_target_properties(segflux_scenes PROPERTIES EXPORT_NAME scenes OUTPUT_NAME segflux_scenes)
target_include_directories(segflux_scenes PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(segflux_scenes PUBLIC segflux::flux segflux::solvers segflux::common
  PRIVATE $<BUILD_INTERFACE:Boost::headers> OpenMP::OpenMP_CXX segflux_warnings)  # Boost header-only: no link dependency when installed
install(TARGETS segflux_scenes EXPORT segfluxTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
