# Examples of the library's use by other programs (built and run by the tests).
add_executable(line_fit line_fit.cpp)
target_link_libraries(line_fit PRIVATE starhorizon::starhorizon starhorizon_warnings)
