#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace mantafsi::store {

/// SHA-256 of `data` as 64 lower-case hex digits (OpenSSL libcrypto).
std::string sha256Hex(std::string_view data);

/// Random bytes from the operating system's CSPRNG, as lower-case hex (2 digits per byte).
/// Throws std::runtime_error if the generator fails (never on a healthy system).
std::string randomHex(std::size_t bytes);

/// A fresh random identifier in the textual form of an RFC 4122 version-4 UUID.
std::string newUuid();

/// A fresh API token: "mfs_" followed by 64 hex digits (256 random bits).
std::string newToken();

}  // namespace mantafsi::store
