# starhorizon::starhorizon -- the compiled library: astronomy, predictor, estimator, deck, report.
add_library(starhorizon_lib
  version.cpp
  # astronomy: time scales, frames, the star catalog, the JPL ephemeris, the predictor, data files
  astro/time.cpp
  astro/frames.cpp
  astro/data_files.cpp
  astro/data_check.cpp
  astro/star_catalog.cpp
  astro/spk.cpp
  astro/ephemeris.cpp
  astro/force_model.cpp
  astro/predictor.cpp
  # the inputs: card-image decks and scenarios
  deck/card_fields.cpp
  deck/values.cpp
  deck/deck_reader.cpp
  deck/deck_header_cards.cpp
  deck/deck_batch_cards.cpp
  deck/deck_batch_checks.cpp
  deck/deck_checks.cpp
  deck/deck_writer.cpp
  deck/scenario_reader.cpp
  # the estimator: generic, and the star-horizon model
  estimation/bayes_estimator.cpp
  estimation/square_root_update.cpp
  estimation/star_horizon_model.cpp
  # the processor: deck -> marks -> estimates -> verdicts
  processing/solution.cpp
  processing/marks.cpp
  processing/estimate.cpp
  processing/navigation.cpp
  processing/batch_problem.cpp
  processing/process.cpp
  processing/quality.cpp
  # the onboard computer's own incorporation of the marks (Comanche055 P23), replayed
  processing/onboard.cpp
  # beyond the 1970 processor: the simulator, Monte Carlo, plans
  analysis/simulator.cpp
  analysis/monte_carlo.cpp
  analysis/plan.cpp
  # the outputs: report, JSON, CSV
  output/report.cpp
  output/json_output.cpp
  output/csv_output.cpp
  output/analysis_output.cpp
  output/simulation_output.cpp
  output/table_output.cpp
  output/data_check_output.cpp
  # the front ends' shared rules: exit statuses, inputs, option numbers, safe outputs (apps/, python/)
  frontend/exit_status.cpp
  frontend/inputs.cpp
  frontend/numbers.cpp
  frontend/outputs.cpp
)
add_library(starhorizon::starhorizon ALIAS starhorizon_lib)
set_target_properties(starhorizon_lib PROPERTIES
  OUTPUT_NAME starhorizon
  EXPORT_NAME starhorizon
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  POSITION_INDEPENDENT_CODE ON)
target_link_libraries(starhorizon_lib
  PUBLIC starhorizon::geometry
  PRIVATE ERFA::erfa GeographicLib::GeographicLib Nettle::nettle fmt::fmt
    # header-only, used only inside the library: not part of its link interface
    $<BUILD_INTERFACE:Boost::headers> $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:starhorizon_warnings>)
target_compile_features(starhorizon_lib PUBLIC cxx_std_17)
# The library's calls to its own functions go direct, not through the PLT (its functions are not
# meant to be interposed): the compiler may inline across them, and the dynamic loader has fewer
# symbols to resolve at start-up.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(starhorizon_lib PRIVATE -fno-semantic-interposition)
  if(BUILD_SHARED_LIBS)
    target_link_options(starhorizon_lib PRIVATE -Wl,-Bsymbolic-functions)
  endif()
endif()
# The library's internal headers (util/, deck/card_fields.hpp, ...), by their path under src/.
target_include_directories(starhorizon_lib PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The data folder relative to the library's and the executables' folders (data_files.cpp): the
# same in the build tree, which mirrors the install layout, and in a moved installed prefix.
file(RELATIVE_PATH data_from_lib "${CMAKE_INSTALL_FULL_LIBDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/starhorizon")
file(RELATIVE_PATH data_from_bin "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/starhorizon")
if(STARHORIZON_PYTHON)
  # The Python package: the library is linked into starhorizon/_core*.so, the data in starhorizon/data.
  set(data_from_lib "data")
endif()
target_compile_definitions(starhorizon_lib PRIVATE
  STARHORIZON_DATA_FROM_LIB_DIR="${data_from_lib}"
  STARHORIZON_DATA_FROM_BIN_DIR="${data_from_bin}")
target_link_libraries(starhorizon_lib PRIVATE ${CMAKE_DL_LIBS})
