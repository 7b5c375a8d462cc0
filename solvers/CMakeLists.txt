# segflux::solvers — 1D finite-volume advection–diffusion (no physics).
add_library(segflux_solvers
  src/problem.cpp
  src/steady.cpp
  src/transient.cpp
  src/operator.cpp
  src/implicit.cpp
  src/sundials.cpp
  src/expm.cpp)
# Boost 1.74's ublas (needed by odeint's rosenbrock4) uses std::allocator::construct,
# removed in C++20: that one file is compiled as C++17 (it uses nothing newer).
add_library(segflux_solvers_odeint OBJECT src/odeint.cpp)
set_target_properties(segflux_solvers_odeint PROPERTIES CXX_STANDARD 17 POSITION_INDEPENDENT_CODE ON)
target_include_directories(segflux_solvers_odeint PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(segflux_solvers_odeint PRIVATE Boost::headers segflux_warnings)
target_sources(segflux_solvers PRIVATE $<TARGET_OBJECTS:segflux_solvers_odeint>)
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
