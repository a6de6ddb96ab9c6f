#pragma once

#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "mantafsi/caseio/Validation.hpp"

namespace mantafsi::caseio::detail {

/// Physics and consistency checks on a schema-valid, default-filled document: references
/// (nodes, materials, bodies, parts), geometry consistency, time-step sanity and limits.
/// Returns every problem found.
std::vector<ValidationError> semanticErrors(const nlohmann::json& normalized, const ValidationLimits& limits);

}  // namespace mantafsi::caseio::detail
