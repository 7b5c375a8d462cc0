# segflux::flux — the local evaluator: the segregation law (eq. 3.3, drag,
# diffusivity) at one point from local state. Needs only laws and drag (no
# solvers, no TOML), so that the C ABI (capi/) and embedders link nothing more.
add_library(segflux_flux src/local.cpp)
add_library(segflux::flux ALIAS segflux_flux)
set_target_properties(segflux_flux PROPERTIES EXPORT_NAME flux OUTPUT_NAME segflux_flux)
target_include_directories(segflux_flux PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(segflux_flux PUBLIC segflux::laws segflux::drag PRIVATE segflux_warnings)
install(TARGETS segflux_flux EXPORT segfluxTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The C ABI (segflux.h) and its Fortran module sit on top of the local evaluator.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/capi/CMakeLists.txt)
  add_subdirectory(capi)
endif()
