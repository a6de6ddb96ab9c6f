#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "mantafsi/store/Store.hpp"

namespace mantafsi::http {

/// A stored snapshot of a job, as an on-demand render can name it.
struct SnapshotRef {
    std::string name;   ///< Artifact name ("snapshot-t0.600.mfsnap").
    double time = 0.0;  ///< Simulated time, s (from the name: millisecond resolution).
};

/// The job's snapshots (artifacts with role "snapshot"), by time.
std::vector<SnapshotRef> snapshotsOf(const std::vector<store::ArtifactRow>& artifacts);

/// One problem in a render request: the JSON pointer into the body and what is wrong.
struct RenderRequestError {
    std::string pointer;
    std::string message;
};

/// A valid render request with every default filled in.
struct NormalizedRender {
    nlohmann::json params;  ///< {time, view, layers, q, width, height}; layers canonical.
    std::string snapshot;   ///< The snapshot drawn (the one at `time`).
    std::string key;        ///< SHA-256 hex of snapshot + params: the cache key.
};

/// Largest image side an on-demand render may ask for, pixels (the renderer's limit).
inline constexpr int kMaxRenderSize = 2048;
/// Smallest image side, pixels (room for the header and colour bars).
inline constexpr int kMinRenderSize = 64;

/// Checks a POST /jobs/{id}/renders body {time, view, layers, q, width, height} (every member
/// optional) against the job's snapshots. Defaults: the last snapshot, view "iso", layers
/// ["surface", "particles"], q = 1 1/s², 1024 × 768. `time` must be within 1 ms of a stored
/// snapshot. Returns std::nullopt with every problem in `errors` when the body is invalid.
std::optional<NormalizedRender> normalizeRenderRequest(const nlohmann::json& body,
                                                       const std::vector<SnapshotRef>& snapshots,
                                                       std::vector<RenderRequestError>& errors);

}  // namespace mantafsi::http
