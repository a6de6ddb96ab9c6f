#include "mantafsi/caseio/Sweep.hpp"

#include "JsonPointer.hpp"
#include "SchemaLookup.hpp"

namespace mantafsi::caseio {

using nlohmann::json;

namespace {

/// Whether the case schema describes the location `pointer` (array indices allowed).
bool schemaKnows(const std::string& pointer) {
    json::json_pointer p;
    try {
        p = json::json_pointer(pointer);
    } catch (const json::exception&) {
        return false;
    }
    if (p.empty()) return false;
    std::vector<std::string> tokens;
    for (; !p.empty(); p.pop_back()) tokens.insert(tokens.begin(), p.back());
    return detail::subschemaAt(tokens, true) != nullptr;
}

bool setAt(json& doc, const std::string& pointer, const json& value) {
    try {
        doc[json::json_pointer(pointer)] = value;
        return true;
    } catch (const json::exception&) {
        return false;
    }
}

}  // namespace

SweepExpansion expandSweep(const json& sweep, std::size_t maxCases) {
    SweepExpansion out;
    if (!sweep.is_object() || !sweep.contains("base") || !sweep["base"].is_object()) {
        out.errors.push_back({"/base", "required: the base case document (an object)"});
        return out;
    }
    const bool hasVary = sweep.contains("vary");
    const bool hasCases = sweep.contains("cases");
    if (hasVary == hasCases) {
        out.errors.push_back({"", "give either \"vary\" ({POINTER: [values]}) or \"cases\" ([{POINTER: value}]), not both"});
        return out;
    }
    for (const auto& [key, unused] : sweep.items()) {
        if (key != "base" && key != "vary" && key != "cases" && key != "maxParallel" && key != "description") {
            out.errors.push_back({"/" + detail::escapePointerToken(key), "unknown member; expected base, vary or cases, maxParallel, description"});
        }
    }
    const json& base = sweep["base"];
    if (hasVary) {
        const json& vary = sweep["vary"];
        if (!vary.is_object() || vary.empty()) {
            out.errors.push_back({"/vary", "expected an object mapping JSON pointers into the case to arrays of values"});
            return out;
        }
        std::vector<const json*> lists;
        std::size_t total = 1;
        for (const auto& [pointer, values] : vary.items()) {
            const std::string where = "/vary/" + detail::escapePointerToken(pointer);
            if (!schemaKnows(pointer)) out.errors.push_back({where, "\"" + pointer + "\" names no field of the case schema"});
            if (!values.is_array() || values.empty()) {
                out.errors.push_back({where, "expected a non-empty array of values"});
                continue;
            }
            out.axes.push_back(pointer);
            lists.push_back(&values);
            total *= values.size();
            if (total > maxCases) {
                out.errors.push_back({"/vary", "the sweep has more than " + std::to_string(maxCases) + " cases"});
                return out;
            }
        }
        if (!out.errors.empty()) return out;
        for (std::size_t index = 0; index < total; ++index) {
            SweepCase c;
            c.document = base;
            std::size_t rest = index;
            for (std::size_t a = lists.size(); a-- > 0;) {
                const json& v = (*lists[a])[rest % lists[a]->size()];
                rest /= lists[a]->size();
                c.parameters.insert(c.parameters.begin(), {out.axes[a], v});
            }
            for (const auto& [p, v] : c.parameters) setAt(c.document, p, v);
            out.cases.push_back(std::move(c));
        }
        return out;
    }
    const json& cases = sweep["cases"];
    if (!cases.is_array() || cases.empty()) {
        out.errors.push_back({"/cases", "expected a non-empty array of {POINTER: value} objects"});
        return out;
    }
    if (cases.size() > maxCases) {
        out.errors.push_back({"/cases", "the sweep has more than " + std::to_string(maxCases) + " cases"});
        return out;
    }
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const std::string where = "/cases/" + std::to_string(i);
        if (!cases[i].is_object() || cases[i].empty()) {
            out.errors.push_back({where, "expected an object {POINTER: value, …}"});
            continue;
        }
        SweepCase c;
        c.document = base;
        for (const auto& [pointer, value] : cases[i].items()) {
            if (!schemaKnows(pointer)) {
                out.errors.push_back({where + "/" + detail::escapePointerToken(pointer), "\"" + pointer + "\" names no field of the case schema"});
                continue;
            }
            if (i == 0) out.axes.push_back(pointer);
            c.parameters.push_back({pointer, value});
            setAt(c.document, pointer, value);
        }
        out.cases.push_back(std::move(c));
    }
    return out;
}

}  // namespace mantafsi::caseio
