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
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  POSITION_INDEPENDENT_CODE ON)
target_link_libraries(starhorizon_lib
  PUBLIC starhorizon::geometry
  PRIVATE ERFA::erfa GeographicLib::GeographicLib OpenSSL::Crypto
    # header-only, used only inside the library: not part of its link interface
    $<BUILD_INTERFACE:Boost::headers> $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:starhorizon_warnings>)
target_compile_features(starhorizon_lib PUBLIC cxx_std_17)
# The data folder relative to the library's and the executables' folders (data_files.cpp): the
# same in the build tree, which mirrors the install layout, and in a moved installed prefix.
file(RELATIVE_PATH data_from_lib "${CMAKE_INSTALL_FULL_LIBDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/starhorizon")
file(RELATIVE_PATH data_from_bin "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/starhorizon")
target_compile_definitions(starhorizon_lib PRIVATE
  STARHORIZON_DATA_FROM_LIB_DIR="${data_from_lib}"
  STARHORIZON_DATA_FROM_BIN_DIR="${data_from_bin}")
target_link_libraries(starhorizon_lib PRIVATE ${CMAKE_DL_LIBS})
