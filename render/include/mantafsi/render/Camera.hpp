#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "mantafsi/snapshot/Vec3.hpp"

namespace mantafsi::render {

/// Preset viewing directions (inertial frame: x downstream, y span, z up).
enum class ViewPreset {
    Side,  ///< From −y towards +y: x to the right, z up.
    Top,   ///< From +z looking down: x to the right, y up.
    Back,  ///< From downstream (+x) looking upstream: y to the right, z up.
    Iso,   ///< From upstream, the −y side and above, direction (−1, −1, 1), z up.
};

/// The preset named "side", "top", "back" or "iso"; empty for anything else.
std::optional<ViewPreset> parseViewPreset(std::string_view name);

/// An axis-aligned box, m.
struct Bounds {
    Vec3 lo{1e300, 1e300, 1e300};     ///< Lower corner.
    Vec3 hi{-1e300, -1e300, -1e300};  ///< Upper corner.

    /// True before anything was added.
    bool empty() const { return lo.x > hi.x; }
    /// Grows the box to hold p (and a ball of radius r around it).
    void add(const Vec3& p, double r = 0.0);
    /// Grows the box to hold another box.
    void add(const Bounds& b);
    /// Centre of the box.
    Vec3 centre() const { return 0.5 * (lo + hi); }
};

/// A pinhole camera (OpenGL convention: looks from eye to target, up projects to screen up).
struct Camera {
    Vec3 eye{0.0, -10.0, 0.0};   ///< Eye position, m.
    Vec3 target{0.0, 0.0, 0.0};  ///< Point at the image centre, m.
    Vec3 up{0.0, 0.0, 1.0};      ///< Up direction (need not be unit or orthogonal to the view).
    double fovYDegrees = 30.0;   ///< Vertical field of view, degrees, in (0, 170).
};

/// The camera of a preset placed so that every corner of bounds is in view with a 5 % margin,
/// for an image of the given aspect (width / height).
Camera fitCamera(ViewPreset preset, const Bounds& bounds, double aspect, double fovYDegrees = 30.0);

/// Column-major 4 × 4 matrices for glLoadMatrixd.
using Matrix4 = std::array<double, 16>;

/// World → eye matrix of a camera (gluLookAt's matrix). Throws RenderError for a degenerate
/// camera (eye == target, or up parallel to the view direction).
Matrix4 viewMatrix(const Camera& camera);

/// Perspective projection (gluPerspective's matrix) for the camera's fov and the given aspect,
/// near and far distances, m.
Matrix4 projectionMatrix(const Camera& camera, double aspect, double zNear, double zFar);

/// Near and far clip distances, m, that hold bounds for this camera (near kept positive).
std::array<double, 2> clipRange(const Camera& camera, const Bounds& bounds);

}  // namespace mantafsi::render
