# segflux::drag — ξ = C_d μP/γ̇ and D = a γ̇ d² (header-only evaluators).
add_library(segflux_drag INTERFACE)
add_library(segflux::drag ALIAS segflux_drag)
set_target_properties(segflux_drag PROPERTIES EXPORT_NAME drag)
target_include_directories(segflux_drag INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(segflux_drag INTERFACE segflux::laws)
install(TARGETS segflux_drag EXPORT segfluxTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
