# segflux::solvers — 1D finite-volume advection–diffusion (no physics).
add_library(segflux_solvers
  src/problem.cpp
  src/steady.cpp
  src/transient.cpp)
add_library(segflux::solvers ALIAS segflux_solvers)
set_target_properties(segflux_solvers PROPERTIES EXPORT_NAME solvers OUTPUT_NAME segflux_solvers)
target_include_directories(segflux_solvers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(segflux_solvers PRIVATE
  Eigen3::Eigen Boost::headers
  SUNDIALS::cvode SUNDIALS::arkode SUNDIALS::nvecserial SUNDIALS::sunlinsolband SUNDIALS::sunmatrixband
  segflux_warnings)
install(TARGETS segflux_solvers EXPORT segfluxTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
