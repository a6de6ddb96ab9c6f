#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "mantafsi/caseio/Validation.hpp"

namespace mantafsi::caseio {

/// One case of a sweep: the values it sets and the resulting case document.
struct SweepCase {
    std::vector<std::pair<std::string, nlohmann::json>> parameters;  ///< (JSON pointer, value), in axis order.
    nlohmann::json document;                                          ///< The base with the values set.
};

/// The cases of a sweep, or the reasons it cannot be expanded.
struct SweepExpansion {
    std::vector<std::string> axes;         ///< The varied pointers, in order.
    std::vector<SweepCase> cases;
    std::vector<ValidationError> errors;   ///< Pointers into the sweep document ("/vary/...", "/cases/3/...").
};

/// Expands a sweep document {"base": CASE, "vary": {POINTER: [values…]}} (the product of the
/// value lists, first axis slowest) or {"base": CASE, "cases": [{POINTER: value, …}, …]} (an
/// explicit list, for parameters that change together). Every pointer must name a field the
/// case schema knows (it may be absent from the base and is then added). At most `maxCases`.
/// The expanded documents are not validated here: validate each before running it.
SweepExpansion expandSweep(const nlohmann::json& sweep, std::size_t maxCases);

}  // namespace mantafsi::caseio
