#include "mantafsi/vortex/FastSummation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>

#include "P2PKernel.hpp"
#include "P2PKernelFloat.hpp"
#include "mantafsi/core/Error.hpp"

// Dual-tree Cartesian FMM for the vector potential psi(x) = sum_j alpha_j / (4 pi |x - x_j|), whose
// curl is the singular Biot-Savart velocity and whose Hessian gives the velocity gradient.
//   P2M:  M_b  = (-1)^|b| sum_j alpha_j y_j^b / b!            (y_j = x_j - z_B, sign folded in)
//   M2M:  M_b' = sum_{g<=b} M_g d^{b-g}/(b-g)!                 (d = z_child - z_parent)
//   M2L:  L_g  = sum_{|b| <= p-|g|} M_b D^{g+b} G(z_A - z_B)    (Taylor expansion of G about R)
//   L2L:  L_g' = sum_{d>=g} L_d w^{d-g}/(d-g)!                  (w = z_child - z_parent)
//   L2P:  d^k psi / dx^k = sum_{d>=k} L_d w^{d-k}/(d-k)!        (|k| = 1 for u, 2 for grad u)
// Derivatives of G = 1/(4 pi r) by the recurrence
//   |n| r^2 D^n = -(2|n|-1) sum_i n_i R_i D^{n-e_i} - (|n|-1) sum_i n_i (n_i-1) D^{n-2e_i}.
// Cells interact by expansion only when they satisfy the opening criterion and are farther apart
// than the near-field radius times the largest core in the source cell (so the singular kernel is
// accurate to the regularisation tolerance there).

namespace mantafsi::vortex {

namespace {

constexpr int kMaxOrder = 12;
/// Source cells translated together by one M2L pass (one AVX2 register of doubles): the
/// contraction runs across cells in SIMD with plain loads instead of gathering D^{g+b} per term.
constexpr int kM2LLanes = 4;
/// kM2LLanes doubles as one vector (GCC/Clang vector extension: the compiler's loop vectoriser
/// turned the lane loops into 2-wide code with shuffles).
typedef Real Lanes __attribute__((vector_size(kM2LLanes * sizeof(Real))));

int coefficientCount(int p) {
    return (p + 1) * (p + 2) * (p + 3) / 6;
}

/// Multi-index tables of one expansion order, graded ordering (all indices of total degree n
/// before those of degree n + 1), so that {|b| <= m} is the prefix [0, coefficientCount(m)).
struct Tables {
    int p = 0;
    int nc = 0;
    std::vector<std::array<int, 3>> index;     // k -> (a, b, c)
    std::vector<int> lookup;                   // (a, b, c) -> k, -1 when |.| > p
    std::vector<int> degree;                   // |n|
    std::vector<std::array<int, 3>> minusOne;  // idx(n - e_i) or -1
    std::vector<std::array<int, 3>> minusTwo;  // idx(n - 2 e_i) or -1
    std::vector<int> monoParent;               // idx(n - e_axis) for the monomial recursion
    std::vector<int> monoAxis;                 // axis used
    std::vector<Real> monoScale;               // 1 / n_axis (a multiply, not a division, a term)
    // Harmonic reduction of the translation. The derivatives of 1/r are harmonic,
    // D^{n+2e_x} + D^{n+2e_y} + D^{n+2e_z} = 0, so in L_g = sum_b M_b D^{g+b} a moment with
    // b_z >= 2 folds onto the two indices b - 2e_z + 2e_x and b - 2e_z + 2e_y of the same degree
    // (with a minus sign), and a local coefficient with g_z >= 2 follows from two of its own
    // degree: L_g = -L_{g-2e_z+2e_x} - L_{g-2e_z+2e_y}. The M2L then runs over the 2n + 1
    // indices with n_z <= 1 of each degree n on both sides: 2 035 terms instead of 5 005 at p = 9.
    std::vector<int> harmonic;             // indices with n_z <= 1, graded: (m+1)^2 of |n| <= m
    std::vector<std::vector<int>> m2lAdd;  // [j][i] -> idx(harmonic[j] + harmonic[i])
    struct Fold {
        int high, x, y;  // idx(n), idx(n - 2e_z + 2e_x), idx(n - 2e_z + 2e_y), n_z >= 2
    };
    std::vector<Fold> folds;           // by increasing n_z (moments fold in the reverse order)
    int m2lTerms = 0;                  // sum_j |m2lAdd[j]|
    std::vector<int> derivativeIndex;  // the D^n with n_z <= 2 (those the reduced M2L reads)
    struct Shift {
        int hi, lo, diff;  // idx(d), idx(g), idx(d - g) with g <= d
    };
    std::vector<Shift> shift;  // all g <= d, |d| <= p
    // Local-to-particle: d psi/dx_i = sum_{|g| <= p-1} L_{g+e_i} w^g/g!, and the second derivatives
    // likewise over |g| <= p-2. The L_{g+e_i} of a leaf are gathered once into contiguous rows,
    // so that each target's derivatives are dot products with its monomials (SIMD, no gathers).
    int nc1 = 0;                   // coefficientCount(p - 1)
    int nc2 = 0;                   // coefficientCount(p - 2)
    std::vector<int> firstIndex;   // [i nc1 + g] -> idx(g + e_i)
    std::vector<int> secondIndex;  // [q nc2 + g] -> idx(g + e_i + e_j), q: xx, xy, xz, yy, yz, zz

    int at(int a, int b, int c) const {
        if (a < 0 || b < 0 || c < 0 || a + b + c > p) {
            return -1;
        }
        return lookup[(a * (p + 1) + b) * (p + 1) + c];
    }

