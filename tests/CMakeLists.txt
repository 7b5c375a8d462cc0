# Tests in three tiers, each a ctest label: unit, regression, validation.
# Each module keeps its tests in its own folder; segflux_add_gtest() registers a
# GoogleTest executable with a label.
include(GoogleTest)
function(segflux_add_gtest name label)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main segflux_warnings)
  target_compile_definitions(${name} PRIVATE
    SEGFLUX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SEGFLUX_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

foreach(dir common laws solvers flux scenes dem cli calibrate extreme architecture install corpus fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
