# Every example runs as a ctest test with short settings, checked by an answer
# file or a regular expression. One folder per owner: scenes/ (segflux predict),
# embed/ (consumers of the installed library), dem/ (DEM experiments), validate/
# (segflux predict against direct DEM simulations of the same flow).
foreach(dir scenes embed dem calibrate validate)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
