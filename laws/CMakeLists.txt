# segflux::laws — eq. (3.3), F/G tables, rheology, the law file.
add_library(segflux_laws
  src/rheology.cpp
  src/table.cpp
  src/law_set.cpp
  src/law_file.cpp)
add_library(segflux::laws ALIAS segflux_laws)
set_target_properties(segflux_laws PROPERTIES EXPORT_NAME laws OUTPUT_NAME segflux_laws)
target_include_directories(segflux_laws PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(segflux_laws PRIVATE HDF5::HDF5 segflux_warnings)
install(TARGETS segflux_laws EXPORT segfluxTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
target_compile_definitions(segflux_laws PRIVATE SEGFLUX_VERSION="${PROJECT_VERSION}")
