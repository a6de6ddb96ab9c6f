#include "mantafsi/runner/Provenance.hpp"

#include <openssl/evp.h>

#include <stdexcept>

namespace mantafsi::runner {

std::string sha256Hex(std::string_view bytes) {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int length = 0;
    if (EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr) != 1) {
        throw std::runtime_error("SHA-256 failed");
    }
    static const char* hex = "0123456789abcdef";
    std::string out;
    for (unsigned int i = 0; i < length; ++i) {
        out += hex[digest[i] >> 4];
        out += hex[digest[i] & 15];
    }
    return out;
}

nlohmann::json provenance(const nlohmann::json& normalizedCase) {
    // nlohmann::json objects keep keys sorted, so dump() is a canonical form.
    return {{"program", "mantafsi"},
            {"version", MANTAFSI_VERSION},
            {"commit", MANTAFSI_GIT_COMMIT},
            {"caseHash", "sha256:" + sha256Hex(normalizedCase.dump())},
            {"case", normalizedCase}};
}

}  // namespace mantafsi::runner
