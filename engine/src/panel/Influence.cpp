#include "mantafsi/panel/Influence.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mantafsi::panel {
namespace {

// Relative edge length below which an edge is the collapsed side of a triangle.
constexpr Real kDegenerateEdge = 1e-12;

int edgeCount(const PanelShape& panel) {
    return panel.triangle ? 3 : 4;
}

// Solid angle of the polygon `q` (3 or 4 corners, fan from corner 0) seen from P.
Real polygonSolidAngle(const std::array<Vec3, 4>& q, bool triangle, const Vec3& P) {
    Real omega = triangleSolidAngle(q[0], q[1], q[2], P);
    if (!triangle) {
        omega += triangleSolidAngle(q[0], q[2], q[3], P);
    }
    return omega;
}

}  // namespace

Real triangleSolidAngle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& P) {
    // van Oosterom & Strackee (1983): tan(Ω/2) = r1·(r2×r3) / (R1R2R3 + (r1·r2)R3 + (r1·r3)R2
    // + (r2·r3)R1) with r_i = corner − P. Their triple product is negative on the side of the
    // counter-clockwise normal, hence the minus sign to make Ω positive there.
    const Vec3 r1 = a - P;
    const Vec3 r2 = b - P;
    const Vec3 r3 = c - P;
    const Real R1 = norm(r1);
    const Real R2 = norm(r2);
    const Real R3 = norm(r3);
    const Real triple = dot(r1, cross(r2, r3));
    const Real denom = R1 * R2 * R3 + dot(r1, r2) * R3 + dot(r1, r3) * R2 + dot(r2, r3) * R1;
    // Exactly in the triangle's plane: Ω is 0 outside and ±2π inside depending on the side;
    // return the two-sided average 0 so a point on a panel gets the mean of both limits.
    if (triple == 0.0) {
        return 0.0;
    }
    return -2.0 * std::atan2(triple, denom);
}

PanelShape makePanelShape(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3) {
    PanelShape s;
    s.node = {p0, p1, p2, p3};
    const Vec3 diag = cross(p2 - p0, p3 - p1);
    s.area = 0.5 * norm(diag);
    s.normal = normalized(diag);
    const Real scale = std::max({norm(p1 - p0), norm(p2 - p1), norm(p2 - p0), norm(p3 - p1)});
    s.triangle = norm(p3 - p2) <= kDegenerateEdge * scale;
    // Area centroid from the two triangles (p0, p1, p2) and (p0, p2, p3).
    const Real a1 = 0.5 * norm(cross(p1 - p0, p2 - p0));
    const Real a2 = s.triangle ? 0.0 : 0.5 * norm(cross(p2 - p0, p3 - p0));
    const Vec3 c1 = (p0 + p1 + p2) / 3.0;
    const Vec3 c2 = (p0 + p2 + p3) / 3.0;
    s.centroid = (a1 + a2) > 0.0 ? (c1 * a1 + c2 * a2) / (a1 + a2) : (p0 + p1 + p2 + p3) / 4.0;
    s.diameter = 0.0;
    for (int i = 0; i < 4; ++i) {
        for (int j = i + 1; j < 4; ++j) {
            s.diameter = std::max(s.diameter, norm(s.node[i] - s.node[j]));
        }
        s.projected[i] = s.node[i] - s.normal * dot(s.node[i] - s.centroid, s.normal);
    }
    Real warp = 0.0;
    for (int i = 0; i < 4; ++i) {
        warp = std::max(warp, norm(s.node[i] - s.projected[i]));
    }
    s.planar = warp <= 1e-12 * s.diameter;
    // Bilinear map of the projected corners on [-1, 1]²; the weights are scaled to the panel's
    // area so the Gauss and point tiers carry the same total strength.
    const auto& q = s.projected;
    const Real g = 1.0 / std::sqrt(3.0);
    const Real xi[4] = {-g, g, g, -g};
    const Real eta[4] = {-g, -g, g, g};
    Real total = 0.0;
    for (int k = 0; k < 4; ++k) {
        const Real a = 1.0 - xi[k], b = 1.0 + xi[k], c = 1.0 - eta[k], d = 1.0 + eta[k];
        s.gaussPoint[k] =
            (q[0] * (a * c) + q[1] * (b * c) + q[2] * (b * d) + q[3] * (a * d)) * 0.25;
        const Vec3 dXi = (q[1] * c + q[2] * d - q[0] * c - q[3] * d) * 0.25;
        const Vec3 dEta = (q[2] * b + q[3] * a - q[0] * a - q[1] * b) * 0.25;
        s.gaussWeight[k] = norm(cross(dXi, dEta));
        total += s.gaussWeight[k];
    }
    for (Real& w : s.gaussWeight) {
        w = total > 0.0 ? w * s.area / total : 0.25 * s.area;
    }
    return s;
}

