#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mantafsi/snapshot/Vec3.hpp"

/// Plain data of one stored instant of a simulation, as it crosses from the engine to the
/// renderer, the VTK writer and the snapshot file. Header-only, no Eigen, no GL.
///
/// Frame of every position and vector: inertial, x downstream (the free stream flows in +x),
/// y spanwise (right fin at +y), z up (SPEC §2). SI units.
namespace mantafsi::snapshot {

/// The body surface at the snapshot time.
///
/// Panels follow geometry::SurfaceMesh: four node indices, a triangle repeats its last node
/// (p[3] == p[2]); nodes run counter-clockwise seen from outside the body.
struct SurfaceField {
    std::vector<Vec3> nodes;                 ///< Current (deformed) node positions, m.
    std::vector<std::array<int, 4>> panels;  ///< Node indices of each panel.
    std::vector<double> cp;          ///< Per panel: pressure coefficient C_p, -; empty = none.
    std::vector<Vec3> displacement;  ///< Per node: current − reference position, m; empty = none.

    /// Number of panels.
    std::size_t panelCount() const { return panels.size(); }
    /// True when a panel is a triangle (its last node repeated).
    static bool isTriangle(const std::array<int, 4>& p) { return p[3] == p[2]; }
};

/// Vortex particles in structure-of-arrays layout; all arrays have particleCount() entries,
/// except vorticityMagnitude, which is either empty or full.
struct ParticleField {
    std::vector<Vec3> position;      ///< Particle positions x_i, m.
    std::vector<Vec3> alpha;         ///< Vector strengths α_i (circulation × length), m³/s.
    std::vector<double> coreRadius;  ///< Gaussian core sizes ε_i, m (SPEC §3.2).
    std::vector<double> vorticityMagnitude;  ///< |ω(x_i)|, 1/s; empty when not computed.

    /// Number of particles.
    std::size_t particleCount() const { return position.size(); }
};

/// A field sampled on a uniform Cartesian grid (points, not cells).
///
/// Point (i, j, k) lies at origin + (i·spacing.x, j·spacing.y, k·spacing.z), i fastest:
/// linear index i + dims[0]·(j + dims[1]·k). Points the sampler skipped (outside the band
/// around the particles, see NarrowBandSampler.hpp) hold q = 0 and vorticity = 0, which is the
/// far-field value of both.
struct GridField {
    Vec3 origin;                       ///< Position of point (0, 0, 0), m.
    Vec3 spacing{1.0, 1.0, 1.0};       ///< Distance between neighbouring points per axis, m.
    std::array<int, 3> dims{0, 0, 0};  ///< Number of points per axis.
    std::vector<double> q;        ///< Q-criterion ½(‖Ω‖² − ‖S‖²) per point, 1/s².
    std::vector<Vec3> vorticity;  ///< Vorticity ω = ∇ × u per point, 1/s; empty = none.

    /// Total number of points.
    std::size_t pointCount() const {
        return static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(dims[1]) *
               static_cast<std::size_t>(dims[2]);
    }
    /// Linear index of point (i, j, k).
    std::size_t index(int i, int j, int k) const {
        return static_cast<std::size_t>(i) +
               static_cast<std::size_t>(dims[0]) *
                   (static_cast<std::size_t>(j) +
                    static_cast<std::size_t>(dims[1]) * static_cast<std::size_t>(k));
    }
    /// Position of point (i, j, k), m.
    Vec3 point(int i, int j, int k) const {
        return {origin.x + i * spacing.x, origin.y + j * spacing.y, origin.z + k * spacing.z};
    }
    /// Position of the last point (dims − 1 along every axis), m.
    Vec3 upperCorner() const { return point(dims[0] - 1, dims[1] - 1, dims[2] - 1); }
};

/// One instant of a run: what the renderer draws and the VTK writer exports.
struct Snapshot {
    double time = 0.0;              ///< Simulated time t, s.
    long long step = 0;             ///< Time-step index (0-based) the snapshot was taken after.
    std::string caseName;           ///< Name of the case (shown on images, written to files).
    bool symmetricAboutY0 = false;  ///< Only y ≥ 0 is stored; the mirror image y → −y completes it.
    SurfaceField surface;           ///< Body surface (may have no panels).
    ParticleField particles;        ///< Wake particles (may be empty).
    std::optional<GridField> grid;  ///< Sampled Q / vorticity field, when one was sampled.
};

}  // namespace mantafsi::snapshot
