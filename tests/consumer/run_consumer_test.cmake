# Installs BUILD_DIR into a scratch prefix, moves the prefix, and checks that the moved copy
# works on its own: no installed file names the source or build tree or the first prefix; the
# installed CLI finds its library and its data in the moved tree; a consumer project configured
# against it builds, runs, and finds the data there too; the examples (examples/) build against it
# as a project of their own, and process_deck prints what the moved CLI's JSON holds; the docs are
# installed where the headers' @see lines say; and a geometry-only consumer configures with
# nothing but Eigen.
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
set(moved "${WORK_DIR}/moved")
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()
set(ENV{STARHORIZON_DATA_DIR} "")
run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
file(RENAME "${prefix}" "${moved}")

# No installed file holds a path of the machine that built it. (Not in a sanitizer build: the
# sanitizers keep each check's source file for their reports, whatever -ffile-prefix-map says.)
function(regex_of path out)
  string(REGEX REPLACE "([][+.*()^$?|\\\\])" "\\\\\\1" escaped "${path}")
  set(${out} "${escaped}" PARENT_SCOPE)
endfunction()
regex_of("${SOURCE_ROOT}" source_regex)
regex_of("${BUILD_DIR}" build_regex)
regex_of("${prefix}" prefix_regex)
file(GLOB_RECURSE installed LIST_DIRECTORIES false "${moved}/*")
if(SANITIZED)
  set(installed "")
endif()
set(checked 0)
foreach(f IN LISTS installed)
  if(IS_SYMLINK "${f}")
    continue()
  endif()
  file(STRINGS "${f}" hits REGEX "${source_regex}|${build_regex}|${prefix_regex}")
  if(hits)
    message(FATAL_ERROR "${f} holds a path of the build machine: ${hits}")
  endif()
  math(EXPR checked "${checked} + 1")
endforeach()
message("no absolute build path in ${checked} installed files")

# The moved CLI: its library and its data from the moved tree.
run("${moved}/bin/starhorizon" check-ephemeris)
if(NOT run_output MATCHES "CHECK OF THE SPK FILE ${moved}/share/starhorizon/ephemeris/")
  message(FATAL_ERROR "the moved CLI did not read the moved tree's ephemeris:\n${run_output}")
endif()
run("${moved}/bin/starhorizon" process "${moved}/share/starhorizon/decks/apollo8-translunar.deck")

# A consumer of the moved package.
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}/build"
  "-DCMAKE_PREFIX_PATH=${moved}" "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}"
  "-DCMAKE_BUILD_TYPE=${BUILD_TYPE}" "-DCMAKE_CXX_FLAGS=${EXTRA_FLAGS}"
  "-DCMAKE_EXE_LINKER_FLAGS=${EXTRA_FLAGS}")
run(${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run("${WORK_DIR}/build/consumer")
if(NOT run_output MATCHES "ephemeris: ${moved}/share/starhorizon/ephemeris/de440-1960-2040.bsp")
  message(FATAL_ERROR "the consumer did not find the moved tree's data:\n${run_output}")
endif()

# The examples, a project of their own, against the moved package: process_deck, on its default
# deck (the moved tree's), prints the numbers of the moved CLI's JSON (tests/examples/).
run(${CMAKE_COMMAND} -S "${SOURCE_ROOT}/examples" -B "${WORK_DIR}/examples-build"
  "-DCMAKE_PREFIX_PATH=${moved}" "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}"
  "-DCMAKE_BUILD_TYPE=${BUILD_TYPE}" "-DCMAKE_CXX_FLAGS=${EXTRA_FLAGS}"
  "-DCMAKE_EXE_LINKER_FLAGS=${EXTRA_FLAGS}")
run(${CMAKE_COMMAND} --build "${WORK_DIR}/examples-build")
run("${WORK_DIR}/examples-build/line_fit")
run(${CMAKE_COMMAND} "-DEXAMPLE=${WORK_DIR}/examples-build/process_deck" "-DCLI=${moved}/bin/starhorizon"
  "-DDECK=${moved}/share/starhorizon/decks/apollo8-translunar.deck" -DDEFAULT_DECK=ON
  "-DWORK_DIR=${WORK_DIR}/examples-check" -P "${SOURCE_ROOT}/tests/examples/compare_process_deck.cmake")

# The documentation: every file of docs/ installed in share/doc/starhorizon, the same bytes, and
# every document an installed header's @see line names there.
set(docdir "${moved}/share/doc/starhorizon")
file(GLOB docs RELATIVE "${SOURCE_ROOT}/docs" "${SOURCE_ROOT}/docs/*.md")
if(NOT docs)
  message(FATAL_ERROR "no docs/*.md in ${SOURCE_ROOT}")
endif()
foreach(doc IN LISTS docs)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files "${SOURCE_ROOT}/docs/${doc}" "${docdir}/${doc}"
    RESULT_VARIABLE differs)
  if(differs)
    message(FATAL_ERROR "docs/${doc} is not installed as ${docdir}/${doc}")
  endif()
endforeach()
file(GLOB_RECURSE headers "${moved}/include/starhorizon/*.hpp")
set(cited "")
foreach(header IN LISTS headers)
  file(STRINGS "${header}" see_lines REGEX "share/doc/starhorizon/")
  string(REGEX MATCHALL "share/doc/starhorizon/[A-Za-z0-9_.-]+\\.md" names "${see_lines}")
  foreach(name IN LISTS names)
    if(NOT EXISTS "${moved}/${name}")
      message(FATAL_ERROR "${header} names ${name}, which is not installed")
    endif()
    list(APPEND cited "${name}")
  endforeach()
endforeach()
list(REMOVE_DUPLICATES cited)
list(LENGTH cited cited_count)
list(LENGTH docs doc_count)
if(cited_count LESS 5)
  message(FATAL_ERROR "the installed headers name only ${cited_count} installed documents: ${cited}")
endif()
message("${doc_count} documents installed in share/doc/starhorizon; the headers name ${cited_count} of them")

# Geometry only: configures and builds with ERFA, GeographicLib and Nettle out of reach.
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}/geometry" -B "${WORK_DIR}/geometry-build"
  "-DCMAKE_PREFIX_PATH=${moved}" "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}"
  "-DCMAKE_BUILD_TYPE=${BUILD_TYPE}" "-DCMAKE_CXX_FLAGS=${EXTRA_FLAGS}"
  "-DCMAKE_EXE_LINKER_FLAGS=${EXTRA_FLAGS}"
  -DCMAKE_DISABLE_FIND_PACKAGE_ERFA=ON -DCMAKE_DISABLE_FIND_PACKAGE_GeographicLib=ON
  -DCMAKE_DISABLE_FIND_PACKAGE_Nettle=ON)
run(${CMAKE_COMMAND} --build "${WORK_DIR}/geometry-build")
run("${WORK_DIR}/geometry-build/geometry_consumer")