bool inQuadratureBand(const PanelShape& panel, Real d2, Real farFieldRatio) {
    const Real r = kQuadratureFraction * farFieldRatio * panel.diameter;
    return d2 > r * r;
}

Real doubletPotential(const PanelShape& panel, const Vec3& P, Real farFieldRatio) {
    const Vec3 r = P - panel.centroid;
    const Real d2 = norm2(r);
    if (d2 > farFieldRatio * farFieldRatio * panel.diameter * panel.diameter) {
        // Point doublet of moment A n: φ = A n·r / (4π r³).
        const Real d = std::sqrt(d2);
        return kInv4Pi * panel.area * dot(panel.normal, r) / (d2 * d);
    }
    return kInv4Pi * polygonSolidAngle(panel.node, panel.triangle, P);
}

void panelPotentials(const PanelShape& panel,
                     const Vec3& P,
                     Real farFieldRatio,
                     Real& sourcePhi,
                     Real& doubletPhi) {
    const Vec3 r = P - panel.centroid;
    const Real d2 = norm2(r);
    if (d2 > farFieldRatio * farFieldRatio * panel.diameter * panel.diameter) {
        // Point source φ = −A / (4π r) and point doublet φ = A n·r / (4π r³).
        const Real d = std::sqrt(d2);
        sourcePhi = -kInv4Pi * panel.area / d;
        doubletPhi = kInv4Pi * panel.area * dot(panel.normal, r) / (d2 * d);
        return;
    }
    doubletPhi = kInv4Pi * polygonSolidAngle(panel.node, panel.triangle, P);

    // Hess–Smith source potential of the planar (projected) polygon:
    // ∫ dS/r = Σ_e h_e ln((r_i + r_j + d_e)/(r_i + r_j − d_e)) − z Ω, where h_e is the in-plane
    // distance from P's projection to edge e (positive inside) and Ω the signed solid angle.
    const Vec3& n = panel.normal;
    const Real z = dot(r, n);
    // A planar panel's projection is the panel itself: reuse the doublet's solid angle.
    const Real omega = panel.planar ? 4.0 * std::numbers::pi * doubletPhi
                                    : polygonSolidAngle(panel.projected, panel.triangle, P);
    const int ne = edgeCount(panel);
    Real sum = 0.0;
    for (int e = 0; e < ne; ++e) {
        const Vec3& qi = panel.projected[e];
        const Vec3& qj = panel.projected[(e + 1) % ne];
        const Vec3 edge = qj - qi;
        const Real len = norm(edge);
        if (len <= kDegenerateEdge * panel.diameter) {
            continue;
        }
        const Vec3 nu = cross(edge / len, n);  // outward in-plane edge normal
        const Real ri = norm(P - qi);
        const Real rj = norm(P - qj);
        const Real h = dot(qi - P, nu);
        const Real den = ri + rj - len;
        // On the edge itself h·ln(…) → 0 (x ln x), so a vanishing denominator adds nothing.
        if (den > 0.0) {
            sum += h * std::log((ri + rj + len) / den);
        }
    }
    sourcePhi = -kInv4Pi * (sum - z * omega);
}

