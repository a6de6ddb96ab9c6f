#pragma once

#include <array>
#include <cstdint>

namespace mantafsi::render {

/// An 8-bit RGB colour.
struct Rgb {
    std::uint8_t r = 0;  ///< Red.
    std::uint8_t g = 0;  ///< Green.
    std::uint8_t b = 0;  ///< Blue.
};

/// The colour maps the renderer uses.
enum class ColourMapKind {
    Viridis,   ///< Sequential, dark violet → yellow; for magnitudes (|ω|, |α|).
    CoolWarm,  ///< Diverging blue → light grey → red (Moreland); for signed values (ω_x, C_p).
};

/// The colour of s ∈ [0, 1] (clamped) by piecewise-linear interpolation between the map's
/// control points (9 for each map, re-typed from the published tables at 1/8 steps).
Rgb colourAt(ColourMapKind map, double s);

/// A value range mapped onto a colour map: s = (v − min) / (max − min).
struct ColourScale {
    ColourMapKind map = ColourMapKind::Viridis;  ///< Which colour map.
    double min = 0.0;                            ///< Value at the map's start.
    double max = 1.0;                            ///< Value at the map's end (> min).

    /// Normalised coordinate of a value, clamped to [0, 1].
    double normalised(double v) const;
    /// Colour of a value.
    Rgb colour(double v) const { return colourAt(map, normalised(v)); }
};

}  // namespace mantafsi::render
