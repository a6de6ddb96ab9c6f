#pragma once

// Test-local mesh builders for the panel-method tests (the product's geometry generator lives
// elsewhere). All meshes follow SurfaceMesh's conventions: outward normal (p2 − p0) × (p3 − p1),
// triangles repeat their last node.

#include <cmath>
#include <numbers>
#include <vector>

#include "mantafsi/geometry/SurfaceMesh.hpp"

namespace mantafsi::panel::testing {

/// Ellipsoid with semi-axes (a, b, c) along (x, y, z), lat-long mesh about the x axis:
/// nTheta panel rows from x = +a to x = −a (triangles at the poles), nPhi panels around.
/// With `half` only y ≥ 0 is meshed (nPhi / 2 panels around) and the mesh is marked symmetric.
inline geometry::SurfaceMesh ellipsoid(double a,
                                       double b,
                                       double c,
                                       int nTheta,
                                       int nPhi,
                                       bool half = false) {
    geometry::SurfaceMesh m;
    const int around = half ? nPhi / 2 : nPhi;
    const int ringNodes = half ? around + 1 : around;
    auto node = [&](double theta, double phi) {
        return Vec3{a * std::cos(theta), b * std::sin(theta) * std::sin(phi),
                    c * std::sin(theta) * std::cos(phi)};
    };
    m.nodes.push_back({a, 0.0, 0.0});
    for (int j = 1; j < nTheta; ++j) {
        const double theta = std::numbers::pi * j / nTheta;
        for (int k = 0; k < ringNodes; ++k) {
            m.nodes.push_back(node(theta, 2.0 * std::numbers::pi * k / nPhi));
        }
    }
    m.nodes.push_back({-a, 0.0, 0.0});
    const int south = static_cast<int>(m.nodes.size()) - 1;
    auto ring = [&](int j, int k) { return 1 + (j - 1) * ringNodes + (k % ringNodes); };
    auto next = [&](int k) { return half ? k + 1 : (k + 1) % around; };
    for (int k = 0; k < around; ++k) {
        // Orientation: θ grows toward −x, φ grows from +z toward +y; the order (φ, then θ) is
        // counter-clockwise seen from outside.
        const int kn = next(k);
        m.panels.push_back({0, ring(1, kn), ring(1, k), ring(1, k)});
        for (int j = 1; j < nTheta - 1; ++j) {
            m.panels.push_back({ring(j, k), ring(j, kn), ring(j + 1, kn), ring(j + 1, k)});
        }
        m.panels.push_back({ring(nTheta - 1, kn), south, ring(nTheta - 1, k), ring(nTheta - 1, k)});
    }
    m.panelPart.assign(m.panels.size(), 0);
    m.symmetricAboutY0 = half;
    return m;
}

/// Half thickness of a NACA 00xx section with a closed trailing edge (coefficient −0.1036),
/// x in chords, thickness t in chords.
inline double nacaHalfThickness(double x, double t) {
    return 5.0 * t *
           (0.2969 * std::sqrt(x) - 0.1260 * x - 0.3516 * x * x + 0.2843 * x * x * x -
            0.1036 * x * x * x * x);
}

/// Rectangular wing, chord `c` (LE at x = 0), NACA 00xx of thickness ratio `t`, `nc` panels per
/// surface (cosine spacing), `ns` spanwise panels per semi-span (clustered at the tip), at zero
/// incidence. `half`: y ∈ [0, semiSpan], open at y = 0, symmetric mesh; otherwise y ∈ [−s, s]
/// with both tips closed. Trailing-edge segments are filled in (upper = +z side).
inline geometry::SurfaceMesh rectangularWing(double c,
                                             double semiSpan,
                                             double t,
                                             int nc,
                                             int ns,
                                             bool half) {
    geometry::SurfaceMesh m;
    const int loop = 2 * nc;
    std::vector<double> ys;
    const int stations = half ? ns : 2 * ns;
    for (int j = 0; j <= stations; ++j) {
        ys.push_back(half ? semiSpan * std::sin(0.5 * std::numbers::pi * j / ns)
                          : -semiSpan * std::cos(std::numbers::pi * j / stations));
    }
    auto xs = [&](int i) { return c * 0.5 * (1.0 - std::cos(std::numbers::pi * i / nc)); };
    for (double y : ys) {
        for (int k = 0; k < loop; ++k) {
            // k = 0: TE; 1..nc−1: lower surface TE → LE; nc: LE; nc+1..2nc−1: upper LE → TE.
            const int i = k <= nc ? nc - k : k - nc;
            const double x = xs(i);
            const double h = c * nacaHalfThickness(x / c, t);
            const double z = (k == 0 || k == nc) ? 0.0 : (k < nc ? -h : h);
            m.nodes.push_back({x, y, z});
        }
    }
    auto id = [&](int j, int k) { return j * loop + (k % loop); };
    const int nstrip = static_cast<int>(ys.size()) - 1;
    for (int j = 0; j < nstrip; ++j) {
        for (int k = 0; k < loop; ++k) {
            m.panels.push_back({id(j, k), id(j, k + 1), id(j + 1, k + 1), id(j + 1, k)});
        }
        geometry::TrailingEdgeSegment seg;
        seg.upperPanel = j * loop + loop - 1;
        seg.lowerPanel = j * loop;
        seg.nodeA = id(j, 0);
        seg.nodeB = id(j + 1, 0);
        m.trailingEdge.push_back(seg);
    }
    // Tip caps: between chordwise stations i and i + 1, upper U_i = loop node nc + i and lower
    // L_i = loop node nc − i; collapsed to triangles at the LE and TE.
    auto cap = [&](int j, bool plusY) {
        for (int i = 0; i < nc; ++i) {
            const int u0 = id(j, nc + i), u1 = id(j, nc + i + 1);
            const int l0 = id(j, nc - i), l1 = id(j, nc - i - 1);
            std::array<int, 4> p{};
            if (i == 0) {
                p = {u1, l1, u0, u0};
            } else if (i == nc - 1) {
                p = {l0, u0, u1, u1};
            } else {
                p = {u0, u1, l1, l0};
            }
            if (!plusY) {
                p = (i == 0 || i == nc - 1) ? std::array<int, 4>{p[1], p[0], p[2], p[2]}
                                            : std::array<int, 4>{p[3], p[2], p[1], p[0]};
            }
            m.panels.push_back(p);
        }
    };
    cap(nstrip, true);
    if (!half) {
        cap(0, false);
    }
    m.panelPart.assign(m.panels.size(), 0);
    m.symmetricAboutY0 = half;
    return m;
}

/// Mirrors a symmetric half mesh into the explicit full mesh (mirrored panels reversed).
inline geometry::SurfaceMesh mirrorToFull(const geometry::SurfaceMesh& half) {
    geometry::SurfaceMesh m = half;
    const int nn = static_cast<int>(half.nodes.size());
    for (const Vec3& p : half.nodes) {
        m.nodes.push_back({p.x, -p.y, p.z});
    }
    for (const auto& p : half.panels) {
        if (p[3] == p[2]) {
            m.panels.push_back({p[1] + nn, p[0] + nn, p[2] + nn, p[2] + nn});
        } else {
            m.panels.push_back({p[3] + nn, p[2] + nn, p[1] + nn, p[0] + nn});
        }
    }
    const int np = static_cast<int>(half.panels.size());
    for (const auto& s : half.trailingEdge) {
        geometry::TrailingEdgeSegment t;
        t.upperPanel = s.upperPanel + np;
        t.lowerPanel = s.lowerPanel + np;
        t.nodeA = s.nodeB + nn;
        t.nodeB = s.nodeA + nn;
        m.trailingEdge.push_back(t);
    }
    m.panelPart.assign(m.panels.size(), 0);
    m.symmetricAboutY0 = false;
    return m;
}

}  // namespace mantafsi::panel::testing
