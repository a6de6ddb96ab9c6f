#include "mantafsi/render/MarchingCubes.hpp"

#include <algorithm>
#include <cstdint>
#include <unordered_map>

#include "mantafsi/render/RenderError.hpp"

namespace mantafsi::render {

double TriangleMesh::area() const {
    double a = 0.0;
    for (const auto& t : triangles) {
        a +=
            0.5 * norm(cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]));
    }
    return a;
}

double TriangleMesh::signedVolume() const {
    double v = 0.0;
    for (const auto& t : triangles) {
        v += dot(positions[t[0]], cross(positions[t[1]], positions[t[2]]));
    }
    return v / 6.0;
}

ScalarGridView qView(const snapshot::GridField& grid) {
    if (grid.q.size() != grid.pointCount()) {
        throw RenderError("grid.q has " + std::to_string(grid.q.size()) +
                          " values but the grid has " + std::to_string(grid.pointCount()) +
                          " points");
    }
    return {grid.origin, grid.spacing, grid.dims, grid.q.data()};
}

namespace {

// Cube corners are coded c = dx + 2·dy + 4·dz. The six Kuhn tetrahedra follow the monotone
// paths 0 → e_a → e_a + e_b → 7 for every permutation (a, b, c) of the axes.
constexpr std::array<std::array<int, 4>, 6> kKuhnTets{{
    {0, 1, 3, 7},
    {0, 1, 5, 7},
    {0, 2, 3, 7},
    {0, 2, 6, 7},
    {0, 4, 5, 7},
    {0, 4, 6, 7},
}};

std::array<int, 3> cornerOffset(int c) {
    return {c & 1, (c >> 1) & 1, (c >> 2) & 1};
}

// Sign of det(B − A, C − A, D − A) for corners given by code (exact, integer).
int orientation(int a, int b, int c, int d) {
    const auto pa = cornerOffset(a);
    auto sub = [&](int q) {
        const auto pq = cornerOffset(q);
        return std::array<int, 3>{pq[0] - pa[0], pq[1] - pa[1], pq[2] - pa[2]};
    };
    const auto u = sub(b);
    const auto v = sub(c);
    const auto w = sub(d);
    const int det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
                    u[2] * (v[0] * w[1] - v[1] * w[0]);
    return det > 0 ? 1 : (det < 0 ? -1 : 0);
}

class Extractor {
  public:
    Extractor(const ScalarGridView& f, double iso) : f_(f), iso_(iso) {
        nx_ = f.dims[0];
        ny_ = f.dims[1];
        nz_ = f.dims[2];
    }

    TriangleMesh run() {
        for (int k = 0; k + 1 < nz_; ++k) {
            for (int j = 0; j + 1 < ny_; ++j) {
                for (int i = 0; i + 1 < nx_; ++i) {
                    cell(i, j, k);
                }
            }
        }
        return std::move(mesh_);
    }

  private:
    std::size_t index(int i, int j, int k) const {
        return static_cast<std::size_t>(i) +
               static_cast<std::size_t>(nx_) *
                   (static_cast<std::size_t>(j) + static_cast<std::size_t>(ny_) * k);
    }
    double value(int i, int j, int k) const { return f_.values[index(i, j, k)]; }

    Vec3 pointAt(int i, int j, int k) const {
        return {f_.origin.x + i * f_.spacing.x, f_.origin.y + j * f_.spacing.y,
                f_.origin.z + k * f_.spacing.z};
    }

    // ∇f at a grid point by central differences (one-sided on the boundary).
    Vec3 gradientAt(int i, int j, int k) const {
        const std::array<int, 3> p{i, j, k};
        const std::array<int, 3> n{nx_, ny_, nz_};
        Vec3 g;
        for (int a = 0; a < 3; ++a) {
            std::array<int, 3> lo = p;
            std::array<int, 3> hi = p;
            lo[a] = std::max(0, p[a] - 1);
            hi[a] = std::min(n[a] - 1, p[a] + 1);
            const double h = f_.spacing[a] * (hi[a] - lo[a]);
            g[a] = h > 0.0 ? (value(hi[0], hi[1], hi[2]) - value(lo[0], lo[1], lo[2])) / h : 0.0;
        }
        return g;
    }

