#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mantafsi::caseio {

/// A bundled example case (schema/examples/<name>.json, embedded at build time).
struct Preset {
    std::string name;         ///< File stem, e.g. "manta-baseline".
    std::string description;  ///< The case's own description field.
    std::string_view text;    ///< The JSON text as shipped.
};

/// Every bundled example, sorted by name.
const std::vector<Preset>& presets();

/// The example called `name`, if any.
std::optional<Preset> findPreset(std::string_view name);

}  // namespace mantafsi::caseio
