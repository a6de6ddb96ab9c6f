#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/snapshot/Vec3.hpp"

/// Influence coefficients of constant-strength source and doublet panels.
///
/// Conventions (used by the whole panel module):
/// - A panel's nodes run counter-clockwise seen from the side its normal points to;
///   n = normalised (p2 − p0) × (p3 − p1). A triangle repeats its last node (p3 == p2).
/// - Unit source σ = 1 (m/s): φ_s(P) = −(1/4π) ∫ dS / |P − Q|, so σ > 0 is outflow and the
///   normal-velocity jump across the sheet is σ.
/// - Unit doublet μ = 1 (m²/s): φ_d(P) = (1/4π) ∫ n·(P − Q) / |P − Q|³ dS = Ω / 4π, Ω the
///   signed solid angle (positive on the +n side), so the potential jump φ(+n side) − φ(−n side)
///   across the sheet is μ. Its velocity is that of the vortex ring on the panel's edges with
///   circulation −μ along the node order p0 → p1 → p2 → p3 (Hess's equivalence).
/// - Near field (exact): the source uses the Hess–Smith formulas on the panel projected onto
///   its mean plane (through the centroid, normal n); the doublet uses the solid angle of the
///   two triangles (p0, p1, p2), (p0, p2, p3) on the actual nodes (van Oosterom–Strackee), so
///   neighbouring panels close watertight and the doublet potential is consistent with the
///   vortex-ring velocity even for slightly warped panels.
/// - Far field: beyond `farFieldRatio` panel diameters from the centroid a panel acts as a point
///   source (strength σA) and a point doublet (moment μAn). At 5 diameters the relative error
///   of that approximation is below about 1e-3 (quadrupole term ∝ (D / 2r)²).
/// - Velocities only (not the potentials of the solve): between kQuadratureFraction ×
///   `farFieldRatio` and `farFieldRatio` diameters a panel is four point sources / doublets at
///   the 2 × 2 Gauss points of its projected polygon (relative error 8e-4 for a quadrilateral,
///   3.5e-3 for a triangle at 2.55 diameters, falling faster than (D / r)³; tested below 5e-3),
///   a fraction of the exact formulas' cost: the particles of a coupled run sit mostly in that
///   band of the trailing-edge panels.
namespace mantafsi::panel {

/// Geometry of one panel, precomputed once per configuration (all in m, inertial frame).
struct PanelShape {
    std::array<Vec3, 4> node{};         ///< Actual corner nodes, m.
    std::array<Vec3, 4> projected{};    ///< Corners projected onto the mean plane, m.
    Vec3 centroid{};                    ///< Area centroid (collocation point), m.
    Vec3 normal{};                      ///< Unit outward normal.
    Real area = 0.0;                    ///< Panel area |(p2 − p0) × (p3 − p1)| / 2, m².
    Real diameter = 0.0;                ///< Largest corner-to-corner distance, m.
    bool triangle = false;              ///< True when p3 == p2.
    bool planar = false;                ///< Corners within 1e-12 diameters of the mean plane.
    std::array<Vec3, 4> gaussPoint{};   ///< 2 × 2 Gauss points of the projected polygon, m.
    std::array<Real, 4> gaussWeight{};  ///< Their area weights (sum = area), m².
};

/// Fraction of the far-field ratio inside which the velocities use the exact formulas rather
/// than the 2 × 2 Gauss points (see the header comment).
inline constexpr Real kQuadratureFraction = 0.5;

/// 1/(4π), the Green's function factor of every influence formula.
inline constexpr Real kInv4Pi = 0.25 / std::numbers::pi;

/// Mirror image of a point or vector in the symmetry plane y = 0.
inline Vec3 mirrorY(const Vec3& v) {
    return {v.x, -v.y, v.z};
}

/// Velocity ×4π at offset r = P − c (m) from a point source of strength q = σA (m³/s) and a point
/// doublet of moment m = μAn (m⁴/s): q r / r³ + m / r³ − 3 (m·r) r / r⁵ (Katz & Plotkin 2001,
/// §10.4). The panels' far field; inline and branch-free so that loops over panels vectorise.
inline Vec3 pointSourceDoublet4Pi(const Vec3& r, Real q, const Vec3& m) {
    const Real inv = 1.0 / std::sqrt(r.x * r.x + r.y * r.y + r.z * r.z);
    const Real inv2 = inv * inv;
    const Real inv3 = inv * inv2;
    const Real s = (q - 3.0 * (m.x * r.x + m.y * r.y + m.z * r.z) * inv2) * inv3;
    return {s * r.x + m.x * inv3, s * r.y + m.y * inv3, s * r.z + m.z * inv3};
}

/// No far-field approximation: always use the exact near-field formulas.
inline constexpr Real kExactOnly = std::numeric_limits<Real>::infinity();

/// Builds the geometry of the panel with nodes p0..p3 (p3 == p2 for a triangle).
PanelShape makePanelShape(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3);

/// Whether a point at squared distance d2 (m²) from the centroid, inside the far field, is far
/// enough for the velocities' Gauss tier.
bool inQuadratureBand(const PanelShape& panel, Real d2, Real farFieldRatio);

/// Potentials per unit strength at point P (m): source coefficient in m (φ in m²/s per σ in
/// m/s) and doublet coefficient (dimensionless per unit μ). Exact inside `farFieldRatio`
/// diameters, point singularities beyond. At a panel's own centroid the doublet value is
/// ambiguous (±1/2); the solver uses kDoubletSelfInfluence there instead.
void panelPotentials(const PanelShape& panel,
                     const Vec3& P,
                     Real farFieldRatio,
                     Real& sourcePhi,
                     Real& doubletPhi);

/// Doublet potential per unit μ at P (dimensionless); see panelPotentials().
Real doubletPotential(const PanelShape& panel, const Vec3& P, Real farFieldRatio);

/// Velocity per unit σ induced at P by the source panel (dimensionless: m/s per m/s).
/// Singular (logarithmically) on the panel edges; the normal part jumps by 1 across the panel.
Vec3 sourceVelocity(const PanelShape& panel, const Vec3& P, Real farFieldRatio);

/// Velocity per unit μ induced at P by the doublet panel (1/m: m/s per m²/s), from the
/// equivalent vortex ring. `coreRadius` (m) regularises each edge as a Rankine-like core
/// (|r1 × r2|² + coreRadius²|r0|² in the denominator), so the velocity stays finite on edges.
Vec3 doubletVelocity(const PanelShape& panel, const Vec3& P, Real farFieldRatio, Real coreRadius);

/// Velocity (m/s per m²/s of circulation) induced at P by a straight vortex segment A → B of
/// unit circulation, regularised by coreRadius (m) as in doubletVelocity().
Vec3 segmentVelocity(const Vec3& A, const Vec3& B, const Vec3& P, Real coreRadius);

/// A velocity gradient du_i/dx_m (1/s per unit strength) at index 3 i + m.
using VelocityGradient = std::array<Real, 9>;

/// segmentVelocity() and its gradient in P, analytic.
void segmentVelocityGradient(const Vec3& A,
                             const Vec3& B,
                             const Vec3& P,
                             Real coreRadius,
                             Vec3& u,
                             VelocityGradient& g);

/// sourceVelocity() with the exact formulas (no far-field switch) and its gradient in P, analytic
/// (the log terms' derivatives and ∇Ω = −4π × the unit vortex ring's velocity on the boundary).
void sourceVelocityGradient(const PanelShape& panel, const Vec3& P, Vec3& u, VelocityGradient& g);

/// doubletVelocity() with the exact formulas (the vortex ring) and its gradient in P, analytic.
void doubletVelocityGradient(const PanelShape& panel,
                             const Vec3& P,
                             Real coreRadius,
                             Vec3& u,
                             VelocityGradient& g);

/// Signed solid angle (sr) of triangle (a, b, c) seen from P; positive on the side its
/// counter-clockwise normal points to (van Oosterom & Strackee 1983).
Real triangleSolidAngle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& P);

/// Doublet self-influence at a panel's own collocation point, limit from inside the body: −1/2.
inline constexpr Real kDoubletSelfInfluence = -0.5;

}  // namespace mantafsi::panel
