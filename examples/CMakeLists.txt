# Examples of the library's use by other programs: built with the project (and run by its tests,
# tests/CMakeLists.txt), or as a project of their own against an installed starhorizon (the
# install test builds them so, tests/consumer/run_consumer_test.cmake):
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/opt/starhorizon
cmake_minimum_required(VERSION 3.20)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(starhorizon_examples LANGUAGES CXX)
  find_package(starhorizon REQUIRED)
endif()

# Another measurement model under the estimator: a straight line, against its closed form.
add_executable(line_fit line_fit.cpp)
# A deck processed in one call (starhorizon::process_file): h, bT, their sigmas, the verdicts.
add_executable(process_deck process_deck.cpp)
foreach(example line_fit process_deck)
  target_link_libraries(${example} PRIVATE starhorizon::starhorizon)
  if(TARGET starhorizon_warnings)  # the project's own warnings, in its build
    target_link_libraries(${example} PRIVATE starhorizon_warnings)
  endif()
  if(STARHORIZON_SANITIZE)  # the sanitizers' build: as the tests' own code, -O0 (tests/CMakeLists.txt)
    target_compile_options(${example} PRIVATE -O0)
  endif()
endforeach()
