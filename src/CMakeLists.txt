# starhorizon::starhorizon -- the compiled library, built from one object library per layer
# (README, "Structure"). Each layer sees only its own headers and those of the layers below it:
# it is compiled against a folder of the build tree (layers/NAME) that links those header folders
# and nothing else, so that an include that reaches up a layer fails to build. Lowest first:
#
#   geometry    header-only (include/starhorizon/geometry, CMakeLists.txt: starhorizon::geometry)
#   astro       time scales, frames, the star catalog, the JPL ephemeris, the predictor, data files
#   deck        the inputs: card-image decks and scenarios                     (astro)
#   estimation  the estimator: generic, and the star-horizon model             (geometry only)
#   processing  deck -> marks -> estimates -> verdicts, the onboard replay     (astro, deck, estimation)
#   analysis    beyond the 1970 processor: the simulator, Monte Carlo, plans   (and processing)
#   output      the report, JSON, CSV and tables: every formatter              (and analysis)
#   frontend    the front ends' shared rules: exit statuses, inputs, option    (and output)
#               numbers, safe outputs (apps/, python/); a deck file processed
#               in one call (process_file), the entry point of a program
#
# Every layer may include the base headers (starhorizon/error.hpp, constants.hpp, geometry.hpp,
# version.hpp) and the library's internal utilities (src/util/). starhorizon/starhorizon.hpp,
# everything a program needs to process a deck, includes the top layer: it is no base header.
set(starhorizon_layer_astro_uses)
set(starhorizon_layer_data_files_uses astro)
set(starhorizon_layer_deck_uses astro)
set(starhorizon_layer_estimation_uses)
set(starhorizon_layer_processing_uses astro deck estimation)
set(starhorizon_layer_analysis_uses astro deck estimation processing)
set(starhorizon_layer_output_uses astro deck estimation processing analysis)
set(starhorizon_layer_frontend_uses astro deck estimation processing analysis output)

set(starhorizon_include "${PROJECT_SOURCE_DIR}/include/starhorizon")
set(starhorizon_generated "${PROJECT_BINARY_DIR}/generated/starhorizon")

# The data folder relative to the library's and the executables' folders (data_files.cpp): the
# same in the build tree, which mirrors the install layout, and in a moved installed prefix.
file(RELATIVE_PATH data_from_lib "${CMAKE_INSTALL_FULL_LIBDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/starhorizon")
file(RELATIVE_PATH data_from_bin "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/starhorizon")
if(STARHORIZON_PYTHON)
  # The Python package: the library is linked into starhorizon/_core*.so, the data in starhorizon/data.
  set(data_from_lib "data")
endif()

# The folder a layer is compiled against: layers/NAME/include/starhorizon/ (the base headers, the
# geometry core, the layer's own and its lower layers' header folders) and layers/NAME/src/ (util/
# and the internal headers of the same layers), each entry a symbolic link to the source tree.
function(starhorizon_layer_folder name out)
  set(root "${CMAKE_CURRENT_BINARY_DIR}/layers/${name}")
  file(REMOVE_RECURSE "${root}")
  file(MAKE_DIRECTORY "${root}/include/starhorizon" "${root}/src")
  foreach(header error.hpp constants.hpp geometry.hpp geometry)
    file(CREATE_LINK "${starhorizon_include}/${header}" "${root}/include/starhorizon/${header}" SYMBOLIC)
  endforeach()
  file(CREATE_LINK "${starhorizon_generated}/version.hpp" "${root}/include/starhorizon/version.hpp" SYMBOLIC)
  file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/util" "${root}/src/util" SYMBOLIC)
  foreach(layer IN LISTS starhorizon_layer_${name}_uses ITEMS ${name})
    if(EXISTS "${starhorizon_include}/${layer}")
      file(CREATE_LINK "${starhorizon_include}/${layer}" "${root}/include/starhorizon/${layer}" SYMBOLIC)
    endif()
    if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${layer}")
      file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/${layer}" "${root}/src/${layer}" SYMBOLIC)
    endif()
  endforeach()
  set(${out} "${root}" PARENT_SCOPE)
endfunction()

# A layer's object library, starhorizon_layer_NAME, compiled as the library is (position
# independent: the objects go into the shared library and into the Python module's archive).
function(starhorizon_layer name)
  starhorizon_layer_folder(${name} root)
  set(target starhorizon_layer_${name})
  add_library(${target} OBJECT ${ARGN})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PRIVATE "${root}/include" "${root}/src")
  target_link_libraries(${target} PRIVATE Eigen3::Eigen ERFA::erfa GeographicLib::GeographicLib
    Nettle::nettle fmt::fmt Boost::headers nlohmann_json::nlohmann_json starhorizon_warnings)
  target_compile_features(${target} PRIVATE cxx_std_17)
  # The library's calls to its own functions go direct, not through the PLT (its functions are
  # not meant to be interposed): the compiler may inline across them, and the dynamic loader has
  # fewer symbols to resolve at start-up.
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -fno-semantic-interposition)
  endif()
