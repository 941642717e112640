find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable a layer; each test case is registered with ctest.
function(starhorizon_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE starhorizon::starhorizon GTest::gtest_main
    nlohmann_json::nlohmann_json starhorizon_warnings)
  # tests/ for the test helpers; src/ for the library's internal headers the helpers share
  # (util/normal_random.hpp: the simulator's portable random numbers).
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE
    STARHORIZON_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    STARHORIZON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(STARHORIZON_SANITIZE AND NOT name STREQUAL "test_geometry")
    # The sanitizers' build compiles the tests' own code at -O0 (the library stays at -O1): it
    # nearly halves their compile time, the larger part of that build, and what they run is the
    # library's. Not the geometry tests: they run the header-only core in their own code, 10
    # times slower at -O0.
    target_compile_options(${name} PRIVATE -O0)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

starhorizon_add_test(test_geometry
  geometry/test_ellipsoid.cpp
  geometry/test_horizon_sphere.cpp
  geometry/test_horizon_ellipsoid.cpp
  geometry/test_partials.cpp
  geometry/test_degenerate.cpp
  geometry/test_reference_vectors.cpp)
starhorizon_add_test(test_optics
  geometry/test_optics.cpp
  geometry/test_cdu.cpp)
starhorizon_add_test(test_aberration geometry/test_aberration.cpp)
target_link_libraries(test_aberration PRIVATE ERFA::erfa)
starhorizon_add_test(test_time_frames astro/test_time.cpp astro/test_frames.cpp astro/test_oem_reader.cpp)
starhorizon_add_test(test_predictor astro/test_predictor.cpp)
starhorizon_add_test(test_estimator estimation/test_bayes_estimator.cpp estimation/test_estimator.cpp
  processing/test_quality.cpp)
# The example of another model under the estimator (examples/line_fit.cpp) runs and matches its
# closed form.
if(TARGET line_fit)
  add_test(NAME example.line_fit COMMAND line_fit)
endif()
# The example of a deck processed in one call (examples/process_deck.cpp) prints what the CLI's
# `process --json` holds for the same deck, and exits as the CLI does (tests/examples/): the
# bundled deck (its default), two batches solving for the vector, a suspect solution, no
# solution, a batch outside the ephemeris, a deck that breaks a rule, and no deck at all.
if(TARGET process_deck)
  foreach(deck
      translunar@${PROJECT_SOURCE_DIR}/data/decks/apollo8-translunar.deck
      navigation@${PROJECT_SOURCE_DIR}/data/decks/apollo8-navigation.deck
      suspect@${CMAKE_CURRENT_SOURCE_DIR}/decks/verdict/small-batch-blunder.deck
      not_solved@${CMAKE_CURRENT_SOURCE_DIR}/decks/verdict/no-marks-used.deck
      outside_ephemeris@${CMAKE_CURRENT_SOURCE_DIR}/decks/cli/outside-ephemeris.deck
      bad_deck@${CMAKE_CURRENT_SOURCE_DIR}/decks/bad/unknown_star.deck
      missing_deck@${CMAKE_CURRENT_BINARY_DIR}/examples/no-such.deck)
    string(REPLACE "@" ";" deck "${deck}")
    list(GET deck 0 name)
    list(GET deck 1 path)
    set(default OFF)
    if(name STREQUAL "translunar")
      set(default ON)
    endif()
    add_test(NAME example.process_deck.${name} COMMAND ${CMAKE_COMMAND}
      -DEXAMPLE=$<TARGET_FILE:process_deck> -DCLI=$<TARGET_FILE:starhorizon_cli> -DDECK=${path}
      -DDEFAULT_DECK=${default} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/examples
      -P ${CMAKE_CURRENT_SOURCE_DIR}/examples/compare_process_deck.cmake)
  endforeach()
endif()
# The README's C++ program ("Using the library from C++") as written: built from the README's
# text (reconfigured when it changes), run from the source tree, where its deck path is, and
# compared with the CLI's JSON as process_deck is.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/README.md)
file(READ ${PROJECT_SOURCE_DIR}/README.md readme)
string(FIND "${readme}" "\n## Using the library from C++\n" readme_at)
if(readme_at LESS 0)
  message(FATAL_ERROR "README.md has no section \"Using the library from C++\"")
endif()
string(SUBSTRING "${readme}" ${readme_at} -1 readme)
if(NOT readme MATCHES "\n```cpp\n([^`]*process_file[^`]*)```")
  message(FATAL_ERROR "README.md, \"Using the library from C++\": no ```cpp block that calls process_file")
endif()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/readme/readme_process_file.cpp CONTENT "${CMAKE_MATCH_1}" @ONLY)
add_executable(readme_process_file ${CMAKE_CURRENT_BINARY_DIR}/readme/readme_process_file.cpp)
target_link_libraries(readme_process_file PRIVATE starhorizon::starhorizon starhorizon_warnings)
add_test(NAME readme.process_file COMMAND ${CMAKE_COMMAND}
  -DEXAMPLE=$<TARGET_FILE:readme_process_file> -DCLI=$<TARGET_FILE:starhorizon_cli>
  -DDECK=${PROJECT_SOURCE_DIR}/data/decks/apollo8-translunar.deck -DDEFAULT_DECK=ON
  -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/readme
  -P ${CMAKE_CURRENT_SOURCE_DIR}/examples/compare_process_deck.cmake
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# README's computed observation with the geometry core alone: its includes and alias at file scope,
# its statements as the body of a main that prints what it computed (m in rad, dm/dh in rad/km).
if(NOT readme MATCHES "\n```cpp\n(#include <starhorizon/geometry.hpp>\n[^\n]*\n)([^`]*computed_observation_method1[^`]*)```")
  message(FATAL_ERROR "README.md, \"Using the library from C++\": no ```cpp block of the geometry core")
endif()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/readme/readme_geometry.cpp
  CONTENT "#include <cstdio>\n${CMAKE_MATCH_1}int main() {\n${CMAKE_MATCH_2}std::printf(\"m_rad %.12f dm_dh_rad_per_km %.9g\\n\", obs.m_rad, obs.dm_dh_rad_per_km);\n}\n" @ONLY)
add_executable(readme_geometry ${CMAKE_CURRENT_BINARY_DIR}/readme/readme_geometry.cpp)
target_link_libraries(readme_geometry PRIVATE starhorizon::starhorizon starhorizon_warnings)
add_test(NAME readme.geometry COMMAND readme_geometry)
set_tests_properties(readme.geometry PROPERTIES PASS_REGULAR_EXPRESSION "^m_rad [0-9]\\.[0-9]+ dm_dh_rad_per_km -")
starhorizon_add_test(test_pipeline processing/test_pipeline.cpp processing/test_mark_fixture.cpp
  processing/test_navigation.cpp processing/test_onboard.cpp processing/test_ownership.cpp processing/test_trajectory_file.cpp
  deck/test_scenario_reader.cpp)
starhorizon_add_test(test_outputs output/test_outputs.cpp output/test_regression.cpp output/test_ndm.cpp)
target_link_libraries(test_outputs PRIVATE ERFA::erfa)
starhorizon_add_test(test_analysis analysis/test_analysis.cpp)
# The front ends' shared rules (starhorizon/frontend/): exit statuses, numbers, inputs, outputs;
# a deck file processed in one call (process_file).
starhorizon_add_test(test_frontend frontend/test_frontend.cpp frontend/test_process_file.cpp)
target_link_libraries(test_time_frames PRIVATE ERFA::erfa)
target_link_libraries(test_pipeline PRIVATE ERFA::erfa)  # the OEM fixtures' TDB calendar (eraD2dtf)
starhorizon_add_test(test_star_catalog astro/test_star_catalog.cpp)
target_link_libraries(test_star_catalog PRIVATE ERFA::erfa)
starhorizon_add_test(test_ephemeris astro/test_ephemeris.cpp astro/test_spk_reader.cpp
  astro/test_spk_header_checks.cpp astro/test_spk_trajectory.cpp)
