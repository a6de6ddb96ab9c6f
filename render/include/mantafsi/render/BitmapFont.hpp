#pragma once

#include <string_view>

#include "mantafsi/render/ColourMap.hpp"
#include "mantafsi/render/Image.hpp"

namespace mantafsi::render {

/// Advance per character of the built-in 5 × 7 font at scale 1 (5 columns + 1 gap), pixels.
inline constexpr int kGlyphAdvance = 6;
/// Height of a glyph at scale 1, pixels.
inline constexpr int kGlyphHeight = 7;

/// Width of text drawn at an integer scale, pixels.
int textWidth(std::string_view text, int scale);

/// Draws ASCII text with the built-in 5 × 7 bitmap font (digits, both cases, common symbols;
/// any other character draws as '?'), top-left corner at (x, y), every glyph pixel a
/// scale × scale square. Pixels outside the image are skipped.
void drawText(Image& image, int x, int y, std::string_view text, Rgb colour, int scale);

}  // namespace mantafsi::render
