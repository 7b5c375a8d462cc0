# segflux::capi — the C ABI (segflux.h) over the laws and the local evaluator,
# for C, Fortran and any code with a C FFI. Built twice from the same source:
#   segflux_capi         SHARED  libsegflux.so  (segflux::capi)
#   segflux_capi_static  STATIC  libsegflux.a   (segflux::capi_static)
# The shared library is self-contained: it links the static, PIC laws and flux
# archives privately and hides their C++ symbols (--exclude-libs), so it exports
# only the segflux_* C functions and cannot clash with a C++ consumer's copy.
add_library(segflux_capi SHARED src/c_api.cpp)
add_library(segflux::capi ALIAS segflux_capi)
add_library(segflux_capi_static STATIC src/c_api.cpp)
add_library(segflux::capi_static ALIAS segflux_capi_static)
foreach(t segflux_capi segflux_capi_static)
  target_include_directories(${t} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_definitions(${t} PRIVATE SEGFLUX_VERSION="${PROJECT_VERSION}")
  # sqrt without the errno branch in the batch loop (inputs are checked first).
  target_compile_options(${t} PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)
  set_target_properties(${t} PROPERTIES OUTPUT_NAME segflux)
endforeach()
target_compile_definitions(segflux_capi PRIVATE SEGFLUX_CAPI_SHARED_BUILD)
target_link_libraries(segflux_capi PRIVATE segflux::flux segflux_warnings)
target_link_options(segflux_capi PRIVATE $<$<PLATFORM_ID:Linux>:LINKER:--exclude-libs,ALL LINKER:--as-needed>)
set_target_properties(segflux_capi PROPERTIES
  EXPORT_NAME capi VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  INSTALL_RPATH "$ORIGIN")
target_link_libraries(segflux_capi_static PRIVATE segflux::flux segflux_warnings)
set_target_properties(segflux_capi_static PROPERTIES EXPORT_NAME capi_static)
install(TARGETS segflux_capi segflux_capi_static EXPORT segfluxTargets)
install(FILES include/segflux.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# Fortran module `segflux` (iso_c_binding over segflux.h), when a Fortran
# compiler exists. Its .mod is compiler-specific; it is installed under
# include/segflux/fortran and found through the target segflux::fortran.
include(CheckLanguage)
check_language(Fortran)
if(CMAKE_Fortran_COMPILER)
  enable_language(Fortran)
  add_library(segflux_fortran STATIC fortran/segflux.f90)
  add_library(segflux::fortran ALIAS segflux_fortran)
  set(_segflux_moddir ${CMAKE_CURRENT_BINARY_DIR}/fortran_modules)
  set_target_properties(segflux_fortran PROPERTIES
    EXPORT_NAME fortran OUTPUT_NAME segflux_fortran Fortran_MODULE_DIRECTORY ${_segflux_moddir})
  target_include_directories(segflux_fortran PUBLIC
    $<BUILD_INTERFACE:${_segflux_moddir}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/segflux/fortran>)
  target_link_libraries(segflux_fortran PUBLIC segflux_capi)
  install(TARGETS segflux_fortran EXPORT segfluxTargets)
  install(FILES ${_segflux_moddir}/segflux.mod DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/segflux/fortran)
  set(SEGFLUX_HAVE_FORTRAN ON CACHE INTERNAL "segflux::fortran is built")
else()
  message(STATUS "segflux: no Fortran compiler, the Fortran module is not built")
  set(SEGFLUX_HAVE_FORTRAN OFF CACHE INTERNAL "segflux::fortran is built")
endif()
