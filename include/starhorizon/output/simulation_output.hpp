#pragma once
/// @file simulation_output.hpp
/// The truth behind a simulated deck as JSON (docs/scenario-format.md, "Truth file").
/// @see share/doc/starhorizon/scenario-format.md "Truth file"

#include <cstdint>
#include <string>

#include "starhorizon/analysis/simulator.hpp"

namespace starhorizon::output {

/// The truth as JSON text: the seed, the deck, and every batch's truth and marks.
std::string truth_json(const analysis::Simulation& simulation, std::uint64_t seed);

}  // namespace starhorizon::output
