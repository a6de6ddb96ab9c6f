#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace mantafsi::runner {

/// SHA-256 of bytes, lower-case hex.
std::string sha256Hex(std::string_view bytes);

/// Where a result came from: program version and commit, the case as run and its hash
/// (SHA-256 of the normalised case serialised with sorted keys and no spaces).
nlohmann::json provenance(const nlohmann::json& normalizedCase);

}  // namespace mantafsi::runner
