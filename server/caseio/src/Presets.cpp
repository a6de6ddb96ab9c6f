#include "mantafsi/caseio/Presets.hpp"

#include <algorithm>
#include <utility>

#include <nlohmann/json.hpp>

namespace mantafsi::caseio {
namespace embedded {
extern const std::vector<std::pair<std::string_view, std::string_view>> kExamples;
}

const std::vector<Preset>& presets() {
    static const std::vector<Preset> all = [] {
        std::vector<Preset> out;
        for (const auto& [name, text] : embedded::kExamples) {
            const auto doc = nlohmann::json::parse(text);
            out.push_back({std::string(name), doc.value("description", std::string()), text});
        }
        std::sort(out.begin(), out.end(), [](const Preset& a, const Preset& b) { return a.name < b.name; });
        return out;
    }();
    return all;
}

std::optional<Preset> findPreset(std::string_view name) {
    for (const auto& p : presets()) {
        if (p.name == name) return p;
    }
    return std::nullopt;
}

}  // namespace mantafsi::caseio
