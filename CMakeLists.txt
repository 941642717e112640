cmake_minimum_required(VERSION 3.20)
project(starhorizon VERSION 0.1.0
  DESCRIPTION "Spacecraft sextant star-horizon sighting processor (Apollo RTCC H-2, rebuilt)"
  LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BUILD_SHARED_LIBS "Build the library as a shared library (it then finds its data beside itself)" ON)
option(STARHORIZON_BUILD_TESTS "Build the tests" ON)
option(STARHORIZON_BUILD_BENCH "Build the benchmarks" ON)
option(STARHORIZON_BUILD_EXAMPLES "Build the examples (examples/)" ON)
option(STARHORIZON_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(STARHORIZON_FUZZ "Build the libFuzzer targets (clang only; ASan + UBSan)" OFF)
option(STARHORIZON_PYTHON "Build the Python package's extension module (pip install .; python/)" OFF)
if(STARHORIZON_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "STARHORIZON_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The build tree mirrors the install layout (bin/, lib/, share/starhorizon/ -> data/), so that
# the library finds its data by the same relative path built and installed (data_files.cpp).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
file(MAKE_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}")
if(NOT EXISTS "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/starhorizon")
  file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/data" "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/starhorizon" SYMBOLIC)
endif()
# An installed executable finds the installed library relative to itself.
file(RELATIVE_PATH lib_from_bin "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBDIR}")
set(STARHORIZON_INSTALL_RPATH "$ORIGIN/${lib_from_bin}")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(ERFA REQUIRED)
find_package(GeographicLib REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # headers: Boost.Odeint
find_package(nlohmann_json 3 REQUIRED)
find_package(Nettle REQUIRED)  # SHA-256 of the bundled data (a small library: it keeps start-up short)
find_package(fmt REQUIRED)  # the report and message layouts

# Warnings and sanitizers for the project's own targets (not exported to consumers).
add_library(starhorizon_warnings INTERFACE)
target_compile_options(starhorizon_warnings INTERFACE -Wall -Wextra -Wpedantic
  # no path of the build machine in what is built (debug information, file names)
  "-ffile-prefix-map=${CMAKE_BINARY_DIR}=build" "-ffile-prefix-map=${CMAKE_SOURCE_DIR}=.")
# UndefinedBehaviorSanitizer without its object-size check: AddressSanitizer already catches an
# access outside an object, and that check alone made the instrumented files half as slow again to
# compile (batch_problem.cpp: 39 s, 28 s without it, with clang at -O1).
if(STARHORIZON_SANITIZE)
  target_compile_options(starhorizon_warnings INTERFACE
    -fsanitize=address,undefined -fno-sanitize=object-size -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(starhorizon_warnings INTERFACE -fsanitize=address,undefined)
endif()
if(STARHORIZON_FUZZ)
  # The library is instrumented for coverage and the sanitizers; the fuzz targets link libFuzzer.
  target_compile_options(starhorizon_warnings INTERFACE
    -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=object-size -fno-omit-frame-pointer
    -fno-sanitize-recover=all)
  target_link_options(starhorizon_warnings INTERFACE -fsanitize=address,undefined)
endif()

# Version header, generated in the build tree.
configure_file(cmake/version.hpp.in
  "${CMAKE_CURRENT_BINARY_DIR}/generated/starhorizon/version.hpp" @ONLY)

# starhorizon::geometry -- the header-only geometry core (Eigen only).
add_library(starhorizon_geometry INTERFACE)
add_library(starhorizon::geometry ALIAS starhorizon_geometry)
set_target_properties(starhorizon_geometry PROPERTIES EXPORT_NAME geometry)
target_include_directories(starhorizon_geometry INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(starhorizon_geometry INTERFACE Eigen3::Eigen)
target_compile_features(starhorizon_geometry INTERFACE cxx_std_17)

add_subdirectory(src)
add_subdirectory(apps)
if(STARHORIZON_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(STARHORIZON_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(STARHORIZON_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(STARHORIZON_PYTHON)
  add_subdirectory(python)
endif()
if(STARHORIZON_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: benchmarks not built")
  endif()
endif()

# Install and export: find_package(starhorizon [COMPONENTS geometry library]) gives
# starhorizon::geometry (header-only, Eigen only) and starhorizon::starhorizon, each from its own
# export set, so that a geometry-only consumer needs nothing but Eigen. No installed file holds
# an absolute path: the targets are relative to the package's prefix, the library finds its data
# beside itself, and the CLI its library (README, "Installing").
install(DIRECTORY include/starhorizon DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/starhorizon PATTERN README.md EXCLUDE)
# The documentation, which the headers' @see lines name as installed (share/doc/starhorizon/model.md).
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/generated/starhorizon/version.hpp"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/starhorizon)
install(TARGETS starhorizon_geometry EXPORT starhorizonGeometryTargets)
install(TARGETS starhorizon_lib EXPORT starhorizonTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS starhorizon_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(STARHORIZON_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/starhorizon)
install(EXPORT starhorizonGeometryTargets NAMESPACE starhorizon:: DESTINATION ${STARHORIZON_CMAKE_DIR})
install(EXPORT starhorizonTargets NAMESPACE starhorizon:: DESTINATION ${STARHORIZON_CMAKE_DIR})
# A static library carries its private dependencies to its consumers; a shared one does not.
if(BUILD_SHARED_LIBS)
  set(STARHORIZON_STATIC_LIBRARY OFF)
else()
  set(STARHORIZON_STATIC_LIBRARY ON)
endif()
configure_package_config_file(cmake/starhorizonConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/starhorizonConfig.cmake"
  INSTALL_DESTINATION ${STARHORIZON_CMAKE_DIR})
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/starhorizonConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES
  "${CMAKE_CURRENT_BINARY_DIR}/starhorizonConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/starhorizonConfigVersion.cmake"
  cmake/FindERFA.cmake cmake/FindGeographicLib.cmake cmake/FindNettle.cmake
  DESTINATION ${STARHORIZON_CMAKE_DIR})
