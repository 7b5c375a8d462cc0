# A C code embedding segflux through its C ABI (segflux.h, libsegflux.so).
cmake_minimum_required(VERSION 3.16)
project(segflux_embed_c LANGUAGES C)
find_package(segflux 0.1 REQUIRED)
add_executable(segflux_embed_c main.c)
target_link_libraries(segflux_embed_c PRIVATE segflux::capi m)
