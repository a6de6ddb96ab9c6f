#pragma once

#include <string>
#include <string_view>

namespace mantafsi::caseio::detail {

/// Escapes one reference token for a JSON pointer (RFC 6901: '~' → "~0", '/' → "~1").
inline std::string escapePointerToken(std::string_view token) {
    std::string out;
    out.reserve(token.size());
    for (char ch : token) {
        if (ch == '~') out += "~0";
        else if (ch == '/') out += "~1";
        else out += ch;
    }
    return out;
}

}  // namespace mantafsi::caseio::detail
