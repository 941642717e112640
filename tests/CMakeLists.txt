find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable a layer; each test case is registered with ctest.
function(starhorizon_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE starhorizon::starhorizon GTest::gtest_main
    nlohmann_json::nlohmann_json starhorizon_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    STARHORIZON_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    STARHORIZON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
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
starhorizon_add_test(test_time_frames astro/test_time.cpp astro/test_frames.cpp)
starhorizon_add_test(test_predictor astro/test_predictor.cpp)
starhorizon_add_test(test_estimator processor/test_estimator.cpp processor/test_quality.cpp)
starhorizon_add_test(test_pipeline processor/test_pipeline.cpp)
starhorizon_add_test(test_outputs processor/test_outputs.cpp)
starhorizon_add_test(test_analysis processor/test_analysis.cpp)
target_link_libraries(test_time_frames PRIVATE ERFA::erfa)
starhorizon_add_test(test_star_catalog astro/test_star_catalog.cpp)
target_link_libraries(test_star_catalog PRIVATE ERFA::erfa)
starhorizon_add_test(test_ephemeris astro/test_ephemeris.cpp astro/test_spk_reader.cpp)
target_link_libraries(test_ephemeris PRIVATE ERFA::erfa)
starhorizon_add_test(test_deck deck/test_deck_reader.cpp deck/test_deck_writer.cpp)
target_link_libraries(test_deck PRIVATE GeographicLib::GeographicLib)
# The deck corpus (tests/decks/): each bad deck must fail with its .expected message.
starhorizon_add_test(test_deck_corpus deck/test_deck_corpus.cpp)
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
    apollo8-uncertain-vector)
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
starhorizon_cli_test(ephem.json 0 ARGS ephem ${decks}/apollo10-lunar-approach.deck --json STDOUT "\"states\"")
starhorizon_cli_test(stars 0 ARGS stars STDOUT "B1970.*45    Fomalhaut")
starhorizon_cli_test(stars.json 0 ARGS stars --brcs 1969 --date 1968-12-21 --json STDOUT "\"u_brcs\"")
starhorizon_cli_test(stars.bad_date 2 ARGS stars --date 1968-13-45 STDERR "month")
starhorizon_cli_test(process.consider 0 ARGS process ${decks}/apollo8-uncertain-vector.deck
  STDOUT "CONSIDER COVARIANCE.*NOISE AND CSM VECTOR.*RESIDUAL EDITING")
starhorizon_cli_test(montecarlo 0 ARGS montecarlo ${scenarios}/apollo8-translunar.json --runs 100 --threads 2
  --json ${cli_out}/montecarlo.json STDOUT "NEES MEAN.*CONSISTENT.*INSIDE THE 1-, 2-, 3-SIGMA")
starhorizon_cli_test(montecarlo.vector 0 ARGS montecarlo ${scenarios}/apollo8-uncertain-vector.json --runs 60
  STDOUT "CONSIDER SIGMA")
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
starhorizon_cli_test(verdict.small_batch_blunder_edited 0 ARGS process ${verdict}/small-batch-blunder-edited.deck
  STDOUT "PASS 2  LEAVE-ONE-OUT.*EDITED CARD: 20.*CARD   20 edited in pass 2 \\(leave-one-out\\).*  CONVERGED\n")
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
starhorizon_cli_test(input.missing_ephemeris_plan 2 ARGS plan ${cli_decks}/missing-ephemeris.deck
  STDERR "card 9 \\(EPHEMERIS\\)")
# /dev/zero is no deck: one message at its first byte, in bounded memory (the address space is
# capped at 256 MB where the sanitizers, which reserve terabytes, are not on).
if(STARHORIZON_SANITIZE)
  starhorizon_cli_test(input.dev_zero 2 ARGS process /dev/zero STDERR "byte 0x00 \\(NUL\\): this is not a text file")
else()
  find_program(PRLIMIT prlimit REQUIRED)
  string(REPLACE ";" "@@" zero_command "${PRLIMIT};--as=268435456;$<TARGET_FILE:starhorizon_cli>;process;/dev/zero")
  add_test(NAME cli.input.dev_zero_bounded COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${zero_command}" -DEXPECT_EXIT=2
    "-DEXPECT_STDERR=byte 0x00 \\(NUL\\): this is not a text file" -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_cli.cmake)
endif()
starhorizon_cli_test(simulate.bad_scenario 2 ARGS simulate ${CMAKE_CURRENT_SOURCE_DIR}/decks/bad-scenario.json
  STDERR "batches\\[0\\].sigma_mrad")

# find_package(starhorizon) works from an installed tree: install this build into a scratch
# prefix, then configure, build and run a tiny consumer project against it.
if(STARHORIZON_SANITIZE)
  set(consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install.find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DEXTRA_FLAGS=${consumer_flags}
    -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(install.find_package_consumer PROPERTIES TIMEOUT 300)
