# Installs the build tree BUILD into a fresh PREFIX (ctest install.stage): the
# prefix is emptied first, so a file that is no longer installed cannot linger
# from an earlier run and hide the omission.
#   cmake -DBUILD=… -DPREFIX=… -P stage.cmake
file(REMOVE_RECURSE "${PREFIX}")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BUILD}" --prefix "${PREFIX}"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "FAILED: cmake --install ${BUILD} --prefix ${PREFIX} (exit ${rc}):\n${out}${err}")
endif()
foreach(f include/segflux/dem/experiment.hpp include/segflux/common/config.hpp)
  if(NOT EXISTS "${PREFIX}/${f}")
    message(FATAL_ERROR "FAILED: ${PREFIX}/${f} was not installed")
  endif()
endforeach()
message("install.stage: installed into ${PREFIX}")
