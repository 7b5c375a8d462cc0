# Benchmarks: fixed sizes, ratios against a baseline measured in the same run.
foreach(dir embed dem)  # bench/solvers: a library of the CLI, added with it
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