target_link_libraries(test_ephemeris PRIVATE ERFA::erfa)
starhorizon_add_test(test_deck deck/test_deck_reader.cpp deck/test_deck_writer.cpp deck/test_deck_rules.cpp)
target_link_libraries(test_deck PRIVATE GeographicLib::GeographicLib)
# The deck corpus (tests/decks/): each bad deck must fail with its .expected message.
starhorizon_add_test(test_deck_corpus deck/test_deck_corpus.cpp)

# The layers enforced (src/CMakeLists.txt): from each layer's include folder, every lower layer's
# headers are found and no higher layer's.
# A check of the headers' dependencies, not of running code: the Release build's run has it, the
# sanitizers' does not.
if(NOT STARHORIZON_SANITIZE)
  get_target_property(eigen_include Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  list(GET eigen_include 0 eigen_include)
  add_test(NAME layers.upward_includes_do_not_build COMMAND ${CMAKE_COMMAND}
    -DLAYERS_DIR=${PROJECT_BINARY_DIR}/src/layers -DSOURCE_ROOT=${PROJECT_SOURCE_DIR}
    -DCOMPILER=${CMAKE_CXX_COMPILER} -DEIGEN_INCLUDE=${eigen_include}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/layers -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.cmake)
endif()
foreach(t test_deck test_deck_corpus)
  target_compile_definitions(${t} PRIVATE STARHORIZON_TEST_DECKS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/decks")
endforeach()
target_compile_definitions(test_deck_corpus PRIVATE STARHORIZON_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")

# The CLI end to end: exit status and output of every subcommand (tests/cli/run_cli.cmake).
function(starhorizon_cli_test name exit_status)
  cmake_parse_arguments(T "" "STDOUT;STDERR;COMPARE_FILE;COMPARE_WITH" "ARGS" ${ARGN})
  set(defs -DEXPECT_EXIT=${exit_status})
  if(T_STDOUT)
    list(APPEND defs "-DEXPECT_STDOUT=${T_STDOUT}")
  endif()
  if(T_STDERR)
    list(APPEND defs "-DEXPECT_STDERR=${T_STDERR}")
  endif()
  if(T_COMPARE_FILE)
    list(APPEND defs "-DCOMPARE_FILE=${T_COMPARE_FILE}" "-DCOMPARE_WITH=${T_COMPARE_WITH}")
  endif()
  string(REPLACE ";" "@@" command "$<TARGET_FILE:starhorizon_cli>;${T_ARGS}")
  add_test(NAME cli.${name} COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${command}" ${defs}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_cli.cmake)
endfunction()
set(decks ${PROJECT_SOURCE_DIR}/data/decks)
set(scenarios ${PROJECT_SOURCE_DIR}/data/scenarios)
set(cli_out ${CMAKE_CURRENT_BINARY_DIR}/cli)
file(MAKE_DIRECTORY ${cli_out})
starhorizon_cli_test(version 0 ARGS --version STDOUT "^starhorizon ${PROJECT_VERSION}")
starhorizon_cli_test(help 0 ARGS --help STDOUT "star-horizon.*process.*ephem.*stars.*simulate.*montecarlo.*plan")
starhorizon_cli_test(no_command 1 STDERR "subcommand")
starhorizon_cli_test(unknown_option 1 ARGS process --frobnicate x.deck STDERR "frobnicate")
foreach(deck apollo8-translunar apollo8-sequential apollo10-lunar-approach apollo8-machine-marks
    apollo8-uncertain-vector apollo8-navigation apollo8-onboard)
  starhorizon_cli_test(process.${deck} 0 ARGS process ${decks}/${deck}.deck --json ${cli_out}/${deck}.json
    --csv ${cli_out}/${deck}.csv STDOUT "SUMMARY OF SOLUTIONS.*CONVERGED")
  starhorizon_cli_test(simulate.${deck} 0 ARGS simulate ${scenarios}/${deck}.json --seed 1
    --deck ${cli_out}/${deck}.deck COMPARE_FILE ${cli_out}/${deck}.deck COMPARE_WITH ${decks}/${deck}.deck)
endforeach()
starhorizon_cli_test(process.report_file 0 ARGS process ${decks}/apollo8-translunar.deck --report ${cli_out}/report.txt)
starhorizon_cli_test(process.missing_deck 2 ARGS process ${cli_out}/no-such.deck STDERR "cannot")
starhorizon_cli_test(process.bad_deck 2 ARGS process ${CMAKE_CURRENT_SOURCE_DIR}/decks/bad/unknown_star.deck
  STDERR "card [0-9]+, field 2 \\(star\\)")
starhorizon_cli_test(ephem 0 ARGS ephem ${decks}/apollo8-translunar.deck STDOUT "BATCH TLC1.*GET 004:00:00.000")
starhorizon_cli_test(ephem.json 0 ARGS ephem ${decks}/apollo10-lunar-approach.deck --json - STDOUT "\"states\"")
starhorizon_cli_test(stars 0 ARGS stars STDOUT "B1970.*45    Fomalhaut")
starhorizon_cli_test(stars.json 0 ARGS stars --brcs 1969 --date 1968-12-21 --json - STDOUT "\"u_brcs\"")
starhorizon_cli_test(stars.bad_date 2 ARGS stars --date 1968-13-45 STDERR "month")
starhorizon_cli_test(process.consider 0 ARGS process ${decks}/apollo8-uncertain-vector.deck
  STDOUT "CONSIDER COVARIANCE.*NOISE AND CSM VECTOR.*RESIDUAL EDITING.*SIG H \\(KM\\)  CONSIDER    BT \\(MRAD\\)  SIG BT \\(MRAD\\)  CONSIDER")
starhorizon_cli_test(montecarlo 0 ARGS montecarlo ${scenarios}/apollo8-translunar.json --runs 100 --threads 2
  --json ${cli_out}/montecarlo.json STDOUT "NEES MEAN.*CONSISTENT.*INSIDE THE 1-, 2-, 3-SIGMA")
starhorizon_cli_test(montecarlo.vector 0 ARGS montecarlo ${scenarios}/apollo8-uncertain-vector.json --runs 60
  STDOUT "CONSIDER SIGMA")
# A batch that solves for the vector: the NEES over all eight solved parameters inside its bounds
# (200 runs; under the sanitizers, whose Debug build is 100 times slower, 6 runs and the table only).
if(STARHORIZON_SANITIZE)
  starhorizon_cli_test(montecarlo.navigation 0 ARGS montecarlo ${scenarios}/apollo8-navigation.json --runs 6
    --threads 2 STDOUT "BATCH TLCNAV1.*NEES MEAN [0-9.]+ \\(8 PARAMETERS\\).*BATCH TLCNAV2.*\\(8 PARAMETERS\\)")
else()
  starhorizon_cli_test(montecarlo.navigation 0 ARGS montecarlo ${scenarios}/apollo8-navigation.json --runs 200
    --threads 2 STDOUT "BATCH TLCNAV1.*NEES MEAN [0-9.]+ \\(8 PARAMETERS\\).*CONSISTENT.*BATCH TLCNAV2.*\\(8 PARAMETERS\\)[^\n]*CONSISTENT")
endif()
starhorizon_cli_test(process.onboard 0 ARGS process ${decks}/apollo8-onboard.deck
  STDOUT "ONBOARD REPLAY.*WITH THE LOADED ALTITUDE.*WITH THE GROUND H.*ONBOARD - GROUND")
starhorizon_cli_test(montecarlo.too_few_runs 1 ARGS montecarlo ${scenarios}/apollo8-translunar.json --runs 1
  STDERR "runs")
starhorizon_cli_test(plan.scenario 0 ARGS plan ${scenarios}/apollo8-translunar.json --json ${cli_out}/plan.json
  STDOUT "PLANNED.*INFORMATION")
starhorizon_cli_test(plan.deck 0 ARGS plan ${decks}/apollo10-lunar-approach.deck STDOUT "BATCH LUNAR1.*PLANNED")
# Verdicts (tests/decks/verdict/): damaged decks that solve, but whose answer a careful analyst
# rejects, are never CONVERGED with exit status 0.
set(verdict ${CMAKE_CURRENT_SOURCE_DIR}/decks/verdict)
starhorizon_cli_test(verdict.position_in_km 5 ARGS process ${verdict}/position-in-km.deck
  STDOUT "SUSPECT: the residuals are far above.*outside cislunar space.*STATUS.*  SUSPECT\n.*  SUSPECT\n"
  STDERR "suspect")
starhorizon_cli_test(verdict.no_marks_used 3 ARGS process ${verdict}/no-marks-used.deck --json ${cli_out}/no-marks-used.json
  STDOUT "ESTIMATE STOPPED, NO SOLUTION: iteration 1: no marks used.*LUNAR1 +1 +- +- +- +- +- +0  NO MARKS USED")
starhorizon_cli_test(verdict.small_batch_blunder 5 ARGS process ${verdict}/small-batch-blunder.deck
  STDOUT "SUSPECT: card 19 is [0-9.e+]+ sigma off the fit of the other marks.*  SUSPECT\n")
starhorizon_cli_test(verdict.onboard_suspect 5 ARGS process ${verdict}/onboard-suspect.deck --json ${cli_out}/onboard-suspect.json
  STDOUT "WITH THE LOADED ALTITUDE.*    SUSPECT: 23 marks with \\|DELTAQ\\| above 5 sigma.*TLCP23 .*CONVERGED\n.*TLCP23        ONBOARD REPLAY SUSPECT: with the loaded altitude"
  STDERR "an ONBOARD replay is suspect")
starhorizon_cli_test(verdict.small_batch_blunder_edited 0 ARGS process ${verdict}/small-batch-blunder-edited.deck
  STDOUT "PASS 2  LEAVE-ONE-OUT.*EDITED CARD: 20.*CARD   20 edited in pass 2 \\(leave-one-out\\).*  CONVERGED\n")
# The documents' report excerpts are the reports' (tests/docs/excerpt.cmake: each line found, in
# order, in the output of the command that made it).
function(starhorizon_doc_excerpt_test name doc after)
  cmake_parse_arguments(T "" "" "ARGS" ${ARGN})
  string(REPLACE ";" "@@" args "${T_ARGS}")
  add_test(NAME docs.${name} COMMAND ${CMAKE_COMMAND} "-DCLI=$<TARGET_FILE:starhorizon_cli>"
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DDOC=${doc} "-DAFTER=${after}" "-DARGS=${args}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/docs/excerpt.cmake)
endfunction()
starhorizon_doc_excerpt_test(readme_make_run README.md "An excerpt (132 columns"
  ARGS process data/decks/apollo8-translunar.deck)
starhorizon_doc_excerpt_test(readme_vector_cards README.md "(from `data/decks/apollo8-navigation.deck`"
  ARGS process data/decks/apollo8-navigation.deck)
starhorizon_doc_excerpt_test(readme_onboard README.md "(from `data/decks/apollo8-onboard.deck`)"
  ARGS process data/decks/apollo8-onboard.deck)
# Every `starhorizon ...` command of README.md and docs/*.md runs as written (tests/docs/commands.cmake).
# In the Release build's run only: under the sanitizers its Monte Carlos take minutes, and the
# cli tests run the same code.
if(NOT STARHORIZON_SANITIZE)
  add_test(NAME docs.commands COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:starhorizon_cli>
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/docs-commands
    -P ${CMAKE_CURRENT_SOURCE_DIR}/docs/commands.cmake)
endif()
# The complete example deck of docs/deck-format.md processes as written, every solution CONVERGED.
starhorizon_cli_test(docs.deck_format_example 0 ARGS process ${CMAKE_CURRENT_SOURCE_DIR}/decks/good/two-batches-both-methods.deck
  STDOUT "  TLC1 +1 [^\n]* CONVERGED\n  TLC1 +2 [^\n]* CONVERGED\n  TLC2 +1 [^\n]* CONVERGED\n")
# The solved vector at another epoch (docs/model.md §6): SOLVE ... VECTOR AT on the first batch,
# the last mark by default for the second (it carries the first's vector), in the report and the
# summary.
starhorizon_cli_test(process.vector_at 0 ARGS process ${CMAKE_CURRENT_SOURCE_DIR}/decks/good/solve-vector-at.deck
  STDOUT "THE SOLVED VECTOR PREDICTED TO 012:00:00.000 \\(SOLVE CARD 23: VECTOR AT\\)[^\n]*\n    VECTOR 012:00:00.000 EARTH\n    POSITION .*THE SOLVED VECTOR PREDICTED TO 018:45:00.000 \\(THE LAST MARK, CARD 81: THE BATCH CARRIES A SOLVED VECTOR\\).*\n  TLCNAV1 [^\n]*\n +AT 012:00:00.000 +SIG R +15.3[0-9]+ +2.5[0-9]+ +2.2[0-9]+ KM.*\n  TLCNAV2 [^\n]*\n +AT 018:45:00.000 +SIG R +17.6[0-9]+ ")
# What the marks do not determine (docs/model.md §9, observability): UNDETERMINED, exit status 5,
# and the words say which parameter and how to proceed.
starhorizon_cli_test(verdict.near_horizon_only 5 ARGS process ${verdict}/near-horizon-only.deck
  STDOUT "OBSERVABILITY .*FAIL.*SUSPECT: the marks do not determine bT: they give 0.9[0-9] % of its information.*add far-horizon marks \\(every mark here is near-horizon\\).*LUNAR1 +1 .*UNDETERMINED\n"
  STDERR "suspect")
starhorizon_cli_test(verdict.near_horizon_no_apriori 5 ARGS process ${verdict}/near-horizon-no-apriori.deck
  STDOUT "SUSPECT: the marks do not separate h from bT: they are correlated at \\+0.999.*LUNAR1 +1 .*UNDETERMINED\n")
starhorizon_cli_test(verdict.vecsigma_in_metres 5 ARGS process ${verdict}/vecsigma-in-metres.deck
  STDOUT "INPUT HINT: card 15 \\(VECSIGMA\\) gives the CSM vector a position sigma of 3000 km.*SUSPECT: .*velocity sigma of 3 km/s.*SUSPECT: the marks do not separate x from vx: they are correlated at -0.999.*TLCNAV1 +1 .*UNDETERMINED\n")
starhorizon_cli_test(plan.undetermined 5 ARGS plan ${verdict}/near-horizon-only.deck
  STDOUT "OBSERVABILITY  FROM THE MARKS h 100.0% bias 0.9% .*UNDETERMINED\n  UNDETERMINED: the marks do not determine bT"
  STDERR "suspect")
# Checks that cannot be fooled: marks of no weight, sigmas overstated, a star outside the field.
starhorizon_cli_test(verdict.weightless_marks 5 ARGS process ${verdict}/weightless-marks.deck
  STDOUT "0/30 MARKS WEIGH.*SUSPECT: only 0 of the 30 marks used carry weight.*TLC1 +1 .*UNDETERMINED\n.*TLC1 +2 .*UNDETERMINED\n")
starhorizon_cli_test(verdict.sigma_in_counts 5 ARGS process ${verdict}/sigma-in-counts.deck
  STDOUT "SUSPECT: the residuals are far below the sextant.s sigma SC: S = 0.09[0-9]* for 30 degrees of freedom.*TLC1 +1 .*SUSPECT\n")
starhorizon_cli_test(verdict.shaft_zeroed 5 ARGS process ${verdict}/shaft-zeroed.deck
  STDOUT "FIELD OF VIEW .*FAIL.*SUSPECT: 27 marks of method 2 have the star outside the sextant's field.*TLC1 +1 .*CONVERGED\n.*TLC1 +2 .*SUSPECT\n")
# Units that cannot be mistaken: VECSIGMA echoed with its units, and a hint where a sigma or the
# VELOCITY looks keyed in the wrong unit.
starhorizon_cli_test(verdict.vecsigma_velocity_in_m_s 5 ARGS process ${verdict}/vecsigma-velocity-in-m-s.deck
  STDOUT "VECTOR SIGMAS AS READ \\(CARD 15 \\(VECSIGMA\\)\\).*VX VY VZ  3 3 3 KM/S = 3000 3000 3000 M/S.*SUSPECT: card 15 \\(VECSIGMA\\) gives the CSM vector a velocity sigma of 3 km/s = 3000 m/s.*TLCVU +1 .*SUSPECT\n")
starhorizon_cli_test(verdict.lunar_velocity_in_km_s 3 ARGS process ${verdict}/lunar-velocity-in-km-s.deck
  STDOUT "INPUT HINT: the VECTOR's velocity, 2.053 km/s at 28584 km from the Moon, would leave the Moon at 1.97 km/s.*LUNAR1 +1 .*NO MARKS USED")
starhorizon_cli_test(verdict.velocity_in_km_s 5 ARGS process ${verdict}/velocity-in-km-s.deck
  STDOUT "SUSPECT: the VECTOR's velocity, 19.17 km/s at 6700 km from the Earth, would leave the Earth at 15.8 km/s.*keyed in km/s it is")
# A Monte Carlo with no successful run has no statistics: not consistent, exit status 3.
starhorizon_cli_test(verdict.montecarlo_no_runs 3 ARGS montecarlo ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/verdict/one-mark.json
  --runs 10 STDOUT "0 RUNS \\(10 FAILED\\)\n  NO STATISTICS: FEWER THAN 2 SUCCESSFUL RUNS, NOT CONSISTENT" STDERR "no statistics")
# The uncertain-vector Monte Carlo with EDIT 4: editing judges each residual with the considered
# vector's part of its scatter, so it edits almost no good mark and stays consistent.
# (1000 runs; the sanitizers' build, 100 times slower, leaves it to the Release build.)
if(NOT STARHORIZON_SANITIZE)
  starhorizon_cli_test(montecarlo.vector_edited 0 ARGS montecarlo ${scenarios}/apollo8-uncertain-vector.json --runs 1000
    STDOUT "EDITED MARKS A RUN  MEAN 0.00[0-9].*NEES MEAN 1.9[0-9]+ .* CONSISTENT\n.*EDITED MARKS A RUN  MEAN 0.00[0-9].* CONSISTENT\n")
endif()
# Truncated, corrupted and plainly wrong inputs (tests/decks/bad/, tests/decks/cli/).
set(bad ${CMAKE_CURRENT_SOURCE_DIR}/decks/bad)
set(cli_decks ${CMAKE_CURRENT_SOURCE_DIR}/decks/cli)
starhorizon_cli_test(input.truncated_deck 2 ARGS process ${bad}/truncated.deck
  STDERR "truncated.deck: no END card: the deck may be truncated")
starhorizon_cli_test(input.physical_values 2 ARGS process ${bad}/physical_values.deck
  STDERR "card 5 \\(POSITION\\): the position puts the CSM inside the Earth.*card 19, field 2 \\(radius\\): '1738090'")
starhorizon_cli_test(input.scenario_given_to_process 2 ARGS process ${scenarios}/apollo8-translunar.json
  STDERR "this is JSON, not a deck of cards.*'starhorizon simulate'")
starhorizon_cli_test(input.missing_ephemeris 2 ARGS process ${cli_decks}/missing-ephemeris.deck
  STDERR "missing-ephemeris.deck: card 9 \\(EPHEMERIS\\): SPK file '.*nothere.bsp': no such file")
# A deck beyond the ephemeris: process cannot solve it, and plan cannot plan it: status 3 both.
starhorizon_cli_test(input.outside_ephemeris 3 ARGS process ${cli_decks}/outside-ephemeris.deck
  STDOUT "BATCH NOT PROCESSED: predictor span 2045-12-21")
starhorizon_cli_test(input.outside_ephemeris_plan 3 ARGS plan ${cli_decks}/outside-ephemeris.deck
  STDOUT "NO PLAN: the batch could not be processed: predictor span 2045-12-21")
starhorizon_cli_test(input.missing_ephemeris_plan 2 ARGS plan ${cli_decks}/missing-ephemeris.deck
  STDERR "card 9 \\(EPHEMERIS\\)")
# Threads beyond the documented limit are a bad command line (not an abort).
starhorizon_cli_test(montecarlo.too_many_threads 1 ARGS montecarlo ${scenarios}/apollo8-translunar.json --runs 10
  --threads 300 STDERR "--threads '300' is not a whole number from 0 to 64")
# /dev/zero is no deck: one message at its first byte, in bounded memory (the address space is
# capped at 256 MB where the sanitizers, which reserve terabytes, are not on).
if(STARHORIZON_SANITIZE)
  starhorizon_cli_test(input.dev_zero 2 ARGS process /dev/zero STDERR "byte 0x00 \\(NUL\\): this is not a text file")
else()
  find_program(PRLIMIT prlimit REQUIRED)
  string(REPLACE ";" "@@" zero_command "${PRLIMIT};--as=268435456;$<TARGET_FILE:starhorizon_cli>;process;/dev/zero")
  add_test(NAME cli.input.dev_zero_bounded COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${zero_command}" -DEXPECT_EXIT=2
    "-DEXPECT_STDERR=byte 0x00 \\(NUL\\): this is not a text file" -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_cli.cmake)
  # A hundred million Monte Carlo runs start in the same 256 MB (they would need 5 GB kept): still
  # running after 4 s, and killed by the timeout (status 124), not out of memory.
  find_program(TIMEOUT timeout REQUIRED)
  string(REPLACE ";" "@@" runs_command
    "${TIMEOUT};4;${PRLIMIT};--as=268435456;$<TARGET_FILE:starhorizon_cli>;montecarlo;${scenarios}/apollo8-translunar.json;--runs;100000000;--threads;2")
  # Out of memory: exit status 4 and a message, never an abort, and no temporary file left (the
  # plan of a 30,000-mark deck where the address space is 50 MB: it needs about 72 MB, and
  # starts in less than 30).
  file(READ ${PROJECT_SOURCE_DIR}/bench/scenarios/hundred-thousand-marks.json hundred_thousand)
  string(REPLACE "\"count\": 100000" "\"count\": 30000" thirty_thousand "${hundred_thousand}")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/thirty-thousand-marks.json "${thirty_thousand}")
  add_test(NAME cli.thirty_thousand_mark_deck COMMAND starhorizon_cli simulate ${CMAKE_CURRENT_BINARY_DIR}/thirty-thousand-marks.json
    --deck ${CMAKE_CURRENT_BINARY_DIR}/thirty-thousand-marks.deck --truth /dev/null)
  set_tests_properties(cli.thirty_thousand_mark_deck PROPERTIES FIXTURES_SETUP thirty_thousand_mark_deck)
  string(REPLACE ";" "@@" oom_command "${PRLIMIT};--as=52428800;$<TARGET_FILE:starhorizon_cli>;plan;big.deck;--json;out.json")
  add_test(NAME cli.outputs.plan_json_out_of_memory COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${oom_command}" -DEXPECT_EXIT=4
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/outputs/out_of_memory "-DCOPY=${CMAKE_CURRENT_BINARY_DIR}/thirty-thousand-marks.deck>big.deck"
    -DABSENT=out.json "-DEXPECT_STDERR=^starhorizon: out of memory\n$" -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_outputs.cmake)
  set_tests_properties(cli.outputs.plan_json_out_of_memory PROPERTIES FIXTURES_REQUIRED thirty_thousand_mark_deck)
  # Long work shows progress: that deck solving for the vector over 40 iterations (5 s in Release)
  # prints process's progress line on standard error, the batch, method, fit and iteration.
  add_test(NAME cli.process.progress_line COMMAND sh -c
    "sed -e 's/^ITERATIONS 6/ITERATIONS 40\\nSOLVE H BIAS VECTOR/' -e 's/^METHOD BOTH/METHOD 1/' -e 's/^BATCH TLC1/VECSIGMA 2 2 2 0.002 0.002 0.002\\nBATCH TLC1/' '${CMAKE_CURRENT_BINARY_DIR}/thirty-thousand-marks.deck' >'${CMAKE_CURRENT_BINARY_DIR}/progress.deck' && '$<TARGET_FILE:starhorizon_cli>' process '${CMAKE_CURRENT_BINARY_DIR}/progress.deck' --report /dev/null")
  set_tests_properties(cli.process.progress_line PROPERTIES FIXTURES_REQUIRED thirty_thousand_mark_deck
    PASS_REGULAR_EXPRESSION "\rprocess: batch TLC1 \\(1 of 1\\), method 1, fit 1, iteration [0-9]+ of 40")
  add_test(NAME cli.montecarlo.hundred_million_runs_bounded COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${runs_command}"
    -DEXPECT_EXIT=124 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_cli.cmake)
endif()
# Outputs are never inputs, written whole or not at all, and a failed write is an error
# (tests/cli/run_outputs.cmake runs each case in a scratch folder of its own).
function(starhorizon_output_test name exit_status)
  cmake_parse_arguments(T "" "STDOUT;STDERR;STDOUT_FILE" "ARGS;PREPARE;COPY;LINK;UNCHANGED;ABSENT;PRESENT;ENV" ${ARGN})
  set(defs -DEXPECT_EXIT=${exit_status} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/outputs/${name})
  foreach(v STDOUT STDERR)
    if(T_${v})
      list(APPEND defs "-DEXPECT_${v}=${T_${v}}")
    endif()
  endforeach()
  if(T_STDOUT_FILE)
    list(APPEND defs "-DSTDOUT_FILE=${T_STDOUT_FILE}")
  endif()
  foreach(v PREPARE COPY LINK UNCHANGED ABSENT PRESENT ENV)
    string(REPLACE ";" "@@" joined "${T_${v}}")
    list(APPEND defs "-D${v}=${joined}")
  endforeach()
  string(REPLACE ";" "@@" command "$<TARGET_FILE:starhorizon_cli>;${T_ARGS}")
  add_test(NAME cli.outputs.${name} COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${command}" ${defs}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_outputs.cmake)
endfunction()
set(deck ${decks}/apollo8-translunar.deck)
set(scenario ${scenarios}/apollo8-translunar.json)
# A deck with one solution of the vector (the navigation deck's first batch alone), and the
# navigation deck with every mark's weight 0 (no marks used: its vector is not solved).
file(READ ${decks}/apollo8-navigation.deck navigation_text)
string(REGEX REPLACE "BATCH TLCNAV2.*END" "END" one_batch "${navigation_text}")
set(translunar_vector_deck ${CMAKE_CURRENT_BINARY_DIR}/one-vector-solution.deck)
file(WRITE ${translunar_vector_deck} "${one_batch}")
string(REGEX REPLACE "(OBS [^\n]*) 1\n" "\\1 0\n" unsolved "${one_batch}")
set(unsolved_vector_deck ${CMAKE_CURRENT_BINARY_DIR}/unsolved-vector.deck)
file(WRITE ${unsolved_vector_deck} "${unsolved}")
foreach(option report json csv)
  starhorizon_output_test(process_${option}_over_the_deck 1 ARGS process x.deck --${option} x.deck
    COPY ${deck}>x.deck UNCHANGED x.deck STDERR "--${option} 'x.deck' is the deck 'x.deck', an input: refusing to overwrite it")
endforeach()
# The trajectory file a TRAJECTORY card (or a scenario's "trajectory") names is an input too.
set(oem_deck ${PROJECT_SOURCE_DIR}/data/decks/apollo8-translunar-oem.deck)
set(oem_file ${PROJECT_SOURCE_DIR}/data/trajectories/apollo8-translunar.oem)
foreach(command process ephem)
  starhorizon_output_test(${command}_json_over_the_trajectory_file 1 ARGS ${command} decks/x.deck --json trajectories/apollo8-translunar.oem
    COPY ${oem_deck}>decks/x.deck ${oem_file}>trajectories/apollo8-translunar.oem UNCHANGED trajectories/apollo8-translunar.oem
    STDERR "is the deck's TRAJECTORY file '[^']*apollo8-translunar.oem', an input: refusing to overwrite it")
endforeach()
starhorizon_output_test(process_json_through_a_symlink_to_the_deck 1 ARGS process x.deck --json link.json
  COPY ${deck}>x.deck LINK x.deck>link.json UNCHANGED x.deck STDERR "--json 'link.json' is the deck")
starhorizon_output_test(process_report_and_json_one_file 1 ARGS process x.deck --report out.txt --json ./out.txt
  COPY ${deck}>x.deck ABSENT out.txt STDERR "--report 'out.txt' and --json './out.txt' are the same file")
# (standard output appended to the deck: the shell's >>, which execute_process cannot do)
add_test(NAME cli.outputs.process_stdout_appended_to_the_deck COMMAND ${CMAKE_COMMAND}
  "-DCOMMAND=sh@@-c@@'$<TARGET_FILE:starhorizon_cli>' process x.deck >> x.deck" -DEXPECT_EXIT=1
  -DWORK=${CMAKE_CURRENT_BINARY_DIR}/outputs/stdout_appended "-DCOPY=${deck}>x.deck" -DUNCHANGED=x.deck
  "-DEXPECT_STDERR=--report - \\(standard output\\) is the deck" -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_outputs.cmake)
starhorizon_output_test(process_two_outputs_on_stdout 1 ARGS process x.deck --report - --json -
  COPY ${deck}>x.deck STDERR "would mix on standard output")
starhorizon_output_test(process_json_on_stdout_alone 0 ARGS process x.deck --json - --csv out.csv
  COPY ${deck}>x.deck PRESENT out.csv STDOUT "^[{].*\"batches\"")
starhorizon_output_test(process_failing_json_leaves_no_report 2 ARGS process x.deck --report out.txt --json /dev/full
  COPY ${deck}>x.deck ABSENT out.txt STDERR "cannot write --json '/dev/full': No space left on device")
starhorizon_output_test(process_json_in_a_missing_folder 2 ARGS process x.deck --csv out.csv --json nowhere/x.json
  COPY ${deck}>x.deck ABSENT out.csv STDERR "cannot write --json 'nowhere/x.json': No such file or directory")
starhorizon_output_test(process_writes_every_output 0 ARGS process x.deck --report out.txt --json out.json --csv out.csv
  COPY ${deck}>x.deck PRESENT out.txt out.json out.csv UNCHANGED x.deck)
starhorizon_output_test(simulate_deck_over_the_scenario 1 ARGS simulate s.json --deck s.json
  COPY ${scenario}>s.json UNCHANGED s.json STDERR "--deck 's.json' is the scenario")
starhorizon_output_test(simulate_truth_over_the_scenario 1 ARGS simulate s.json --deck d.deck --truth s.json
  COPY ${scenario}>s.json UNCHANGED s.json ABSENT d.deck STDERR "--truth 's.json' is the scenario")
starhorizon_output_test(simulate_deck_and_truth_one_file 1 ARGS simulate s.json --deck f --truth f
  COPY ${scenario}>s.json ABSENT f STDERR "--deck 'f' and --truth 'f' are the same file")
starhorizon_output_test(montecarlo_json_over_the_scenario 1 ARGS montecarlo s.json --runs 2 --json s.json
  COPY ${scenario}>s.json UNCHANGED s.json STDERR "--json 's.json' is the scenario")
starhorizon_output_test(plan_json_over_the_scenario 1 ARGS plan s.json --json s.json
  COPY ${scenario}>s.json UNCHANGED s.json STDERR "--json 's.json' is the scenario")
starhorizon_output_test(plan_json_over_the_deck 1 ARGS plan x.deck --json x.deck
  COPY ${deck}>x.deck UNCHANGED x.deck STDERR "--json 'x.deck' is the deck")
# The CCSDS messages (docs/ndm.md): one OPM a solution of the vector, named by batch and method,
# and the OEM; a deck that solves no vector is a bad command line before any work; an OPM that
# cannot be written leaves nothing behind; an unsolved vector writes no message but the report.
set(navigation ${decks}/apollo8-navigation.deck)
starhorizon_output_test(process_opm_and_oem 0 ARGS process x.deck --opm nav.opm --oem nav.oem --report out.txt
  COPY ${navigation}>x.deck PRESENT nav.TLCNAV1.m1.opm nav.TLCNAV2.m1.opm nav.oem out.txt ABSENT nav.opm)
starhorizon_output_test(process_opm_without_a_solved_vector 1 ARGS process x.deck --opm x.opm --report out.txt
  COPY ${deck}>x.deck ABSENT x.opm out.txt STDERR "--opm 'x.opm': the deck solves for no CSM vector")
starhorizon_output_test(process_oem_without_a_solved_vector 1 ARGS process x.deck --oem x.oem
  COPY ${deck}>x.deck ABSENT x.oem STDERR "--oem 'x.oem': the deck solves for no CSM vector.*ephem --oem")
starhorizon_output_test(process_opm_in_a_missing_folder 2 ARGS process x.deck --opm nowhere/nav.opm --report out.txt
  COPY ${navigation}>x.deck ABSENT out.txt STDERR "cannot write --opm 'nowhere/nav.TLCNAV1.m1.opm': No such file")
starhorizon_output_test(process_opm_over_the_deck 1 ARGS process x.deck --opm x.deck
  COPY ${translunar_vector_deck}>x.deck UNCHANGED x.deck STDERR "--opm 'x.deck' is the deck 'x.deck', an input")
starhorizon_output_test(process_two_opms_on_stdout 1 ARGS process x.deck --opm -
  COPY ${navigation}>x.deck STDERR "--opm -: the deck has 2 solutions of the CSM vector and an OPM holds one")
starhorizon_output_test(process_opm_of_an_unsolved_vector 3 ARGS process x.deck --opm nav.opm --report out.txt
  COPY ${unsolved_vector_deck}>x.deck PRESENT out.txt ABSENT nav.opm
  STDERR "--opm and --oem not written: batch TLCNAV1, method 1 did not solve for the vector")
starhorizon_cli_test(process.opm_stdout 0 ARGS process ${translunar_vector_deck} --opm - --opm-covariance RTN
  STDOUT "^CCSDS_OPM_VERS = 3.0\n.*ORIGINATOR = STARHORIZON\n.*REF_FRAME = EME2000\nTIME_SYSTEM = UTC\n.*COV_REF_FRAME = RTN\nCX_X = ")
starhorizon_cli_test(process.opm_bad_frame 1 ARGS process ${navigation} --opm x.opm --opm-frame GCRF STDERR "GCRF")
starhorizon_cli_test(process.oem_bad_step 1 ARGS process ${navigation} --oem x.oem --oem-step 0
  STDERR "--oem-step '0' is not a whole number from 1 to 86400")
starhorizon_cli_test(ephem.oem 0 ARGS ephem ${decks}/apollo10-lunar-approach.deck --oem - --oem-frame ICRF
  STDOUT "^CCSDS_OEM_VERS = 3.0\n.*META_START\n.*CENTER_NAME = MOON\nREF_FRAME = ICRF\n.*INTERPOLATION = HERMITE\nINTERPOLATION_DEGREE = 7\nMETA_STOP\n")
# Standard output that cannot be written is an error, for every subcommand.
foreach(case "process;x.deck" "ephem;x.deck" "stars" "simulate;s.json" "montecarlo;s.json;--runs;2" "plan;s.json"
    "--help" "--version")
  list(GET case 0 first)
  string(REGEX REPLACE "^-+" "" first "${first}")
  starhorizon_output_test(${first}_to_dev_full 2 ARGS ${case} STDOUT_FILE /dev/full
    COPY ${deck}>x.deck ${scenario}>s.json STDERR "cannot write")
endforeach()
# Every file a command reads is an input, the bundled data included (here a copy of it, named by
# STARHORIZON_DATA_DIR, so that a failure cannot write over data/): the star catalog, the SPK
# excerpt, its provenance; and a checked SPK file's provenance.
set(bundled_stars ${PROJECT_SOURCE_DIR}/data/stars/apollo-navigation-stars.tsv)
set(bundled_provenance ${PROJECT_SOURCE_DIR}/data/ephemeris/de440-1960-2040.provenance)
set(data_copy data/stars/apollo-navigation-stars.tsv data/ephemeris/de440-1960-2040.provenance)
set(copy_data ${bundled_stars}>data/stars/apollo-navigation-stars.tsv
  ${bundled_provenance}>data/ephemeris/de440-1960-2040.provenance
  ${PROJECT_SOURCE_DIR}/data/ephemeris/de440-1960-2040.bsp>data/ephemeris/de440-1960-2040.bsp)
starhorizon_output_test(check_ephemeris_json_over_the_bundled_provenance 1
  ARGS check-ephemeris --json @WORK@/data/ephemeris/de440-1960-2040.provenance ENV STARHORIZON_DATA_DIR=@WORK@/data
  COPY ${copy_data} UNCHANGED ${data_copy}
  STDERR "--json '.*/data/ephemeris/de440-1960-2040.provenance' is (its provenance file|the bundled data file) '")
starhorizon_output_test(check_ephemeris_json_over_its_provenance 1 ARGS check-ephemeris x.bsp --report x.provenance
  COPY ${PROJECT_SOURCE_DIR}/data/ephemeris/de440-1960-2040.bsp>x.bsp ${bundled_provenance}>x.provenance
  UNCHANGED x.provenance STDERR "--report 'x.provenance' is its provenance file 'x.provenance', an input")
starhorizon_output_test(process_csv_over_the_bundled_star_catalog 1
  ARGS process x.deck --csv @WORK@/data/stars/apollo-navigation-stars.tsv ENV STARHORIZON_DATA_DIR=@WORK@/data
  COPY ${deck}>x.deck ${copy_data} UNCHANGED ${data_copy} STDERR "is the bundled data file")
starhorizon_output_test(simulate_truth_over_the_bundled_provenance 1
  ARGS simulate s.json --deck d.deck --truth @WORK@/data/ephemeris/de440-1960-2040.provenance
  ENV STARHORIZON_DATA_DIR=@WORK@/data COPY ${scenario}>s.json ${copy_data} UNCHANGED ${data_copy} ABSENT d.deck
  STDERR "--truth '.*de440-1960-2040.provenance' is the bundled data file")
add_test(NAME cli.outputs.check_ephemeris_stdout_appended_to_the_bundled_provenance COMMAND ${CMAKE_COMMAND}
  "-DCOMMAND=sh@@-c@@'$<TARGET_FILE:starhorizon_cli>' check-ephemeris >> data/ephemeris/de440-1960-2040.provenance"
  -DEXPECT_EXIT=1 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/outputs/stdout_appended_to_provenance "-DENV=STARHORIZON_DATA_DIR=@WORK@/data"
  "-DCOPY=${bundled_stars}>data/stars/apollo-navigation-stars.tsv@@${bundled_provenance}>data/ephemeris/de440-1960-2040.provenance@@${PROJECT_SOURCE_DIR}/data/ephemeris/de440-1960-2040.bsp>data/ephemeris/de440-1960-2040.bsp"
  -DUNCHANGED=data/ephemeris/de440-1960-2040.provenance
  "-DEXPECT_STDERR=--report - \\(standard output\\) is" -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_outputs.cmake)
# A signal while the outputs are written (the report's temporary file written, the --json FIFO
# waiting for a reader) removes the temporary file, and the command ends by the signal; SIGPIPE
# from a reader that went away, the same (tests/cli/signal_during_write.sh).
foreach(signal TERM INT HUP PIPE)
  add_test(NAME cli.outputs.sig${signal}_during_the_write_leaves_nothing
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/signal_during_write.sh $<TARGET_FILE:starhorizon_cli> ${deck}
      ${CMAKE_CURRENT_BINARY_DIR}/outputs/sig${signal} ${signal})
  set_tests_properties(cli.outputs.sig${signal}_during_the_write_leaves_nothing PROPERTIES TIMEOUT 60)
endforeach()
# Two commands that write the same files at once publish one's outputs or the other's, never a
# mix: 40 pairs of `simulate --deck same.deck` with seeds 1 and 2 (tests/cli/concurrent_simulate.sh;
# 10 under the sanitizers, whose Debug build is far slower; f23eb49 mixed 5 to 9 of 30).
if(STARHORIZON_SANITIZE)
  set(concurrent_tries 10)
else()
  set(concurrent_tries 40)
endif()
add_test(NAME cli.outputs.concurrent_simulations_publish_whole_sets
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/concurrent_simulate.sh $<TARGET_FILE:starhorizon_cli> ${scenario}
    ${CMAKE_CURRENT_BINARY_DIR}/outputs/concurrent ${concurrent_tries})
set_tests_properties(cli.outputs.concurrent_simulations_publish_whole_sets PROPERTIES TIMEOUT 300)
# Corrupted ephemeris files: a copy of the bundled excerpt with one byte of a Moon coefficient
# flipped (mid-1969, the Apollo 10 deck's days) is bad input naming the segment and the record,
# for the processor (EPHEMERIS card) and for check-ephemeris; the bundled file passes.
add_executable(flip_spk_byte tools/flip_spk_byte.cpp)
target_link_libraries(flip_spk_byte PRIVATE starhorizon::starhorizon starhorizon_warnings)
set(bundled_spk ${PROJECT_SOURCE_DIR}/data/ephemeris/de440-1960-2040.bsp)
file(READ ${decks}/apollo10-lunar-approach.deck lunar_deck)
string(REPLACE "OPTICS NOTE\n" "OPTICS NOTE\nEPHEMERIS flip.bsp\n" lunar_deck "${lunar_deck}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/lunar-flip.deck "${lunar_deck}")
# The byte is flipped in the record of the deck's marks (1969-05-21): records are checked when
# first used (a corrupted record no mark uses is found by check-ephemeris, below).
starhorizon_output_test(process_corrupted_ephemeris 2 ARGS process lunar.deck
  COPY ${CMAKE_CURRENT_BINARY_DIR}/lunar-flip.deck>lunar.deck ${bundled_spk}>flip.bsp
  PREPARE $<TARGET_FILE:flip_spk_byte> flip.bsp 301 3 -966114000 3 6
  STDERR "lunar.deck: card [0-9]+ \\(EPHEMERIS\\): SPK file '.*flip.bsp': segment 'DE-0440LE-0440' \\(Moon \\[301\\] relative to Earth-Moon barycentre \\[3\\]\\): record [0-9]+ of 7398 is corrupted")
starhorizon_output_test(check_corrupted_ephemeris 2 ARGS check-ephemeris flip.bsp
  COPY ${bundled_spk}>flip.bsp PREPARE $<TARGET_FILE:flip_spk_byte> flip.bsp 301 3 -962000000 3 6
  STDERR "record [0-9]+ of 7398 is corrupted: records [0-9]+ and [0-9]+ do not join")
starhorizon_cli_test(check_ephemeris.bundled 0 ARGS check-ephemeris
  STDOUT "301/3 .*7398 RECORDS.*SHA-256  d322039913abe2d8a9de96c2d55db12bd34a09913a314ed4636518253902da08  OK.*RESULT: OK")
# A copy whose bytes are intact but whose provenance says otherwise fails the checksum.
file(READ ${PROJECT_SOURCE_DIR}/data/ephemeris/de440-1960-2040.provenance provenance)
string(REPLACE "d322039913" "0000000000" provenance "${provenance}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/altered.provenance "${provenance}")
starhorizon_output_test(check_ephemeris_checksum 2 ARGS check-ephemeris de440.bsp
  COPY ${bundled_spk}>de440.bsp ${CMAKE_CURRENT_BINARY_DIR}/altered.provenance>de440.provenance
  STDOUT "SHA-256  d322.*DIFFERS: THE PROVENANCE SAYS 0000000000.*RESULT: THE FILE IS NOT" STDERR "size or SHA-256 differs")
# Bad scenarios (tests/scenarios/bad/): exit status 2 and the key path, from every subcommand
# that reads a scenario, never a raw library message or exit status 4.
set(bad_scenarios ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/bad)
starhorizon_cli_test(simulate.bad_scenario 2 ARGS simulate ${bad_scenarios}/wrong_types.json
  STDERR "batches\\[0\\].sigma_mrad")
foreach(command simulate montecarlo plan)
  starhorizon_cli_test(${command}.same_times 2 ARGS ${command} ${bad_scenarios}/same_times.json
    STDERR "batches\\[0\\].sightings\\[1\\].time: 004:00:00.000 is also the time of a mark before it")
  starhorizon_cli_test(${command}.number_overflow 2 ARGS ${command} ${bad_scenarios}/number_overflow.json
    STDERR "^number_overflow.json: line 4, column [0-9]+: number overflow parsing '1e400'")
  starhorizon_cli_test(${command}.coercion 2 ARGS ${command} ${bad_scenarios}/coercion.json
    STDERR "'2.7' is not a whole number.*'1.9' is not 1, 2 or BOTH.*machine_marks: expected true or false")
  starhorizon_cli_test(${command}.stars_not_an_array 2 ARGS ${command} ${bad_scenarios}/stars_not_an_array.json
    STDERR "stars: expected an array, got 5")
  starhorizon_cli_test(${command}.vector_inside_the_earth 2 ARGS ${command} ${bad_scenarios}/vector_inside_the_earth.json
    STDERR "vector: the position puts the CSM inside the Earth")
  # The campaign's findings on f23eb49 (tests/scenarios/bad/): bad input naming its key path,
  # exit 2, from every command that reads a scenario (the readers' own tests: tests/deck/).
  starhorizon_cli_test(${command}.nested_too_deep 2 ARGS ${command} ${bad_scenarios}/nested_too_deep.json
    STDERR "^nested_too_deep.json: line 1, column 44: arrays and objects nested more than 32 deep")
  starhorizon_cli_test(${command}.duplicate_keys 2 ARGS ${command} ${bad_scenarios}/duplicate_keys.json
    STDERR "batches\\[0\\].sigma_mrad: the key is given twice in its object")
  # (plan takes a file that does not begin with '{' for a deck: the deck reader says the same)
  starhorizon_cli_test(${command}.byte_order_mark 2 ARGS ${command} ${bad_scenarios}/byte_order_mark.json
    STDERR "^byte_order_mark.json: (line|card) 1, column 1: the file begins with a UTF-8 byte-order mark")
  starhorizon_cli_test(${command}.empty_sightings 2 ARGS ${command} ${bad_scenarios}/empty_sightings.json
    STDERR "batches\\[0\\].sightings: batch 'B' has no marks")
  starhorizon_cli_test(${command}.beyond_the_ephemeris 2 ARGS ${command} ${bad_scenarios}/beyond_the_ephemeris.json
    STDERR "vector.time: the epoch .* is outside the bundled ephemeris.*batches\\[0\\].sightings\\[0\\].time")
  starhorizon_cli_test(${command}.position_beyond_any_trajectory 2 ARGS ${command}
    ${bad_scenarios}/position_beyond_any_trajectory.json STDERR "vector: the position puts the CSM 1e\\+308 km")
  starhorizon_cli_test(${command}.true_vector_inside_the_earth 2 ARGS ${command}
    ${bad_scenarios}/true_vector_inside_the_earth.json STDERR "true_vector_offset: the true position")
endforeach()
# Nested 60,000 deep (it overflowed the stack: exit 139), and a scenario of endless blanks or NUL
# bytes (read to the 10 MB limit, no further).
string(REPEAT "[" 60000 open_brackets)
string(REPEAT "]" 60000 close_brackets)
file(WRITE ${cli_out}/nested-60000.json "${open_brackets}${close_brackets}\n")
foreach(command simulate montecarlo)
  starhorizon_cli_test(${command}.nested_60000 2 ARGS ${command} ${cli_out}/nested-60000.json
    STDERR "^nested-60000.json: line 1, column 33: arrays and objects nested more than 32 deep")
endforeach()
# (plan reads a file that does not begin with '{' as a deck)
starhorizon_cli_test(plan.nested_60000 2 ARGS plan ${cli_out}/nested-60000.json
  STDERR "^nested-60000.json: this is JSON, not a deck of cards \\(its first card begins with '\\['\\)")
# (in 256 MB of address space where the sanitizers, which reserve terabytes, are not on)
set(bounded "")
if(NOT STARHORIZON_SANITIZE)
  set(bounded "'${PRLIMIT}' --as=268435456 ")
endif()
foreach(command simulate montecarlo)
  add_test(NAME cli.${command}.endless_blanks COMMAND ${CMAKE_COMMAND}
    "-DCOMMAND=sh@@-c@@tr '[:cntrl:]' ' ' </dev/zero | timeout 60 ${bounded}'$<TARGET_FILE:starhorizon_cli>' ${command} /dev/stdin"
    -DEXPECT_EXIT=2 "-DEXPECT_STDERR=^stdin: more than 10 MB: no scenario is that large"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_cli.cmake)
  starhorizon_cli_test(${command}.dev_zero 2 ARGS ${command} /dev/zero STDERR "^zero: more than 10 MB")
endforeach()
starhorizon_cli_test(plan.count_too_large 2 ARGS plan ${bad_scenarios}/plan_count_too_large.json
  STDERR "plan.count: '100000000' makes more sightings than the batch's limit of 60")
# One number rule for every option (starhorizon/frontend/numbers.hpp): a whole number is decimal
# digits only (a bad one is a bad command line), a real number the deck's grammar (--brcs, a deck
# value: bad input as its card would be).
set(translunar_scenario ${scenarios}/apollo8-translunar.json)
foreach(case "runs_hex;--runs;0x10" "runs_plus;--runs;+4" "runs_space;--runs; 4" "runs_exponent;--runs;1e3"
    "threads_hex;--threads;0x2" "threads_plus;--threads;+1" "seed_hex;--seed;0x10" "seed_space;--seed; 1")
  list(GET case 0 name)
  list(GET case 1 option)
  list(GET case 2 value)
  string(REPLACE "+" "\\+" pattern "${value}")
  starhorizon_cli_test(montecarlo.${name} 1 ARGS montecarlo ${translunar_scenario} ${option} ${value}
    STDERR "^starhorizon: ${option} '${pattern}' is not a whole number from [0-9]+ to [0-9]+\n$")
endforeach()
starhorizon_cli_test(simulate.seed_plus 1 ARGS simulate ${translunar_scenario} --seed +1
  STDERR "--seed '\\+1' is not a whole number from 0 to 18446744073709551615")
starhorizon_cli_test(stars.brcs_hex 2 ARGS stars --brcs 0x7B2 STDERR "^--brcs '0x7B2' is not a number\n$")
starhorizon_cli_test(stars.brcs_space 2 ARGS stars --brcs " 1970" STDERR "^--brcs ' 1970' is not a number\n$")
starhorizon_cli_test(stars.brcs_plus 0 ARGS stars --brcs +1969 STDOUT "B1969")
# Telling a deck from a scenario stops after 1,000,000 bytes of white space, and says so.
add_test(NAME cli.input.plan_endless_white_space COMMAND ${CMAKE_COMMAND}
  "-DCOMMAND=sh@@-c@@tr '\\000' ' ' </dev/zero | '$<TARGET_FILE:starhorizon_cli>' plan /dev/stdin" -DEXPECT_EXIT=2
  "-DEXPECT_STDERR=^stdin: the first 1000000 bytes are white space: neither a deck nor a scenario\n$"
  -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_cli.cmake)
set_tests_properties(cli.input.plan_endless_white_space PROPERTIES TIMEOUT 60)
starhorizon_cli_test(simulate.seed_negative 1 ARGS simulate ${scenarios}/apollo8-translunar.json --seed -1
  STDERR "--seed '-1' is not a whole number from 0 to 18446744073709551615")
starhorizon_cli_test(simulate.seed_too_large 1 ARGS simulate ${scenarios}/apollo8-translunar.json --seed 18446744073709551616
  STDERR "--seed '18446744073709551616' is not a whole number")
foreach(year 3000 nan inf)
  starhorizon_cli_test(stars.brcs_${year} 2 ARGS stars --brcs ${year} STDERR "--brcs '.*' is")
endforeach()
starhorizon_cli_test(stars.date_3000 2 ARGS stars --date 3000-01-01 STDERR "--date '3000-01-01': the BRCS of its Besselian year 3000 is outside 1900-2100")

# find_package(starhorizon) works from an installed tree, moved: install this build into a
# scratch prefix, move it, then check it and run the CLI and two consumer projects against it
# (tests/consumer/run_consumer_test.cmake).
# A check of the install and the package, not of the code's memory: the Release build's run has
# it, the sanitizers' does not (the examples it builds run under them in-tree, example.*).
if(NOT STARHORIZON_SANITIZE)
  add_test(NAME install.find_package_consumer
    COMMAND ${CMAKE_COMMAND}
      -DBUILD_DIR=${CMAKE_BINARY_DIR}
      -DSOURCE_ROOT=${PROJECT_SOURCE_DIR}
      -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
      -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
      -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
  set_tests_properties(install.find_package_consumer PROPERTIES TIMEOUT 300)
endif()
