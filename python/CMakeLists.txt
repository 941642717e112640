# The Python package's extension module, starhorizon._core (pyproject.toml: scikit-build-core
# configures the project with STARHORIZON_PYTHON=ON and installs only the "python" component:
# the module beside the package's Python files, and the bundled data under starhorizon/data).
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)

# NOMINSIZE: the header-only geometry core is compiled here, in the vectorised loop: optimised for
# speed as the library is (-O3), not for size (nanobind's default, -Os: 2.3 times slower a sighting).
nanobind_add_module(_core NB_STATIC NOMINSIZE src/module.cpp)
# STARHORIZON_PREBUILT_ARCHIVE: the library's objects from a build of its own, as the static
# archive that build made (src/CMakeLists.txt: starhorizon_python_archive, all but where the data
# is): `make python` links the Release build's instead of compiling the library a second time. The
# module then compiles only that one object itself, with the package's data folder (starhorizon/data).
set(STARHORIZON_PREBUILT_ARCHIVE "" CACHE FILEPATH
  "The library's objects as built by another build tree (libstarhorizon_python_archive.a)")
if(STARHORIZON_PREBUILT_ARCHIVE)
  if(NOT EXISTS "${STARHORIZON_PREBUILT_ARCHIVE}")
    message(FATAL_ERROR "STARHORIZON_PREBUILT_ARCHIVE: no file ${STARHORIZON_PREBUILT_ARCHIVE}")
  endif()
  add_library(starhorizon_prebuilt STATIC IMPORTED)
  set_target_properties(starhorizon_prebuilt PROPERTIES IMPORTED_LOCATION "${STARHORIZON_PREBUILT_ARCHIVE}")
  target_link_libraries(starhorizon_prebuilt INTERFACE starhorizon::geometry
    ERFA::erfa GeographicLib::GeographicLib Nettle::nettle fmt::fmt ${CMAKE_DL_LIBS})
  target_sources(_core PRIVATE $<TARGET_OBJECTS:starhorizon_layer_data_files>)
  target_link_libraries(_core PRIVATE starhorizon_prebuilt)
else()
  target_link_libraries(_core PRIVATE starhorizon::starhorizon)
endif()
install(TARGETS _core LIBRARY DESTINATION starhorizon COMPONENT python)
install(DIRECTORY "${PROJECT_SOURCE_DIR}/data/" DESTINATION starhorizon/data COMPONENT python
  PATTERN README.md EXCLUDE)