namespace {

/// A straight filament A → B seen from P (Katz & Plotkin 2001, eq. 10.115, with a finite core):
/// u = Γ/(4π) c n / den, c = r1 × r2, n = r0·(r1/|r1| − r2/|r2|), den = |c|² + δ²|r0|².
struct SegmentAt {
    bool valid = false;  ///< P off the end points and a non-degenerate segment.
    Vec3 r0, c, h1, h2;  ///< B − A, r1 × r2, r1/|r1|, r2/|r2|.
    Real l1 = 0.0, l2 = 0.0, n = 0.0, den = 0.0;
};

/// P − X for a panel node X, its length and direction: shared by the two edges that meet at X
/// (the near-field formulas cost mostly these square roots and divisions).
struct NodeAt {
    Vec3 r, h;  ///< P − X, (P − X)/|P − X| (zero when P = X).
    Real l = 0.0;
};

NodeAt nodeAt(const Vec3& X, const Vec3& P) {
    NodeAt a;
    a.r = P - X;
    a.l = norm(a.r);
    if (a.l != 0.0) {
        a.h = a.r / a.l;
    }
    return a;
}

/// The filament A → B from P, with P − A and P − B given as nodes a and b.
SegmentAt segmentAt(const Vec3& A,
                    const Vec3& B,
                    const NodeAt& a,
                    const NodeAt& b,
                    Real coreRadius) {
    SegmentAt s;
    s.r0 = B - A;
    s.l1 = a.l;
    s.l2 = b.l;
    const Real len2 = norm2(s.r0);
    if (s.l1 == 0.0 || s.l2 == 0.0 || len2 == 0.0) {
        return s;
    }
    s.valid = true;
    s.c = cross(a.r, b.r);
    // A floor of 1e-10 segment lengths keeps points on the filament's line finite (there the
    // exact value is zero off the segment and the cross product vanishes).
    const Real floor2 = 1e-20 * len2;
    s.den = norm2(s.c) + (coreRadius * coreRadius + floor2) * len2;
    s.h1 = a.h;
    s.h2 = b.h;
    s.n = dot(s.r0, s.h1 - s.h2);
    return s;
}

SegmentAt segmentAt(const Vec3& A, const Vec3& B, const Vec3& P, Real coreRadius) {
    return segmentAt(A, B, nodeAt(A, P), nodeAt(B, P), coreRadius);
}

/// Edge e of a source panel's projected polygon seen from P: its term t ln((r_i + r_j + d) /
/// (r_i + r_j − d)) of the in-plane velocity ×4π, t = (edge/d) × n.
struct SourceEdgeAt {
    bool valid = false;  ///< A non-degenerate edge, P off its segment.
    Vec3 t, di, dj;      ///< Direction factor; P − q_i, P − q_j.
    Real ri = 0.0, rj = 0.0, len = 0.0, den = 0.0;
};

/// Edge e → e + 1 of the projected polygon, with P − q_i and P − q_j given as nodes.
SourceEdgeAt sourceEdgeAt(const PanelShape& panel,
                          int e,
                          int ne,
                          const NodeAt& a,
                          const NodeAt& b) {
    SourceEdgeAt s;
    const Vec3& qi = panel.projected[e];
    const Vec3& qj = panel.projected[(e + 1) % ne];
    const Vec3 edge = qj - qi;
    s.len = norm(edge);
    if (s.len <= kDegenerateEdge * panel.diameter) {
        return s;
    }
    s.di = a.r;
    s.dj = b.r;
    s.ri = a.l;
    s.rj = b.l;
    s.den = s.ri + s.rj - s.len;
    s.valid = s.den > 0.0;
    s.t = cross(edge / s.len, panel.normal);
    return s;
}

/// segmentVelocityGradient of a prepared filament.
void segmentVelocityGradient(const SegmentAt& s, Vec3& u, VelocityGradient& g) {
    // u = c k with c = r1 × r2, k = N / (4π D), N = r0·(r1/l1 − r2/l2), D = |c|² + δ'²|r0|²;
    // ∂c/∂P_m = r0 × e_m, ∂N/∂P_m = (r0 − (r0·r̂1) r̂1)_m / l1 − (r0 − (r0·r̂2) r̂2)_m / l2,
    // ∂D/∂P_m = 2 (c × r0)_m.
    u = {};
    g = {};
    if (!s.valid) {
        return;
    }
    const Vec3& r0 = s.r0;
    const Vec3& c = s.c;
    const Vec3& h1 = s.h1;
    const Vec3& h2 = s.h2;
    const Real n = s.n;
    const Real den = s.den;
    const Real k = kInv4Pi * n / den;
    u = c * k;
    const Vec3 dN = (r0 - h1 * dot(r0, h1)) / s.l1 - (r0 - h2 * dot(r0, h2)) / s.l2;
    const Vec3 dD = cross(c, r0) * 2.0;
    const Vec3 dk = (dN - dD * (n / den)) * (kInv4Pi / den);
    // k skew(r0) + c dkᵀ.
    const Real skew[9] = {0.0, -r0.z, r0.y, r0.z, 0.0, -r0.x, -r0.y, r0.x, 0.0};
    for (int i = 0; i < 3; ++i) {
        for (int m = 0; m < 3; ++m) {
            g[static_cast<std::size_t>(3 * i + m)] = k * skew[3 * i + m] + c[i] * dk[m];
        }
    }
}

/// Velocity of the filament A → B of a prepared segment (segmentVelocity).
Vec3 segmentVelocity(const SegmentAt& s) {
    if (!s.valid) {
        return {};
    }
    return s.c * (kInv4Pi * s.n / s.den);
}

/// Velocity at P of source density q (m/s per unit σ) and doublet density m (per unit μ) lumped
/// at the panel's four Gauss points (the velocities' quadrature tier).
Vec3 gaussPointVelocity(const PanelShape& panel, const Vec3& P, Real q, const Vec3& m) {
    Vec3 u{};
    for (int k = 0; k < 4; ++k) {
        const Real w = panel.gaussWeight[k];
        u += pointSourceDoublet4Pi(P - panel.gaussPoint[k], q * w, m * w);
    }
    return u * kInv4Pi;
}

/// Nodes of up to four corners seen from P.
struct CornersAt {
    NodeAt at[4];
    CornersAt(const Vec3* corners, int ne, const Vec3& P) {
        for (int e = 0; e < ne; ++e) {
            at[e] = nodeAt(corners[e], P);
        }
    }
};

}  // namespace

