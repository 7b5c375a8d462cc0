# A Fortran code embedding segflux through its Fortran module (segflux::fortran).
cmake_minimum_required(VERSION 3.16)
project(segflux_embed_fortran LANGUAGES Fortran)
find_package(segflux 0.1 REQUIRED COMPONENTS fortran)
add_executable(segflux_embed_fortran main.f90)
target_link_libraries(segflux_embed_fortran PRIVATE segflux::fortran)
