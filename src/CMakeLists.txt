# starhorizon::starhorizon -- the compiled library: astronomy, predictor, estimator, deck, report.
add_library(starhorizon_lib
  version.cpp
  time.cpp
  frames.cpp
  data_files.cpp
  data_check.cpp
  star_catalog.cpp
  card_fields.cpp
  deck_values.cpp
  deck_reader.cpp
  deck_header_cards.cpp
  deck_batch_cards.cpp
  deck_batch_checks.cpp
  deck_writer.cpp
  spk.cpp
  ephemeris.cpp
  force_model.cpp
  predictor.cpp
  estimator.cpp
  quality.cpp
  process.cpp
  simulator.cpp
  scenario_reader.cpp
  report.cpp
  json_output.cpp
  csv_output.cpp
  analysis.cpp
)
add_library(starhorizon::starhorizon ALIAS starhorizon_lib)
set_target_properties(starhorizon_lib PROPERTIES
  OUTPUT_NAME starhorizon
  EXPORT_NAME starhorizon
  POSITION_INDEPENDENT_CODE ON)
target_link_libraries(starhorizon_lib
  PUBLIC starhorizon::geometry
  PRIVATE ERFA::erfa GeographicLib::GeographicLib OpenSSL::Crypto
    # header-only, used only inside the library: not part of its link interface
    $<BUILD_INTERFACE:Boost::headers> $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:starhorizon_warnings>)
target_compile_features(starhorizon_lib PUBLIC cxx_std_17)
target_compile_definitions(starhorizon_lib PRIVATE
  STARHORIZON_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  STARHORIZON_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/starhorizon")
