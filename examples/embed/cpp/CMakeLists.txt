# A C++ code embedding segflux through its C++ API (segflux::laws, segflux::flux).
cmake_minimum_required(VERSION 3.16)
project(segflux_embed_cpp LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(segflux 0.1 REQUIRED)
add_executable(segflux_embed_cpp main.cpp)
target_link_libraries(segflux_embed_cpp PRIVATE segflux::flux segflux::laws)