    explicit Tables(int order) : p(order), nc(coefficientCount(order)) {
        lookup.assign((p + 1) * (p + 1) * (p + 1), -1);
        for (int n = 0; n <= p; ++n) {
            for (int a = n; a >= 0; --a) {
                for (int b = n - a; b >= 0; --b) {
                    const int c = n - a - b;
                    lookup[(a * (p + 1) + b) * (p + 1) + c] = static_cast<int>(index.size());
                    index.push_back({a, b, c});
                    degree.push_back(n);
                }
            }
        }
        minusOne.resize(nc);
        minusTwo.resize(nc);
        monoParent.assign(nc, -1);
        monoAxis.assign(nc, -1);
        monoScale.assign(nc, 0.0);
        for (int k = 0; k < nc; ++k) {
            const auto n = index[k];
            for (int i = 0; i < 3; ++i) {
                auto m1 = n;
                m1[i] -= 1;
                auto m2 = n;
                m2[i] -= 2;
                minusOne[k][i] = at(m1[0], m1[1], m1[2]);
                minusTwo[k][i] = at(m2[0], m2[1], m2[2]);
                if (monoParent[k] < 0 && minusOne[k][i] >= 0) {
                    monoParent[k] = minusOne[k][i];
                    monoAxis[k] = i;
                    monoScale[k] = 1.0 / n[i];
                }
            }
        }
        for (int k = 0; k < nc; ++k) {
            if (index[k][2] <= 1) {
                harmonic.push_back(k);
            }
            if (index[k][2] <= 2 && k > 0) {
                derivativeIndex.push_back(k);
            }
        }
        m2lAdd.resize(harmonic.size());
        for (std::size_t j = 0; j < harmonic.size(); ++j) {
            const auto& g = index[harmonic[j]];
            const int mb = (p - degree[harmonic[j]] + 1) * (p - degree[harmonic[j]] + 1);
            for (int i = 0; i < mb; ++i) {
                const auto& b = index[harmonic[i]];
                m2lAdd[j].push_back(at(g[0] + b[0], g[1] + b[1], g[2] + b[2]));
            }
            m2lTerms += mb;
        }
        for (int z = 2; z <= p; ++z) {
            for (int k = 0; k < nc; ++k) {
                const auto& n = index[k];
                if (n[2] == z) {
                    folds.push_back(
                        {k, at(n[0] + 2, n[1], n[2] - 2), at(n[0], n[1] + 2, n[2] - 2)});
                }
            }
        }
        const std::array<std::array<int, 3>, 6> pairs = {
            {{2, 0, 0}, {1, 1, 0}, {1, 0, 1}, {0, 2, 0}, {0, 1, 1}, {0, 0, 2}}};
        for (int d = 0; d < nc; ++d) {
            for (int g = 0; g < nc; ++g) {
                const auto& D = index[d];
                const auto& G = index[g];
                if (G[0] <= D[0] && G[1] <= D[1] && G[2] <= D[2]) {
                    shift.push_back({d, g, at(D[0] - G[0], D[1] - G[1], D[2] - G[2])});
                }
            }
        }
        nc1 = coefficientCount(p - 1);
        nc2 = coefficientCount(p - 2);
        firstIndex.resize(static_cast<std::size_t>(3 * nc1));
        for (int i = 0; i < 3; ++i) {
            for (int g = 0; g < nc1; ++g) {
                auto m = index[g];
                m[i] += 1;
                firstIndex[i * nc1 + g] = at(m[0], m[1], m[2]);
            }
        }
        secondIndex.resize(static_cast<std::size_t>(6 * nc2));
        for (int q = 0; q < 6; ++q) {
            for (int g = 0; g < nc2; ++g) {
                const auto& G = index[g];
                secondIndex[q * nc2 + g] =
                    at(G[0] + pairs[q][0], G[1] + pairs[q][1], G[2] + pairs[q][2]);
            }
        }
    }

    /// out[k] = w^n / n! for the first `count` indices (all |n| <= p by default).
    void monomials(Real wx, Real wy, Real wz, Real* out, int count = -1) const {
        const Real w[3] = {wx, wy, wz};
        const int m = count < 0 ? nc : count;
        out[0] = 1.0;
        for (int k = 1; k < m; ++k) {
            out[k] = out[monoParent[k]] * (w[monoAxis[k]] * monoScale[k]);
        }
    }

    /// out[k][l] = D^n [1/(4 pi |R_l|)] for all |n| <= p with n_z <= 2 (the recurrence only
    /// lowers indices, so that set is closed), for kM2LLanes separations R_l at once (the lanes
    /// are independent: the recurrence runs in SIMD across them).
    void derivatives(const Lanes& rx,
                     const Lanes& ry,
                     const Lanes& rz,
                     Lanes* __restrict out) const {
        const Lanes* r[3] = {&rx, &ry, &rz};
        const Lanes r2 = rx * rx + ry * ry + rz * rz;
        const Lanes inv2 = 1.0 / r2;
        for (int l = 0; l < kM2LLanes; ++l) {
            out[0][l] = kernel::kInv4Pi / std::sqrt(r2[l]);
        }
        for (const int k : derivativeIndex) {
            const int n = degree[k];
            Lanes sum = {};
            for (int i = 0; i < 3; ++i) {
                const int ni = index[k][i];
                if (ni >= 1) {
                    sum -= static_cast<Real>((2 * n - 1) * ni) * *r[i] * out[minusOne[k][i]];
                }
                if (ni >= 2) {
                    sum -= static_cast<Real>((n - 1) * ni * (ni - 1)) * out[minusTwo[k][i]];
                }
            }
            out[k] = sum * inv2 * (1.0 / n);
        }
    }
};

const Tables& tablesFor(int p) {
    static const std::array<Tables, kMaxOrder + 1> all = [] {
        return [&]<std::size_t... I>(std::index_sequence<I...>) {
            return std::array<Tables, kMaxOrder + 1>{Tables(static_cast<int>(I))...};
        }
        (std::make_index_sequence<kMaxOrder + 1>{});
    }();
    return all[p];
}

struct Cell {
    Real c[3] = {0, 0, 0};  // expansion centre (centre of the tight bounding box)
    Real radius = 0;        // max distance of a point from c
    Real half[3] = {0, 0, 0};  // half-extents of the tight bounding box
    Real epsMax = 0;        // largest core in the cell (0 for plain targets)
    std::size_t begin = 0, end = 0;
    int child[8] = {-1, -1, -1, -1, -1, -1, -1, -1};
    int childCount = 0;
    int level = 0;
    bool leaf() const { return childCount == 0; }
};

/// Adaptive octree over points (x, y, z) with optional cores; `order` maps sorted -> original.
struct Tree {
    std::vector<std::size_t> order;
    std::vector<Cell> cells;
    std::vector<int> leaves;
    std::vector<std::vector<int>> levels;
    std::vector<Real> x, y, z;  // sorted coordinates

