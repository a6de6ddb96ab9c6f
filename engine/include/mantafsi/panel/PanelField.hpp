#pragma once

#include <array>
#include <span>
#include <vector>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/panel/Influence.hpp"
#include "mantafsi/snapshot/Vec3.hpp"

namespace mantafsi::panel {

/// The velocity field of a fixed set of source–doublet panels with known strengths, evaluated at
/// many points (the vortex particles, several times per step). Same values as summing
/// sourceVelocity() σ + doubletVelocity() μ over the panels (to round-off): each panel uses the
/// exact near-field formulas inside kQuadratureFraction × `farFieldRatio` diameters, its four
/// Gauss points out to `farFieldRatio` and the point source + point doublet beyond. The speed comes
/// from the layout: panels are grouped into spatially compact blocks (structure of arrays); a block
/// whose every panel is in the far field of a point is summed with the point formulas in one
/// vectorised loop, and only the panels of blocks near the point go through the exact formulas.
/// Immutable after construction; safe to evaluate from several threads.
class PanelField {
  public:
    /// One panel of the field with its constant strengths: σ (m/s, outflow positive) and μ
    /// (m²/s); doublet-only wake panels have σ = 0.
    struct Element {
        PanelShape shape;  ///< Geometry, m, inertial frame.
        Real sigma = 0.0;  ///< Source strength, m/s.
        Real mu = 0.0;     ///< Doublet strength, m²/s.
    };

    /// A field of `elements`; with `mirrorImage` their images in the plane y = 0 (σ and μ
    /// unchanged, the mirror of the velocity) are added. `farFieldRatio` as for the influence
    /// functions (–); `coreRadius` regularises the doublets' vortex-ring edges (m).
    PanelField(std::vector<Element> elements,
               bool mirrorImage,
               Real farFieldRatio,
               Real coreRadius);

    /// Velocity (m/s, inertial) induced at `points` (m, inertial); OpenMP-parallel over points.
    void velocity(std::span<const Vec3> points, std::span<Vec3> velocity) const;

    /// Velocity (m/s) at one point.
    Vec3 velocityAt(const Vec3& x) const;

    /// Velocity gradient du_i/dx_k (1/s, index 3 i + k) with the velocity, at `points`;
    /// OpenMP-parallel over points. Analytic: the point source's and point doublet's gradient in
    /// the far field, sourceVelocityGradient() and doubletVelocityGradient() in the near field.
    void velocityGradient(std::span<const Vec3> points,
                          std::span<Vec3> velocity,
                          std::span<VelocityGradient> gradient) const;

    /// The same at one point.
    void velocityGradientAt(const Vec3& x, Vec3& velocity, VelocityGradient& gradient) const;

    /// Number of panels (images not counted).
    std::size_t size() const { return shapes_.size(); }

  private:
    /// A run [begin, end) of the sorted panels with a bounding sphere that contains every
    /// panel's near-field ball: a point outside it sees all of them through the point formulas.
    struct Block {
        int begin = 0;
        int end = 0;
        Vec3 centre{};
        Real reach2 = 0.0;  ///< (sphere radius)², m².
    };

    /// The real panels' velocity at x (and with kGradient its gradient into g).
    template <bool kGradient>
    Vec3 sum(const Vec3& x, VelocityGradient& g) const;

    bool mirror_ = false;
    Real farFieldRatio_ = 0.0;
    Real coreRadius_ = 0.0;
    std::vector<PanelShape> shapes_;  // sorted into blocks
    std::vector<Real> sigma_, mu_;
    // Structure of arrays of the point-singularity data: centroid, source strength σA, doublet
    // moment μAn and the squared near-field radius (farFieldRatio × diameter)².
    std::vector<Real> cx_, cy_, cz_, q_, mx_, my_, mz_, near2_;
    // The Gauss-point tier (Influence.hpp): squared inner radius (kQuadratureFraction ×
    // farFieldRatio × diameter)², and per panel its four points' source strengths σw and doublet
    // moments μwn.
    std::vector<Real> quad2_, gaussSource_;
    std::vector<Vec3> gaussMoment_;
    std::vector<Block> blocks_;
};

}  // namespace mantafsi::panel
