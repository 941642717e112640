#pragma once
/// @file analysis_output.hpp
/// The Monte Carlo's and the plans' text (as `starhorizon montecarlo` and `plan` print them) and
/// JSON (docs/json-schema.md).
/// @see share/doc/starhorizon/json-schema.md

#include <iosfwd>
#include <string>

#include "starhorizon/analysis/monte_carlo.hpp"
#include "starhorizon/analysis/plan.hpp"

namespace starhorizon::output {

std::string format_monte_carlo(const analysis::MonteCarloResult& result);
std::string monte_carlo_json(const analysis::MonteCarloResult& result);

/// The plan, text and JSON, written to a stream as they are made (a million marks are not held
/// as one JSON tree), or returned as a string.
void write_plan(std::ostream& out, const analysis::PlanResult& plan);
void write_plan_json(std::ostream& out, const analysis::PlanResult& plan);
std::string format_plan(const analysis::PlanResult& plan);
std::string plan_json(const analysis::PlanResult& plan);

}  // namespace starhorizon::output
