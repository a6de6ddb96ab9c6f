#pragma once

// Private to the Beast translation units (HttpServer.cpp, the fuzz target): the one place that
// turns a Beast message into the transport-independent Request.

#include <boost/beast/http.hpp>
#include <cctype>

#include "mantafsi/http/Message.hpp"

namespace mantafsi::http::detail {

/// Moves a parsed Beast request into a Request (header names lower-cased).
inline Request toRequest(boost::beast::http::request<boost::beast::http::string_body>&& in) {
    Request r;
    r.method = std::string(in.method_string());
    r.target = std::string(in.target());
    r.headers.reserve(8);
    for (const auto& f : in) {
        std::string name(f.name_string());
        for (auto& c : name)
            c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        r.headers.emplace_back(std::move(name), std::string(f.value()));
    }
    r.body = std::move(in.body());
    return r;
}

}  // namespace mantafsi::http::detail
