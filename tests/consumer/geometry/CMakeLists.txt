# A geometry-only consumer: find_package(starhorizon COMPONENTS geometry) needs only Eigen (the
# test configures it with ERFA, GeographicLib and Nettle made unfindable).
cmake_minimum_required(VERSION 3.20)
project(starhorizon_geometry_consumer LANGUAGES CXX)
find_package(starhorizon REQUIRED COMPONENTS geometry)
if(TARGET starhorizon::starhorizon)
  message(FATAL_ERROR "the geometry component also defined starhorizon::starhorizon")
endif()
add_executable(geometry_consumer main.cpp)
target_link_libraries(geometry_consumer PRIVATE starhorizon::geometry)
