#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace mantafsi::caseio::detail {

/// Follows local "$ref": "#/definitions/<name>" references of the case schema.
const nlohmann::json& resolve(const nlohmann::json& node);

/// Subschema of the case schema describing the document location `tokens` (unescaped reference
/// tokens), or nullptr when the schema says nothing there. With `indicesOnly`, an array is
/// entered only through a numeric token.
const nlohmann::json* subschemaAt(const std::vector<std::string>& tokens, bool indicesOnly = false);

}  // namespace mantafsi::caseio::detail