Vec3 sourceVelocity(const PanelShape& panel, const Vec3& P, Real farFieldRatio) {
    const Vec3 r = P - panel.centroid;
    const Real d2 = norm2(r);
    if (d2 > farFieldRatio * farFieldRatio * panel.diameter * panel.diameter) {
        return pointSourceDoublet4Pi(r, panel.area, Vec3{}) * kInv4Pi;
    }
    if (inQuadratureBand(panel, d2, farFieldRatio)) {
        return gaussPointVelocity(panel, P, 1.0, Vec3{});
    }
    // In-plane part: (1/4π) Σ_e ν_e ln((r_i + r_j + d)/(r_i + r_j − d)) (divergence theorem on
    // ∇(1/r)); normal part: Ω / 4π (Hess & Smith 1967; Katz & Plotkin 2001, §10.4.1).
    const Vec3& n = panel.normal;
    const int ne = edgeCount(panel);
    const CornersAt q(panel.projected.data(), ne, P);
    Vec3 u{};
    for (int e = 0; e < ne; ++e) {
        const SourceEdgeAt s = sourceEdgeAt(panel, e, ne, q.at[e], q.at[(e + 1) % ne]);
        if (s.valid) {
            u += s.t * std::log((s.ri + s.rj + s.len) / s.den);
        }
    }
    u += n * polygonSolidAngle(panel.projected, panel.triangle, P);
    return u * kInv4Pi;
}

Vec3 segmentVelocity(const Vec3& A, const Vec3& B, const Vec3& P, Real coreRadius) {
    return segmentVelocity(segmentAt(A, B, P, coreRadius));
}