    void build(const Real* px,
               const Real* py,
               const Real* pz,
               const Real* eps,
               std::size_t n,
               int leafSize) {
        cells.clear();
        leaves.clear();
        levels.clear();
        Real mid[3];
        const Real half = detail::boundingCube(px, py, pz, n, mid);
        detail::mortonOrder(px, py, pz, n, mid, half, order);
        struct Work {
            int cell;
            Real mid[3];
            Real half;
        };
        std::vector<Work> stack;
        cells.push_back({});
        cells[0].begin = 0;
        cells[0].end = n;
        stack.push_back({0, {mid[0], mid[1], mid[2]}, half});
        constexpr int kMaxLevel = 40;
        while (!stack.empty()) {
            const Work w = stack.back();
            stack.pop_back();
            const std::size_t b = cells[w.cell].begin;
            const std::size_t e = cells[w.cell].end;
            if (e - b <= static_cast<std::size_t>(leafSize) || cells[w.cell].level >= kMaxLevel) {
                continue;
            }
            // Counting sort of [b, e) by octant.
            std::size_t count[8] = {0, 0, 0, 0, 0, 0, 0, 0};
            std::vector<unsigned char> oct(e - b);
            for (std::size_t k = b; k < e; ++k) {
                const std::size_t i = order[k];
                const int o = (px[i] > w.mid[0] ? 1 : 0) | (py[i] > w.mid[1] ? 2 : 0) |
                              (pz[i] > w.mid[2] ? 4 : 0);
                oct[k - b] = static_cast<unsigned char>(o);
                ++count[o];
            }
            std::size_t start[8];
            std::size_t acc = b;
            for (int o = 0; o < 8; ++o) {
                start[o] = acc;
                acc += count[o];
            }
            std::vector<std::size_t> tmp(e - b);
            std::size_t pos[8];
            std::copy(start, start + 8, pos);
            for (std::size_t k = b; k < e; ++k) {
                tmp[pos[oct[k - b]]++ - b] = order[k];
            }
            std::copy(tmp.begin(), tmp.end(), order.begin() + static_cast<std::ptrdiff_t>(b));
            const Real h = 0.5 * w.half;
            for (int o = 0; o < 8; ++o) {
                if (count[o] == 0) {
                    continue;
                }
                Cell c;
                c.begin = start[o];
                c.end = start[o] + count[o];
                c.level = cells[w.cell].level + 1;
                const int id = static_cast<int>(cells.size());
                cells[w.cell].child[cells[w.cell].childCount++] = id;
                cells.push_back(c);
                stack.push_back({id,
                                 {w.mid[0] + ((o & 1) ? h : -h), w.mid[1] + ((o & 2) ? h : -h),
                                  w.mid[2] + ((o & 4) ? h : -h)},
                                 h});
            }
        }
        x.resize(n);
        y.resize(n);
        z.resize(n);
        for (std::size_t k = 0; k < n; ++k) {
            x[k] = px[order[k]];
            y[k] = py[order[k]];
            z[k] = pz[order[k]];
        }
        for (std::size_t id = 0; id < cells.size(); ++id) {
            Cell& c = cells[id];
            Real l[3] = {1e300, 1e300, 1e300};
            Real u[3] = {-1e300, -1e300, -1e300};
            Real em = 0.0;
            for (std::size_t k = c.begin; k < c.end; ++k) {
                l[0] = std::min(l[0], x[k]);
                u[0] = std::max(u[0], x[k]);
                l[1] = std::min(l[1], y[k]);
                u[1] = std::max(u[1], y[k]);
                l[2] = std::min(l[2], z[k]);
                u[2] = std::max(u[2], z[k]);
                if (eps) {
                    em = std::max(em, eps[order[k]]);
                }
            }
            for (int d = 0; d < 3; ++d) {
                c.c[d] = 0.5 * (l[d] + u[d]);
                c.half[d] = 0.5 * (u[d] - l[d]);
            }
            Real r2 = 0.0;
            for (std::size_t k = c.begin; k < c.end; ++k) {
                const Real dx = x[k] - c.c[0];
                const Real dy = y[k] - c.c[1];
                const Real dz = z[k] - c.c[2];
                r2 = std::max(r2, dx * dx + dy * dy + dz * dz);
            }
            c.radius = std::sqrt(r2);
            c.epsMax = em;
            if (c.leaf()) {
                leaves.push_back(static_cast<int>(id));
            }
            if (static_cast<int>(levels.size()) <= c.level) {
                levels.resize(c.level + 1);
            }
            levels[c.level].push_back(static_cast<int>(id));
        }
    }
};

/// Compressed lists: for target cell a, entries [start[a], start[a+1]) of item.
struct Lists {
    std::vector<std::size_t> start;
    std::vector<int> item;
    void fromPairs(std::vector<std::pair<int, int>>& pairs, std::size_t cells) {
        start.assign(cells + 1, 0);
        for (const auto& pr : pairs) {
            ++start[pr.first + 1];
        }
        for (std::size_t a = 0; a < cells; ++a) {
            start[a + 1] += start[a];
        }
        item.resize(pairs.size());
        std::vector<std::size_t> pos(start.begin(), start.end() - 1);
        for (const auto& pr : pairs) {
            item[pos[pr.first]++] = pr.second;
        }
    }
};

}  // namespace

FastSummation::FastSummation(const FastSummationOptions& options) : options_(options) {
    MANTAFSI_ASSERT(options.order >= 2 && options.order <= kMaxOrder,
                    "order = " << options.order << " outside [2, 12]");
    MANTAFSI_ASSERT(options.theta > 0.0 && options.theta < 1.0,
                    "theta = " << options.theta << " outside (0, 1)");
    MANTAFSI_ASSERT(options.leafSize >= 1, "leafSize = " << options.leafSize);
    MANTAFSI_ASSERT(options.regularisationTolerance > 0.0 && options.regularisationTolerance < 1.0,
                    "regularisationTolerance = " << options.regularisationTolerance);
}

Real FastSummation::nearFieldRadius(Real tolerance) {
    // 1 - q(rho) = erfc(rho/sqrt2) + sqrt(2/pi) rho exp(-rho^2/2), decreasing in rho: bisection.
    auto excess = [](Real rho) {
        return std::erfc(rho / std::sqrt(2.0)) +
               kernel::kSqrt2OverPi * rho * std::exp(-0.5 * rho * rho);
    };
    Real lo = 0.0;
    Real hi = 40.0;
    for (int it = 0; it < 100; ++it) {
        const Real mid = 0.5 * (lo + hi);
        (excess(mid) > tolerance ? lo : hi) = mid;
    }
    return hi;
}

void FastSummation::evaluate(const SourcesView& sources,
                             const PointsView& targets,
                             const FieldRequest& request,
                             FieldSamples& out) {
    run(sources, targets, request, out, nullptr, 0.0, nullptr, nullptr, nullptr);
}

void FastSummation::evaluateSelf(const ParticleSet& particles,
                                 const FieldRequest& request,
                                 FieldSamples& out,
                                 Real nu,
                                 std::vector<Real>* dax,
                                 std::vector<Real>* day,
                                 std::vector<Real>* daz) {
    run(particles.sources(), particles.points(), request, out, &particles, nu, dax, day, daz);
}

void FastSummation::run(const SourcesView& src,
                        const PointsView& tgt,
                        const FieldRequest& request,
                        FieldSamples& out,
                        const ParticleSet* self,
                        Real nu,
                        std::vector<Real>* dax,
                        std::vector<Real>* day,
                        std::vector<Real>* daz) {
    MANTAFSI_ASSERT(out.size() == tgt.count || tgt.count == 0,
                    "out.size() = " << out.size() << ", targets = " << tgt.count);
    const bool pse = self != nullptr && nu > 0.0;
    MANTAFSI_ASSERT(!pse || (dax && day && daz), "PSE requested without output arrays");
    stats_ = {};
    stats_.nearFieldRadius = nearFieldRadius(options_.regularisationTolerance);
    if (src.count == 0 || tgt.count == 0) {
        return;
    }
    const double pairs = static_cast<double>(src.count) * static_cast<double>(tgt.count);
    if (pairs < options_.directBelowPairs) {
        addDirect(src, tgt, request, out);
        if (pse) {
            addPseDirect(*self, nu, *dax, *day, *daz);
        }
        stats_.nearPairs = pairs;
        return;
    }
    stats_.usedFast = true;
    // Sampled error check: remember the samples' prior values, compare the fast increment with the
    // direct sum at the end.
    std::vector<std::size_t> sample;
    FieldSamples before;
    const FieldRequest sampleReq{request.velocity, request.gradient, false};
    if (options_.errorSampleCount > 0 && (request.velocity || request.gradient)) {
        const std::size_t m = std::min(options_.errorSampleCount, tgt.count);
        before.reset(m, sampleReq);
        for (std::size_t q = 0; q < m; ++q) {
            sample.push_back(q * tgt.count / m);
        }
        for (std::size_t q = 0; q < m; ++q) {
            for (int c = 0; c < 3 && request.velocity; ++c) {
                before.velocity[c][q] = out.velocity[c][sample[q]];
            }
            for (int c = 0; c < 9 && request.gradient; ++c) {
                before.gradient[c][q] = out.gradient[c][sample[q]];
            }
        }
    }
    const Tables& T = tablesFor(options_.order);
    const int nc = T.nc;
    const bool far = request.velocity || request.gradient;

    Tree sTree;
    sTree.build(src.x, src.y, src.z, src.eps, src.count, options_.leafSize);
    Tree tOwn;
    if (!self) {
        tOwn.build(tgt.x, tgt.y, tgt.z, nullptr, tgt.count, options_.leafSize);
    }
    const Tree& tTree = self ? sTree : tOwn;
    stats_.sourceCells = sTree.cells.size();
    stats_.targetCells = tTree.cells.size();

    detail::PreparedSources ps;
    ps.assign(src, sTree.order.data());
    detail::FloatSources floatSources;
    if (options_.singlePrecisionNearField) {
        floatSources.assign(ps);
    }
    std::vector<Real> sortedVolume;
    if (pse) {
        sortedVolume.resize(src.count);
        for (std::size_t k = 0; k < src.count; ++k) {
            sortedVolume[k] = self->volume()[sTree.order[k]];
        }
    }

    // Dual-tree traversal (serial; its cost is small against the interactions).
    const Real rhoCut = stats_.nearFieldRadius;
    const Real theta = options_.theta;
    std::vector<std::pair<int, int>> m2lPairs;
    std::vector<std::pair<int, int>> p2pPairs;
    // One M2L costs ~3 m2lTerms fused multiply-adds (4 source cells a SIMD pass); one kernel pair
    // ~20 of them (velocity + gradient, AVX2). Well-separated cell pairs with fewer particle pairs
    // than that are summed directly, which is cheaper and exact. The factor 1.5 trades a few
    // percent of time for accuracy: every translated leaf pair adds expansion error, and at the
    // break-even itself the cube with cores of one spacing sampled 1.02e-4 (9.7e-5 at 1.5x).
    const double m2lCostInPairs = 1.5 * 3.0 * T.m2lTerms / 20.0;
    std::vector<int> descend;
    auto pushDown = [&](int a, int b) {
        descend.assign(1, a);
        while (!descend.empty()) {
            const int c = descend.back();
            descend.pop_back();
            const Cell& C = tTree.cells[c];
            if (C.leaf()) {
                p2pPairs.emplace_back(c, b);
            } else {
                for (int k = 0; k < C.childCount; ++k) {
                    descend.push_back(C.child[k]);
                }
            }
        }
    };
    std::vector<std::pair<int, int>> stack;
    stack.emplace_back(0, 0);
    while (!stack.empty()) {
        const auto [a, b] = stack.back();
        stack.pop_back();
        const Cell& A = tTree.cells[a];
        const Cell& B = sTree.cells[b];
        const Real dx = A.c[0] - B.c[0];
        const Real dy = A.c[1] - B.c[1];
        const Real dz = A.c[2] - B.c[2];
        const Real d = std::sqrt(dx * dx + dy * dy + dz * dz);
        // A lower bound on the distance of any two of the cells' points: the larger of the
        // bounding spheres' and the bounding boxes' gaps (for face neighbours of equal cubes the
        // spheres' falls short by (sqrt(3) - 1) widths, which filled the near lists).
        const Real offset[3] = {dx, dy, dz};
        Real boxGap2 = 0.0;
        for (int k = 0; k < 3; ++k) {
            const Real g = std::abs(offset[k]) - A.half[k] - B.half[k];
            boxGap2 += g > 0.0 ? g * g : 0.0;
        }
        const Real gap = std::max(d - A.radius - B.radius, std::sqrt(boxGap2));
        const Real core = std::max(B.epsMax, A.epsMax);
        if (A.radius + B.radius < theta * d && gap > rhoCut * core) {
            if (!far) {
                continue;
            }
            const double pairCount =
                static_cast<double>(A.end - A.begin) * static_cast<double>(B.end - B.begin);
            if (pairCount < m2lCostInPairs) {
                // Cheaper summed directly (exact kernel): hand the source cell to A's leaves.
                pushDown(a, b);
            } else {
                m2lPairs.emplace_back(a, b);
            }
            continue;
        }
        if (A.leaf() && B.leaf()) {
            p2pPairs.emplace_back(a, b);
            continue;
        }
        const bool splitA = B.leaf() || (!A.leaf() && A.radius >= B.radius);
        if (splitA) {
            for (int k = 0; k < A.childCount; ++k) {
                stack.emplace_back(A.child[k], b);
            }
        } else {
            for (int k = 0; k < B.childCount; ++k) {
                stack.emplace_back(a, B.child[k]);
            }
        }
    }
    stats_.m2lCount = m2lPairs.size();
    Lists m2l;
    m2l.fromPairs(m2lPairs, tTree.cells.size());
    Lists p2p;
    p2p.fromPairs(p2pPairs, tTree.cells.size());

    std::vector<Real> localExp;
    std::vector<char> hasLocal(tTree.cells.size(), 0);
    if (far && !m2lPairs.empty()) {
        // Upward pass: signed multipoles of every source cell, component-interleaved (index
        // 3 b + component), the layout the M2L lanes take them in.
        std::vector<Real> multi(sTree.cells.size() * 3 * nc, 0.0);
        for (int lev = static_cast<int>(sTree.levels.size()) - 1; lev >= 0; --lev) {
            const auto& ids = sTree.levels[lev];
            const auto nl = static_cast<std::ptrdiff_t>(ids.size());
#pragma omp parallel
            {
                std::vector<Real> mono(nc);
                // A leaf's moments accumulate per component in contiguous rows (SIMD over the
                // coefficients), then take their signs and the interleaved layout.
                std::vector<Real> planar(3 * static_cast<std::size_t>(nc));
#pragma omp for schedule(dynamic, 16)
                for (std::ptrdiff_t q = 0; q < nl; ++q) {
                    const Cell& C = sTree.cells[ids[q]];
                    Real* M = &multi[static_cast<std::size_t>(ids[q]) * 3 * nc];
                    if (C.leaf()) {
                        std::fill(planar.begin(), planar.end(), 0.0);
                        Real* __restrict mx = planar.data();
                        Real* __restrict my = mx + nc;
                        Real* __restrict mz = my + nc;
                        const Real* __restrict mv = mono.data();
                        for (std::size_t k = C.begin; k < C.end; ++k) {
                            T.monomials(ps.x[k] - C.c[0], ps.y[k] - C.c[1], ps.z[k] - C.c[2],
                                        mono.data());
                            const Real ax = ps.ax[k];
                            const Real ay = ps.ay[k];
                            const Real az = ps.az[k];
#pragma omp simd
                            for (int m = 0; m < nc; ++m) {
                                mx[m] += mv[m] * ax;
                                my[m] += mv[m] * ay;
                                mz[m] += mv[m] * az;
                            }
                        }
                        for (int m = 0; m < nc; ++m) {
                            const Real sign = (T.degree[m] & 1) ? -1.0 : 1.0;
                            M[3 * m] += sign * mx[m];
                            M[3 * m + 1] += sign * my[m];
                            M[3 * m + 2] += sign * mz[m];
                        }
                    } else {
                        for (int ch = 0; ch < C.childCount; ++ch) {
                            const Cell& K = sTree.cells[C.child[ch]];
                            const Real* MK = &multi[static_cast<std::size_t>(C.child[ch]) * 3 * nc];
                            // Signed moments shift with -d: (-1)^|b| (y + d)^b/b! = sum (-1)^|g|
                            // y^g/g! (-d)^{b-g}/(b-g)!
                            T.monomials(C.c[0] - K.c[0], C.c[1] - K.c[1], C.c[2] - K.c[2],
                                        mono.data());
                            for (const auto& s : T.shift) {
                                const Real f = mono[s.diff];
                                M[3 * s.hi] += MK[3 * s.lo] * f;
                                M[3 * s.hi + 1] += MK[3 * s.lo + 1] * f;
                                M[3 * s.hi + 2] += MK[3 * s.lo + 2] * f;
                            }
                        }
                    }
                }
            }
        }
        // Fold every cell's moments onto the indices with n_z <= 1 (Tables::harmonic) and store
        // them compactly at the start of the cell's block (in place: harmonic[j] >= j, so the
        // compaction never reads an entry it has overwritten); the translations read nothing else.
        const int nh = static_cast<int>(T.harmonic.size());
        const auto nsc = static_cast<std::ptrdiff_t>(sTree.cells.size());
#pragma omp parallel for schedule(static)
        for (std::ptrdiff_t b = 0; b < nsc; ++b) {
            Real* M = &multi[static_cast<std::size_t>(b) * 3 * nc];
            for (auto f = T.folds.rbegin(); f != T.folds.rend(); ++f) {
                for (int c = 0; c < 3; ++c) {
                    M[3 * f->x + c] -= M[3 * f->high + c];
                    M[3 * f->y + c] -= M[3 * f->high + c];
                }
            }
            for (int j = 0; j < nh; ++j) {
                for (int c = 0; c < 3; ++c) {
                    M[3 * j + c] = M[3 * T.harmonic[j] + c];
                }
            }
        }
        // Multipole-to-local, parallel over target cells (each writes only its own expansion).
        localExp.assign(tTree.cells.size() * 3 * nc, 0.0);
        const auto ntc = static_cast<std::ptrdiff_t>(tTree.cells.size());
#pragma omp parallel
        {
            std::vector<Lanes> dv(nc), mv(3 * nh), lt(3 * nh);
#pragma omp for schedule(dynamic, 4)
            for (std::ptrdiff_t a = 0; a < ntc; ++a) {
                const std::size_t q0 = m2l.start[a];
                const std::size_t q1 = m2l.start[a + 1];
                if (q0 == q1) {
                    continue;
                }
                hasLocal[a] = 1;
                const Cell& A = tTree.cells[a];
                std::fill(lt.begin(), lt.end(), Lanes{});
                for (std::size_t q = q0; q < q1; q += kM2LLanes) {
                    // Lanes past the end of the list carry zero moments at a unit separation.
                    Lanes rx = Lanes{} + 1.0, ry = {}, rz = {};
                    for (int l = 0; l < kM2LLanes; ++l) {
                        const Real* M = nullptr;
                        if (q + l < q1) {
                            const int b = m2l.item[q + l];
                            const Cell& B = sTree.cells[b];
                            rx[l] = A.c[0] - B.c[0];
                            ry[l] = A.c[1] - B.c[1];
                            rz[l] = A.c[2] - B.c[2];
                            M = &multi[static_cast<std::size_t>(b) * 3 * nc];
                        }
                        for (int j = 0; j < 3 * nh; ++j) {
                            mv[j][l] = M ? M[j] : 0.0;
                        }
                    }
                    T.derivatives(rx, ry, rz, dv.data());
                    for (int g = 0; g < nh; ++g) {
                        const int* add = T.m2lAdd[g].data();
                        const int nb = static_cast<int>(T.m2lAdd[g].size());
                        // Two interleaved sums per component: six independent FMA chains
                        // keep both FMA pipes busy (one chain a component waited on latency).
                        Lanes s0 = {}, s1 = {}, s2 = {}, t0 = {}, t1 = {}, t2 = {};
                        int k = 0;
                        for (; k + 1 < nb; k += 2) {
                            const Lanes d = dv[add[k]];
                            const Lanes e = dv[add[k + 1]];
                            s0 += mv[3 * k] * d;
                            s1 += mv[3 * k + 1] * d;
                            s2 += mv[3 * k + 2] * d;
                            t0 += mv[3 * k + 3] * e;
                            t1 += mv[3 * k + 4] * e;
                            t2 += mv[3 * k + 5] * e;
                        }
                        if (k < nb) {
                            const Lanes d = dv[add[k]];
                            s0 += mv[3 * k] * d;
                            s1 += mv[3 * k + 1] * d;
                            s2 += mv[3 * k + 2] * d;
                        }
                        lt[3 * g] += s0 + t0;
                        lt[3 * g + 1] += s1 + t1;
                        lt[3 * g + 2] += s2 + t2;
                    }
                }
                Real* L = &localExp[static_cast<std::size_t>(a) * 3 * nc];
                for (int g = 0; g < nh; ++g) {
                    for (int c = 0; c < 3; ++c) {
                        const Lanes& v = lt[g * 3 + c];
                        L[c * nc + T.harmonic[g]] += (v[0] + v[1]) + (v[2] + v[3]);
                    }
                }
                // The rest of the expansion from the harmonic identity (L holds only this cell's
                // translations so far: the local-to-local pass adds the parents' later).
                for (const auto& f : T.folds) {
                    for (int c = 0; c < 3; ++c) {
                        L[c * nc + f.high] = -L[c * nc + f.x] - L[c * nc + f.y];
                    }
                }
            }
        }
        // Downward pass: local-to-local from parents to children.
        for (std::size_t lev = 0; lev < tTree.levels.size(); ++lev) {
            const auto& ids = tTree.levels[lev];
            const auto nl = static_cast<std::ptrdiff_t>(ids.size());
#pragma omp parallel
            {
                std::vector<Real> mono(nc);
#pragma omp for schedule(dynamic, 16)
                for (std::ptrdiff_t q = 0; q < nl; ++q) {
                    const int pid = ids[q];
                    if (!hasLocal[pid]) {
                        continue;
                    }
                    const Cell& P = tTree.cells[pid];
                    const Real* LP = &localExp[static_cast<std::size_t>(pid) * 3 * nc];
                    for (int ch = 0; ch < P.childCount; ++ch) {
                        const int cid = P.child[ch];
                        const Cell& K = tTree.cells[cid];
                        Real* LK = &localExp[static_cast<std::size_t>(cid) * 3 * nc];
                        T.monomials(K.c[0] - P.c[0], K.c[1] - P.c[1], K.c[2] - P.c[2], mono.data());
                        for (const auto& s : T.shift) {
                            const Real f = mono[s.diff];
                            LK[s.lo] += LP[s.hi] * f;
                            LK[nc + s.lo] += LP[nc + s.hi] * f;
                            LK[2 * nc + s.lo] += LP[2 * nc + s.hi] * f;
                        }
                        hasLocal[cid] = 1;
                    }
                }
            }
        }
    }

    // Leaves: near field with the exact kernel (in single precision unless the options say
    // otherwise or the leaf's near field is too spread out for float coordinates), far field
    // from the local expansion.
    const auto nLeaves = static_cast<std::ptrdiff_t>(tTree.leaves.size());
    double nearPairs = 0.0;
    double singlePairs = 0.0;
#pragma omp parallel reduction(+ : nearPairs, singlePairs)
    {
        std::vector<Real> mono(nc);
        std::vector<std::pair<std::size_t, std::size_t>> ranges;
        detail::NearSourcesFloat near;
        const int nc1 = T.nc1;
        const int nc2 = T.nc2;
        // The leaf's local expansion rearranged for its targets: [(3 c + i) nc1 + g] =
        // L_{g+e_i} of component c, [(6 c + q) nc2 + g] = L_{g+e_i+e_j} (Tables::firstIndex).
        std::vector<Real> l1(static_cast<std::size_t>(9 * nc1));
        std::vector<Real> l2(static_cast<std::size_t>(18 * nc2));
#pragma omp for schedule(dynamic, 4)
        for (std::ptrdiff_t q = 0; q < nLeaves; ++q) {
            const int a = tTree.leaves[q];
            const Cell& A = tTree.cells[a];
            const Real* L = hasLocal[a] ? &localExp[static_cast<std::size_t>(a) * 3 * nc] : nullptr;
            if (L) {
                for (int c = 0; c < 3; ++c) {
                    for (int i = 0; i < 3; ++i) {
                        Real* row = &l1[static_cast<std::size_t>((3 * c + i) * nc1)];
                        const int* idx = &T.firstIndex[static_cast<std::size_t>(i * nc1)];
                        for (int g = 0; g < nc1; ++g) {
                            row[g] = L[c * nc + idx[g]];
                        }
                    }
                    for (int k = 0; k < 6 && request.gradient; ++k) {
                        Real* row = &l2[static_cast<std::size_t>((6 * c + k) * nc2)];
                        const int* idx = &T.secondIndex[static_cast<std::size_t>(k * nc2)];
                        for (int g = 0; g < nc2; ++g) {
                            row[g] = L[c * nc + idx[g]];
                        }
                    }
                }
            }
            // Near-field source cells are mostly neighbours in the sorted order: coalesce them into
            // few long ranges, so the SIMD kernel runs long loops (short ones pay the reduction
            // tail).
            ranges.clear();
            Real extent = A.radius;
            Real coreMax = 0.0;
            for (std::size_t e = p2p.start[a]; e < p2p.start[a + 1]; ++e) {
                const Cell& B = sTree.cells[p2p.item[e]];
                ranges.emplace_back(B.begin, B.end);
                for (int d = 0; d < 3; ++d) {
                    extent = std::max(extent, std::abs(B.c[d] - A.c[d]) + B.half[d]);
                }
                coreMax = std::max(coreMax, B.epsMax);
            }
            std::sort(ranges.begin(), ranges.end());
            std::size_t merged = 0;
            for (std::size_t e = 0; e < ranges.size(); ++e) {
                if (merged > 0 && ranges[merged - 1].second == ranges[e].first) {
                    ranges[merged - 1].second = ranges[e].second;
                } else {
                    ranges[merged++] = ranges[e];
                }
            }
            ranges.resize(merged);
            const bool inFloat = options_.singlePrecisionNearField &&
                                 detail::NearSourcesFloat::fits(extent, coreMax);
            if (inFloat) {
                near.gather(ps, floatSources, ranges, A.c);
            }
            for (std::size_t k = A.begin; k < A.end; ++k) {
                const Real px = tTree.x[k];
                const Real py = tTree.y[k];
                const Real pz = tTree.z[k];
                detail::TargetSums acc;
                if (inFloat) {
                    detail::p2pFloatRequest(request, near, px, py, pz, rhoCut * rhoCut, acc);
                    nearPairs += static_cast<double>(near.count);
                    singlePairs += static_cast<double>(near.count);
                } else {
                    for (const auto& [jb, je] : ranges) {
                        detail::p2pRequest(request, ps, jb, je, px, py, pz, rhoCut * rhoCut, acc);
                        nearPairs += static_cast<double>(je - jb);
                    }
                }
                if (L) {
                    T.monomials(px - A.c[0], py - A.c[1], pz - A.c[2], mono.data(), nc1);
                    const Real* __restrict mv = mono.data();
                    Real d1[3][3];  // [component][axis]
                    for (int c = 0; c < 3; ++c) {
                        const Real* __restrict r0 = &l1[static_cast<std::size_t>(3 * c * nc1)];
                        const Real* __restrict r1 = r0 + nc1;
                        const Real* __restrict r2 = r1 + nc1;
                        Real s0 = 0, s1 = 0, s2 = 0;
#pragma omp simd reduction(+ : s0, s1, s2)
                        for (int g = 0; g < nc1; ++g) {
                            s0 += mv[g] * r0[g];
                            s1 += mv[g] * r1[g];
                            s2 += mv[g] * r2[g];
                        }
                        d1[c][0] = s0;
                        d1[c][1] = s1;
                        d1[c][2] = s2;
                    }
                    // u = curl psi
                    acc.u[0] += d1[2][1] - d1[1][2];
                    acc.u[1] += d1[0][2] - d1[2][0];
                    acc.u[2] += d1[1][0] - d1[0][1];
                    if (request.gradient) {
                        Real d2[3][6];  // [component][xx, xy, xz, yy, yz, zz]
                        for (int c = 0; c < 3; ++c) {
                            const Real* __restrict r = &l2[static_cast<std::size_t>(6 * c * nc2)];
                            Real s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, s5 = 0;
#pragma omp simd reduction(+ : s0, s1, s2, s3, s4, s5)
                            for (int g = 0; g < nc2; ++g) {
                                s0 += mv[g] * r[g];
                                s1 += mv[g] * r[nc2 + g];
                                s2 += mv[g] * r[2 * nc2 + g];
                                s3 += mv[g] * r[3 * nc2 + g];
                                s4 += mv[g] * r[4 * nc2 + g];
                                s5 += mv[g] * r[5 * nc2 + g];
                            }
                            d2[c][0] = s0;
                            d2[c][1] = s1;
                            d2[c][2] = s2;
                            d2[c][3] = s3;
                            d2[c][4] = s4;
                            d2[c][5] = s5;
                        }
                        constexpr int kPair[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
                        for (int l = 0; l < 3; ++l) {
                            // du_i/dx_l = eps_{ijk} d_l d_j psi_k
                            acc.g[0 * 3 + l] += d2[2][kPair[l][1]] - d2[1][kPair[l][2]];
                            acc.g[1 * 3 + l] += d2[0][kPair[l][2]] - d2[2][kPair[l][0]];
                            acc.g[2 * 3 + l] += d2[1][kPair[l][0]] - d2[0][kPair[l][1]];
                        }
                    }
                }
                const std::size_t orig = tTree.order[k];
                detail::store(request, acc, orig, out);
                if (pse) {
                    Real dd[3] = {0, 0, 0};
                    const auto& P = *self;
                    const std::size_t i = orig;
                    for (const auto& [jb, je] : ranges) {
                        detail::psePair(ps.x.data(), ps.y.data(), ps.z.data(), ps.ax.data(),
                                        ps.ay.data(), ps.az.data(), ps.eps.data(),
                                        sortedVolume.data(), jb, je, px, py, pz, P.ax()[i],
                                        P.ay()[i], P.az()[i], P.volume()[i], P.eps()[i], dd);
                    }
                    (*dax)[i] += nu * dd[0];
                    (*day)[i] += nu * dd[1];
                    (*daz)[i] += nu * dd[2];
                }
            }
        }
    }
    stats_.nearPairs = nearPairs;
    stats_.singlePrecisionPairs = singlePairs;
    if (!sample.empty()) {
        const std::size_t m = sample.size();
        std::vector<Real> sx(m), sy(m), sz(m);
        for (std::size_t q = 0; q < m; ++q) {
            sx[q] = tgt.x[sample[q]];
            sy[q] = tgt.y[sample[q]];
            sz[q] = tgt.z[sample[q]];
        }
        FieldSamples ref;
        ref.reset(m, sampleReq);
        addDirect(src, {sx.data(), sy.data(), sz.data(), m}, sampleReq, ref);
        FieldSamples got;
        got.reset(m, sampleReq);
        std::vector<const std::vector<Real>*> a, b;
        for (int c = 0; c < 3 && request.velocity; ++c) {
            for (std::size_t q = 0; q < m; ++q) {
                got.velocity[c][q] = out.velocity[c][sample[q]] - before.velocity[c][q];
            }
            a.push_back(&got.velocity[c]);
            b.push_back(&ref.velocity[c]);
        }
        if (request.velocity) {
            stats_.sampledVelocityError = relativeRms(a, b);
        }
        a.clear();
        b.clear();
        for (int c = 0; c < 9 && request.gradient; ++c) {
            for (std::size_t q = 0; q < m; ++q) {
                got.gradient[c][q] = out.gradient[c][sample[q]] - before.gradient[c][q];
            }
            a.push_back(&got.gradient[c]);
            b.push_back(&ref.gradient[c]);
        }
        if (request.gradient) {
            stats_.sampledGradientError = relativeRms(a, b);
        }
    }
}

}  // namespace mantafsi::vortex
