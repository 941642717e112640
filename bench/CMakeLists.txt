add_executable(bench_geometry bench_geometry.cpp)
target_link_libraries(bench_geometry PRIVATE starhorizon::geometry benchmark::benchmark_main starhorizon_warnings)
add_executable(bench_ephemeris bench_ephemeris.cpp)
target_link_libraries(bench_ephemeris PRIVATE starhorizon::starhorizon benchmark::benchmark_main starhorizon_warnings)

add_executable(bench_predictor bench_predictor.cpp)
target_link_libraries(bench_predictor PRIVATE starhorizon::starhorizon benchmark::benchmark_main starhorizon_warnings)

add_executable(bench_processor bench_processor.cpp)
target_link_libraries(bench_processor PRIVATE starhorizon::starhorizon benchmark::benchmark_main starhorizon_warnings)
target_compile_definitions(bench_processor PRIVATE STARHORIZON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_analysis bench_analysis.cpp)
target_link_libraries(bench_analysis PRIVATE starhorizon::starhorizon benchmark::benchmark_main starhorizon_warnings)
target_compile_definitions(bench_analysis PRIVATE STARHORIZON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_startup bench_startup.cpp)
target_link_libraries(bench_startup PRIVATE benchmark::benchmark_main starhorizon_warnings)
target_compile_definitions(bench_startup PRIVATE STARHORIZON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_startup starhorizon_cli)

add_executable(bench_onboard bench_onboard.cpp)
target_link_libraries(bench_onboard PRIVATE starhorizon::starhorizon benchmark::benchmark_main starhorizon_warnings)
