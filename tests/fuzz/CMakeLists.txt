# The readers' libFuzzer targets (STARHORIZON_FUZZ, clang only; `make fuzz` runs each).
foreach(target fuzz_deck fuzz_scenario fuzz_oem fuzz_spk)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE starhorizon::starhorizon starhorizon_warnings)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
