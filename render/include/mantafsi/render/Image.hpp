#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace mantafsi::render {

/// An 8-bit RGBA image, rows stored top row first, 4 bytes per pixel (R, G, B, A).
struct Image {
    int width = 0;                   ///< Pixels per row.
    int height = 0;                  ///< Number of rows.
    std::vector<std::uint8_t> rgba;  ///< width·height·4 bytes.

    /// Pointer to pixel (x, y), y counted from the top row.
    std::uint8_t* pixel(int x, int y) {
        return rgba.data() + 4 * (static_cast<std::size_t>(y) * width + x);
    }
    /// Read-only pointer to pixel (x, y), y counted from the top row.
    const std::uint8_t* pixel(int x, int y) const {
        return rgba.data() + 4 * (static_cast<std::size_t>(y) * width + x);
    }
};

/// Encodes an image as PNG (8-bit RGBA, no time stamp or text chunks, so equal images give
/// equal bytes). Throws RenderError if libpng fails.
std::vector<std::uint8_t> encodePng(const Image& image);

/// Decodes a PNG produced by encodePng (or any 8-bit RGB/RGBA PNG). Throws RenderError.
Image decodePng(const std::vector<std::uint8_t>& bytes);

/// Writes image as a PNG file; throws RenderError naming the path if it cannot be written.
void writePng(const Image& image, const std::filesystem::path& path);

}  // namespace mantafsi::render
