# The starhorizon command-line tool: parse -> compute -> format, nothing else.
add_executable(starhorizon_cli starhorizon.cpp)
set_target_properties(starhorizon_cli PROPERTIES OUTPUT_NAME starhorizon INSTALL_RPATH "${STARHORIZON_INSTALL_RPATH}")
target_link_libraries(starhorizon_cli PRIVATE starhorizon::starhorizon CLI11::CLI11 nlohmann_json::nlohmann_json starhorizon_warnings)
