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
target_link_libraries(_core PRIVATE starhorizon::starhorizon)
install(TARGETS _core LIBRARY DESTINATION starhorizon COMPONENT python)
install(DIRECTORY "${PROJECT_SOURCE_DIR}/data/" DESTINATION starhorizon/data COMPONENT python
  PATTERN README.md EXCLUDE)
