#pragma once
/// @file analysis_output.hpp
/// The Monte Carlo's and the plans' text (as `starhorizon montecarlo` and `plan` print them) and
/// JSON (docs/json-schema.md).

#include <string>

#include "starhorizon/analysis/monte_carlo.hpp"
#include "starhorizon/analysis/plan.hpp"

namespace starhorizon {

std::string format_monte_carlo(const analysis::MonteCarloResult& result);
std::string monte_carlo_json(const analysis::MonteCarloResult& result);

std::string format_plan(const analysis::PlanResult& plan);
std::string plan_json(const analysis::PlanResult& plan);

}  // namespace starhorizon
