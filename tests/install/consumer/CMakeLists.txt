# A program outside the segflux tree that uses the INSTALLED segflux::dem and
# segflux::common (tests/install: install.consumer). It must find the package
# in the staged prefix and nowhere else.
cmake_minimum_required(VERSION 3.20)
project(segflux_install_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(segflux 0.1 REQUIRED CONFIG COMPONENTS dem common)

# Found in the stage, and the imported targets point into it (not into the
# source or build tree, which would hide headers that were not installed).
if(DEFINED SEGFLUX_EXPECTED_PREFIX)
  cmake_path(ABSOLUTE_PATH SEGFLUX_EXPECTED_PREFIX NORMALIZE OUTPUT_VARIABLE _prefix)
  string(REGEX REPLACE "/$" "" _prefix "${_prefix}")
  string(APPEND _prefix "/")
  cmake_path(ABSOLUTE_PATH segflux_DIR NORMALIZE OUTPUT_VARIABLE _dir)
  string(FIND "${_dir}" "${_prefix}" _at)
  if(NOT _at EQUAL 0)
    message(FATAL_ERROR "FAILED: segflux found in ${segflux_DIR}, not under ${SEGFLUX_EXPECTED_PREFIX}")
  endif()
  foreach(_t segflux::dem segflux::common)
    get_target_property(_inc ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    foreach(_d IN LISTS _inc)
      string(FIND "${_d}" "${_prefix}" _at)
      if(NOT _at EQUAL 0)
        message(FATAL_ERROR "FAILED: ${_t} has the include directory ${_d}, outside ${SEGFLUX_EXPECTED_PREFIX}")
      endif()
    endforeach()
  endforeach()
  message(STATUS "segflux ${segflux_VERSION} from ${segflux_DIR}")
endif()

add_executable(segflux_install_consumer main.cpp)
target_link_libraries(segflux_install_consumer PRIVATE segflux::dem segflux::common)