Vec3 doubletVelocity(const PanelShape& panel, const Vec3& P, Real farFieldRatio, Real coreRadius) {
    const Vec3 r = P - panel.centroid;
    const Real d2 = norm2(r);
    if (d2 > farFieldRatio * farFieldRatio * panel.diameter * panel.diameter) {
        // ∇[A n·r / (4π r³)] = A/(4π) [n / r³ − 3 (n·r) r / r⁵].
        return pointSourceDoublet4Pi(r, 0.0, panel.normal * panel.area) * kInv4Pi;
    }
    if (inQuadratureBand(panel, d2, farFieldRatio)) {
        return gaussPointVelocity(panel, P, 0.0, panel.normal);
    }
    // Equivalent vortex ring: circulation −μ along p0 → p1 → p2 → p3 (see the header).
    const int ne = edgeCount(panel);
    const CornersAt c(panel.node.data(), ne, P);
    Vec3 u{};
    for (int e = 0; e < ne; ++e) {
        const int f = (e + 1) % ne;
        u -= segmentVelocity(segmentAt(panel.node[e], panel.node[f], c.at[e], c.at[f], coreRadius));
    }
    return u;
}

void segmentVelocityGradient(const Vec3& A,
                             const Vec3& B,
                             const Vec3& P,
                             Real coreRadius,
                             Vec3& u,
                             VelocityGradient& g) {
    segmentVelocityGradient(segmentAt(A, B, P, coreRadius), u, g);
}

void sourceVelocityGradient(const PanelShape& panel, const Vec3& P, Vec3& u, VelocityGradient& g) {
    // d/dP of ln((S + d)/(S − d)), S = r_i + r_j: −2d / (S² − d²) (r̂_i + r̂_j).
    u = {};
    g = {};
    const Vec3& n = panel.normal;
    const int ne = edgeCount(panel);
    const CornersAt q(panel.projected.data(), ne, P);
    for (int e = 0; e < ne; ++e) {
        const SourceEdgeAt s = sourceEdgeAt(panel, e, ne, q.at[e], q.at[(e + 1) % ne]);
        if (!s.valid) {
            continue;
        }
        u += s.t * std::log((s.ri + s.rj + s.len) / s.den);
        const Vec3 dS = s.di / s.ri + s.dj / s.rj;
        const Real f = -2.0 * s.len / (s.den * (s.ri + s.rj + s.len));
        for (int i = 0; i < 3; ++i) {
            for (int m = 0; m < 3; ++m) {
                g[static_cast<std::size_t>(3 * i + m)] += s.t[i] * f * dS[m];
            }
        }
    }
    u += n * polygonSolidAngle(panel.projected, panel.triangle, P);
    // Ω / 4π is the potential of a unit doublet on the projected polygon, whose velocity is the
    // vortex ring's −Σ segmentVelocity (doubletVelocity()): ∇Ω = −4π Σ_e segmentVelocity.
    Vec3 dOmega{};
    for (int e = 0; e < ne; ++e) {
        const int f = (e + 1) % ne;
        dOmega -= segmentVelocity(
            segmentAt(panel.projected[e], panel.projected[f], q.at[e], q.at[f], 0.0));
    }
    dOmega = dOmega * (4.0 * std::numbers::pi);
    for (int i = 0; i < 3; ++i) {
        for (int m = 0; m < 3; ++m) {
            g[static_cast<std::size_t>(3 * i + m)] += n[i] * dOmega[m];
        }
    }
    u = u * kInv4Pi;
    for (Real& x : g) {
        x *= kInv4Pi;
    }
}

void doubletVelocityGradient(const PanelShape& panel,
                             const Vec3& P,
                             Real coreRadius,
                             Vec3& u,
                             VelocityGradient& g) {
    u = {};
    g = {};
    const int ne = edgeCount(panel);
    const CornersAt c(panel.node.data(), ne, P);
    for (int e = 0; e < ne; ++e) {
        const int f = (e + 1) % ne;
        Vec3 us{};
        VelocityGradient gs{};
        segmentVelocityGradient(
            segmentAt(panel.node[e], panel.node[f], c.at[e], c.at[f], coreRadius), us, gs);
        u -= us;
        for (std::size_t i = 0; i < 9; ++i) {
            g[i] -= gs[i];
        }
    }
}

}  // namespace mantafsi::panel