    // The vertex on the grid edge from corner a to corner b of cell (i, j, k), b ⊇ a bitwise.
    int edgeVertex(int i, int j, int k, int a, int b) {
        const auto pa = cornerOffset(a);
        const auto pb = cornerOffset(b);
        const int ia = i + pa[0], ja = j + pa[1], ka = k + pa[2];
        const int ib = i + pb[0], jb = j + pb[1], kb = k + pb[2];
        const std::uint64_t key = static_cast<std::uint64_t>(index(ia, ja, ka)) * 7u +
                                  static_cast<std::uint64_t>((a ^ b) - 1);
        const auto [it, inserted] =
            cache_.try_emplace(key, static_cast<int>(mesh_.positions.size()));
        if (!inserted) {
            return it->second;
        }
        const double fa = value(ia, ja, ka);
        const double fb = value(ib, jb, kb);
        const double t = std::clamp((iso_ - fa) / (fb - fa), 0.0, 1.0);
        const Vec3 xa = pointAt(ia, ja, ka);
        const Vec3 xb = pointAt(ib, jb, kb);
        mesh_.positions.push_back(xa + t * (xb - xa));
        const Vec3 g = (1.0 - t) * gradientAt(ia, ja, ka) + t * gradientAt(ib, jb, kb);
        mesh_.normals.push_back(-normalized(g));
        return it->second;
    }

    int edge(int i, int j, int k, int a, int b) {
        return a < b ? edgeVertex(i, j, k, a, b) : edgeVertex(i, j, k, b, a);
    }

    void cell(int i, int j, int k) {
        std::array<double, 8> v{};
        bool anyIn = false;
        bool anyOut = false;
        for (int c = 0; c < 8; ++c) {
            const auto o = cornerOffset(c);
            v[c] = value(i + o[0], j + o[1], k + o[2]);
            (v[c] > iso_ ? anyIn : anyOut) = true;
        }
        if (!anyIn || !anyOut) {
            return;
        }
        for (const auto& tet : kKuhnTets) {
            std::array<int, 4> in{};
            std::array<int, 4> out{};
            int nIn = 0;
            int nOut = 0;
            for (int c : tet) {
                if (v[c] > iso_) {
                    in[nIn++] = c;
                } else {
                    out[nOut++] = c;
                }
            }
            if (nIn == 0 || nOut == 0) {
                continue;
            }
            // Windings derived for a positively oriented tetrahedron (see the header): the
            // outward faces of (v0, v1, v2, v3) are (1,2,3), (0,3,2), (0,1,3), (0,2,1), so the
            // triangle around a lone vertex follows its opposite face, and the quad of a 2–2
            // split (AC, AD, BD, BC) of (A, B, C, D) = (in, in, out, out) faces the outside.
            if (nIn == 1 || nOut == 1) {
                const bool loneInside = nIn == 1;
                const int lone = loneInside ? in[0] : out[0];
                const std::array<int, 3> rest = loneInside
                                                    ? std::array<int, 3>{out[0], out[1], out[2]}
                                                    : std::array<int, 3>{in[0], in[1], in[2]};
                int p0 = edge(i, j, k, lone, rest[0]);
                int p1 = edge(i, j, k, lone, rest[1]);
                int p2 = edge(i, j, k, lone, rest[2]);
                const int s = orientation(lone, rest[0], rest[1], rest[2]);
                // Normal away from the lone vertex when s > 0; the outside must be in front.
                if ((s > 0) != loneInside) {
                    std::swap(p1, p2);
                }
                mesh_.triangles.push_back({p0, p1, p2});
            } else {
                const int A = in[0], B = in[1], C = out[0], D = out[1];
                int q0 = edge(i, j, k, A, C);
                int q1 = edge(i, j, k, A, D);
                int q2 = edge(i, j, k, B, D);
                int q3 = edge(i, j, k, B, C);
                if (orientation(A, B, C, D) < 0) {
                    std::swap(q1, q3);
                }
                mesh_.triangles.push_back({q0, q1, q2});
                mesh_.triangles.push_back({q0, q2, q3});
            }
        }
    }

    const ScalarGridView& f_;
    double iso_;
    int nx_ = 0, ny_ = 0, nz_ = 0;
    std::unordered_map<std::uint64_t, int> cache_;
    TriangleMesh mesh_;
};

}  // namespace

TriangleMesh extractIsosurface(const ScalarGridView& field, double iso) {
    for (int a = 0; a < 3; ++a) {
        if (field.dims[a] < 0 || !(field.spacing[a] > 0.0)) {
            throw RenderError(
                "isosurface: grid dims must be non-negative and spacing positive (axis " +
                std::to_string(a) + ")");
        }
    }
    if (field.values == nullptr && field.dims[0] * field.dims[1] * field.dims[2] > 0) {
        throw RenderError("isosurface: grid has points but no values");
    }
    return Extractor(field, iso).run();
}

}  // namespace mantafsi::render
