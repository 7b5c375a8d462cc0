# Fails when, in the installed CMake package (TARGETS = .../segfluxTargets.cmake),
# the link interface of segflux::flux or segflux::capi_static names the solvers
# or SUNDIALS: a consumer of the static C ABI or of the local evaluator would
# link CVODE/ARKODE for nothing. Inputs: TARGETS.
file(READ ${TARGETS} text)
foreach(t flux capi_static)
  string(REGEX MATCH "set_target_properties\\(segflux::${t} PROPERTIES[^)]*INTERFACE_LINK_LIBRARIES \"([^\"]*)\"" m "${text}")
  if(NOT m)
    message(FATAL_ERROR "${TARGETS}: no INTERFACE_LINK_LIBRARIES of segflux::${t}")
  endif()
  message("segflux::${t} links: ${CMAKE_MATCH_1}")
  if(CMAKE_MATCH_1 MATCHES "solvers|SUNDIALS|sundials")
    message(FATAL_ERROR "segflux::${t} links the solvers or SUNDIALS")
  endif()
endforeach()
