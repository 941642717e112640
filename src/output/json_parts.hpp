#pragma once
// Internal: JSON objects that more than one of the output layer's writers give (the report's
// JSON and the plan's). Not installed.

#include <nlohmann/json.hpp>

#include "starhorizon/processing/quality.hpp"

namespace starhorizon::output {

/// The observability check (docs/json-schema.md, `checks.observability`): each solved
/// parameter's share of its information from marks, the largest correlation, the marks that
/// carry weight.
nlohmann::json observability_json(const processing::ObservabilityCheck& check);

}  // namespace starhorizon::output
