#pragma once

#include <filesystem>
#include <nlohmann/json_fwd.hpp>

namespace mantafsi::runner {

/// Draws a stored snapshot for an on-demand render (POST /jobs/{id}/renders): reads the
/// snapshot file, renders it with this thread's off-screen context and writes a PNG.
///
/// `params` is the API's normalised render request: "view" (side | top | back | iso), "layers"
/// (a list of surface, particles, q, slice), "q" (isovalue, 1/s²), "width" and "height"
/// (pixels). Throws std::runtime_error with a message for the user and no file paths: an
/// unreadable snapshot, a layer the snapshot has no data for (a Q isosurface of a snapshot taken
/// before any wake was shed), or an image that cannot be written.
void renderSnapshotImage(const std::filesystem::path& snapshotFile,
                         const std::filesystem::path& pngFile,
                         const nlohmann::json& params);

}  // namespace mantafsi::runner