endfunction()

starhorizon_layer(astro
  version.cpp  # the version (version.hpp, a base header), in the lowest layer
  astro/time.cpp
  astro/frames.cpp
  astro/data_check.cpp
  astro/star_catalog.cpp
  astro/daf.cpp  # the DAF/SPK file level, shared by the two SPK readers
  astro/spk.cpp
  astro/spk_trajectory.cpp  # the CSM trajectory from an SPK file (TrajectoryFile)
  astro/ephemeris.cpp
  astro/force_model.cpp
  astro/predictor.cpp
  astro/oem.cpp
  astro/file_trajectory.cpp)
# Where the bundled data is, the one object that depends on how the library is packaged (a
# shared library, or the Python module: python/CMakeLists.txt compiles its own).
starhorizon_layer(data_files astro/data_files.cpp)
target_compile_definitions(starhorizon_layer_data_files PRIVATE
  STARHORIZON_DATA_FROM_LIB_DIR="${data_from_lib}"
  STARHORIZON_DATA_FROM_BIN_DIR="${data_from_bin}")
starhorizon_layer(deck
  deck/card_fields.cpp
  deck/values.cpp
  deck/deck_reader.cpp
  deck/deck_header_cards.cpp
  deck/deck_batch_cards.cpp
  deck/deck_batch_checks.cpp
  deck/deck_checks.cpp
  deck/deck_writer.cpp
  deck/scenario_reader.cpp)
starhorizon_layer(estimation
  estimation/bayes_estimator.cpp
  estimation/square_root_update.cpp
  estimation/star_horizon_model.cpp)
starhorizon_layer(processing
  processing/solution.cpp
  processing/marks.cpp
  processing/estimate.cpp
  processing/navigation.cpp
  processing/batch_problem.cpp
  processing/process.cpp
  processing/quality.cpp
  processing/trajectory.cpp
  # the onboard computer's own incorporation of the marks (Comanche055 P23), replayed
  processing/onboard.cpp)
starhorizon_layer(analysis
  analysis/simulator.cpp
  analysis/monte_carlo.cpp
  analysis/plan.cpp)
starhorizon_layer(output
  output/report.cpp
  output/json_output.cpp
  output/ndm_output.cpp
  output/csv_output.cpp
  output/analysis_output.cpp
  output/simulation_output.cpp
  output/table_output.cpp
  output/data_check_output.cpp)
starhorizon_layer(frontend
  frontend/exit_status.cpp
  frontend/inputs.cpp
  frontend/numbers.cpp
  frontend/outputs.cpp
  frontend/process_file.cpp)

set(starhorizon_layers astro deck estimation processing analysis output frontend)
set(starhorizon_objects)
foreach(layer IN LISTS starhorizon_layers)
  list(APPEND starhorizon_objects $<TARGET_OBJECTS:starhorizon_layer_${layer}>)
endforeach()

add_library(starhorizon_lib ${starhorizon_objects} $<TARGET_OBJECTS:starhorizon_layer_data_files>)
add_library(starhorizon::starhorizon ALIAS starhorizon_lib)
set_target_properties(starhorizon_lib PROPERTIES
  OUTPUT_NAME starhorizon
  EXPORT_NAME starhorizon
  LINKER_LANGUAGE CXX
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  POSITION_INDEPENDENT_CODE ON)
target_link_libraries(starhorizon_lib
  PUBLIC starhorizon::geometry
  PRIVATE ERFA::erfa GeographicLib::GeographicLib Nettle::nettle fmt::fmt ${CMAKE_DL_LIBS}
    $<BUILD_INTERFACE:starhorizon_warnings>)
target_compile_features(starhorizon_lib PUBLIC cxx_std_17)
if(BUILD_SHARED_LIBS AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_link_options(starhorizon_lib PRIVATE -Wl,-Bsymbolic-functions)
endif()

# The same objects but data_files' as a static archive, for the Python module (`make python`
# links it instead of compiling the library again: python/CMakeLists.txt,
# STARHORIZON_PREBUILT_ARCHIVE). Not installed.
add_library(starhorizon_python_archive STATIC EXCLUDE_FROM_ALL ${starhorizon_objects})
set_target_properties(starhorizon_python_archive PROPERTIES LINKER_LANGUAGE CXX)
