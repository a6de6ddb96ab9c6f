#pragma once

// Private to mantafsi_vortex: the SIMD particle-to-particle kernel shared by the direct sum and
// the near field of the fast summation.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/vortex/BiotSavart.hpp"
#include "mantafsi/vortex/GaussianKernel.hpp"

namespace mantafsi::vortex::detail {

/// Spreads the low 21 bits of v to every third bit (bit k -> bit 3k).
inline std::uint64_t spreadBits(std::uint64_t v) {
    v &= 0x1fffffu;
    v = (v | v << 32) & 0x1f00000000ffffu;
    v = (v | v << 16) & 0x1f0000ff0000ffu;
    v = (v | v << 8) & 0x100f00f00f00f00fu;
    v = (v | v << 4) & 0x10c30c30c30c30c3u;
    v = (v | v << 2) & 0x1249249249249249u;
    return v;
}

/// `order` = the points sorted by their Morton (Z-order) key on a 2^21 grid over the cube of
/// half-width `half` about `mid`: any contiguous run of them is spatially compact, so p2p's
/// per-block choice of the cheaper branches applies to most blocks. The octree's octant partition
/// is stable, so the particles of a leaf stay in this order.
inline void mortonOrder(const Real* px,
                        const Real* py,
                        const Real* pz,
                        std::size_t n,
                        const Real (&mid)[3],
                        Real half,
                        std::vector<std::size_t>& order) {
    constexpr Real kCells = 2097152.0;  // 2^21
    const Real scale = kCells / (2.0 * half);
    auto cell = [&](Real v, Real m) {
        const Real c = std::floor((v - (m - half)) * scale);
        return static_cast<std::uint64_t>(std::clamp(c, 0.0, kCells - 1.0));
    };
    std::vector<std::pair<std::uint64_t, std::size_t>> keyed(n);
    for (std::size_t i = 0; i < n; ++i) {
        keyed[i] = {spreadBits(cell(px[i], mid[0])) | spreadBits(cell(py[i], mid[1])) << 1 |
                        spreadBits(cell(pz[i], mid[2])) << 2,
                    i};
    }
    std::sort(keyed.begin(), keyed.end());
    order.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        order[i] = keyed[i].second;
    }
}

/// Centre `mid` and half-width (returned, slightly enlarged so every point lies strictly inside)
/// of the smallest axis-aligned cube about the points' bounding box centre that holds them.
inline Real boundingCube(const Real* px,
                         const Real* py,
                         const Real* pz,
                         std::size_t n,
                         Real (&mid)[3]) {
    Real lo[3] = {1e300, 1e300, 1e300};
    Real hi[3] = {-1e300, -1e300, -1e300};
    for (std::size_t i = 0; i < n; ++i) {
        const Real p[3] = {px[i], py[i], pz[i]};
        for (int d = 0; d < 3; ++d) {
            lo[d] = std::min(lo[d], p[d]);
            hi[d] = std::max(hi[d], p[d]);
        }
    }
    Real half = 0.0;
    for (int d = 0; d < 3; ++d) {
        half = std::max(half, 0.5 * (hi[d] - lo[d]));
        mid[d] = 0.5 * (hi[d] + lo[d]);
    }
    return half * (1.0 + 1e-12) + 1e-300;
}

/// mortonOrder over the points' own bounding cube.
inline void mortonOrder(const Real* px,
                        const Real* py,
                        const Real* pz,
                        std::size_t n,
                        std::vector<std::size_t>& order) {
    Real mid[3];
    const Real half = boundingCube(px, py, pz, n, mid);
    mortonOrder(px, py, pz, n, mid, half, order);
}

/// Sources with the per-particle constants of the kernel precomputed (SoA).
struct PreparedSources {
    std::vector<Real> x, y, z, ax, ay, az, eps, invEps2, coef;  // coef = 1/(4 pi eps^3)

    void assign(const SourcesView& s, const std::size_t* order = nullptr) {
        const std::size_t n = s.count;
        for (auto* v : {&x, &y, &z, &ax, &ay, &az, &eps, &invEps2, &coef}) {
            v->resize(n);
        }
        for (std::size_t k = 0; k < n; ++k) {
            const std::size_t j = order ? order[k] : k;
            x[k] = s.x[j];
            y[k] = s.y[j];
            z[k] = s.z[j];
            ax[k] = s.ax[j];
            ay[k] = s.ay[j];
            az[k] = s.az[j];
            eps[k] = s.eps[j];
            invEps2[k] = 1.0 / (s.eps[j] * s.eps[j]);
            coef[k] = kernel::kInv4Pi / (s.eps[j] * s.eps[j] * s.eps[j]);
        }
    }
};

/// Accumulators of one target point.
struct TargetSums {
    Real u[3] = {0, 0, 0};
    Real g[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    Real w[3] = {0, 0, 0};
};

/// Adds the field of sources [jb, je) at the point (px, py, pz) into acc. Regularised Biot-Savart
/// u = sum_j coef_j A(rho) alpha_j x r, du_i/dx_k = sum_j coef_j [A eps_{iak} alpha_a +
/// (sqrt(2/pi) e^{-s} - 3A)/|r|^2 r_k (alpha_j x r)_i], omega = sum_j coef_j sqrt(2/pi) e^{-s}
/// alpha_j (GaussianKernel.hpp). Branch-free so that the loops vectorise (AVX2: 4 pairs per
/// instruction).
///
/// The sources go in blocks of kP2PBlock, each in passes: the separations; the radial factors
/// with the velocity and the antisymmetric gradient part (the small-rho interpolant of A only in
/// blocks that have a pair with rho < 2.5: most pairs of a near field lie beyond); the 3 x 3
/// outer-product part of the gradient. A block whose pairs all lie at rho^2 >= rho2Singular takes
/// the singular Biot-Savart kernel (A = 1/rho^3, no exp, no vorticity): the fast summation
/// passes its near-field radius there, beyond which its far field uses that kernel too (the
/// leaf pairs of its near lists hold several times more pairs than the radius encloses); the
/// direct sum passes infinity and stays exact. One loop with all 15 sums of velocity and gradient
/// and both branches of A for every pair left AVX2's 16 vector registers no room for the kernel.
inline constexpr std::size_t kP2PBlock = 64;

/// Per-block scratch of p2p.
struct P2PBlock {
    alignas(64) Real rx[kP2PBlock];
    alignas(64) Real ry[kP2PBlock];
    alignas(64) Real rz[kP2PBlock];
    alignas(64) Real r2[kP2PBlock];
    alignas(64) Real rho2[kP2PBlock];
    alignas(64) Real fb[kP2PBlock];  // coef (sqrt(2/pi) e^{-s} - 3 A) / |r|^2
    alignas(64) Real fa[kP2PBlock];  // coef A
    alignas(64) Real e[kP2PBlock];   // exp(-rho^2 / 2)
    alignas(64) Real invR[kP2PBlock];
};

/// Which kernel a block's radial pass evaluates.
enum class P2PBranch { Singular, Large, LargeAndSmall };

/// Adds the velocity and the antisymmetric gradient part (coef A alpha) of one block, given
/// fa = coef A per pair.
template <bool kVel, bool kGrad>
inline void p2pLinear(const PreparedSources& s,
                      std::size_t b0,
                      std::size_t n,
                      const P2PBlock& blk,
                      Real (&uv)[3],
                      Real (&ga)[3]) {
    const Real* __restrict bax = s.ax.data() + b0;
    const Real* __restrict bay = s.ay.data() + b0;
    const Real* __restrict baz = s.az.data() + b0;
    const Real* __restrict rx = blk.rx;
    const Real* __restrict ry = blk.ry;
    const Real* __restrict rz = blk.rz;
    const Real* __restrict fa = blk.fa;
    Real u0 = 0, u1 = 0, u2 = 0, ga0 = 0, ga1 = 0, ga2 = 0;
#pragma omp simd reduction(+ : u0, u1, u2, ga0, ga1, ga2)
    for (std::size_t k = 0; k < n; ++k) {
        if constexpr (kVel) {
            u0 += fa[k] * (bay[k] * rz[k] - baz[k] * ry[k]);
            u1 += fa[k] * (baz[k] * rx[k] - bax[k] * rz[k]);
            u2 += fa[k] * (bax[k] * ry[k] - bay[k] * rx[k]);
        }
        if constexpr (kGrad) {
            ga0 += fa[k] * bax[k];
            ga1 += fa[k] * bay[k];
            ga2 += fa[k] * baz[k];
        }
    }
    uv[0] += u0;
    uv[1] += u1;
    uv[2] += u2;
    ga[0] += ga0;
    ga[1] += ga1;
    ga[2] += ga2;
}

/// The radial pass over one block: accumulates velocity, coef A alpha and vorticity; stores fa, fb.
/// Singular: A = 1/rho^3 and no vorticity (every pair beyond the near-field radius); Large: the
/// large-rho form of A only; LargeAndSmall: both, selected per pair. The Gaussian branches run in
/// three loops (exp and 1/|r|; A and the radial factors; the sums): as one loop body a pair's
/// dependency chain (exp, the interpolants of A, the sums: ~230 instructions for 4 pairs) was
/// longer than the reorder window, so the loop ran at one pair's latency rather than at the FMA
/// units' throughput (direct sum ~10 % faster).
template <bool kVel, bool kGrad, bool kVort, P2PBranch kBranch>
inline void p2pRadial(const PreparedSources& s,
                      std::size_t b0,
                      std::size_t n,
                      P2PBlock& blk,
                      Real (&uv)[3],
                      Real (&ga)[3],
                      Real (&wv)[3]) {
    const Real* __restrict bax = s.ax.data() + b0;
    const Real* __restrict bay = s.ay.data() + b0;
    const Real* __restrict baz = s.az.data() + b0;
    const Real* __restrict beps = s.eps.data() + b0;
    const Real* __restrict bco = s.coef.data() + b0;
    const Real* __restrict r2 = blk.r2;
    const Real* __restrict rho2 = blk.rho2;
    Real* __restrict fb = blk.fb;
    Real* __restrict fa = blk.fa;
    if constexpr (kBranch == P2PBranch::Singular) {
#pragma omp simd
        for (std::size_t k = 0; k < n; ++k) {
            const Real invR = 1.0 / std::sqrt(r2[k]);
            const Real invR2 = invR * invR;
            fa[k] = kernel::kInv4Pi * invR2 * invR;
            fb[k] = -3.0 * fa[k] * invR2;
        }
    } else {
        Real* __restrict e = blk.e;
        Real* __restrict invR = blk.invR;
#pragma omp simd
        for (std::size_t k = 0; k < n; ++k) {
            e[k] = kernel::expNegative(0.5 * rho2[k]);
            const Real r2s = r2[k] > 1e-300 ? r2[k] : 1e-300;
            invR[k] = 1.0 / std::sqrt(r2s);
        }
        Real w0 = 0, w1 = 0, w2 = 0;
#pragma omp simd reduction(+ : w0, w1, w2)
        for (std::size_t k = 0; k < n; ++k) {
            if constexpr (kVort) {
                const Real cw = bco[k] * kernel::kSqrt2OverPi * e[k];
                w0 += cw * bax[k];
                w1 += cw * bay[k];
                w2 += cw * baz[k];
            }
            if constexpr (kVel || kGrad) {
                Real a = kernel::regularisedALarge(beps[k] * invR[k], e[k]);
                if constexpr (kBranch == P2PBranch::LargeAndSmall) {
                    const Real aSmall = kernel::regularisedASmall(rho2[k]);
                    a = kernel::usesSmallBranch(rho2[k]) ? aSmall : a;
                }
                fa[k] = bco[k] * a;
                if constexpr (kGrad) {
                    fb[k] = bco[k] * (kernel::kSqrt2OverPi * e[k] - 3.0 * a) * (invR[k] * invR[k]);
                }
            }
        }
        wv[0] += w0;
        wv[1] += w1;
        wv[2] += w2;
    }
    if constexpr (kVel || kGrad) {
        p2pLinear<kVel, kGrad>(s, b0, n, blk, uv, ga);
    }
}

template <bool kVel, bool kGrad, bool kVort>
inline void p2p(const PreparedSources& s,
                std::size_t jb,
                std::size_t je,
                Real px,
                Real py,
                Real pz,
                Real rho2Singular,
                TargetSums& acc) {
    P2PBlock blk;
    Real uv[3] = {0, 0, 0}, ga[3] = {0, 0, 0}, wv[3] = {0, 0, 0};
    Real t00 = 0, t01 = 0, t02 = 0, t10 = 0, t11 = 0, t12 = 0, t20 = 0, t21 = 0, t22 = 0;
    for (std::size_t b0 = jb; b0 < je; b0 += kP2PBlock) {
        const std::size_t n = je - b0 < kP2PBlock ? je - b0 : kP2PBlock;
        const Real* __restrict bx = s.x.data() + b0;
        const Real* __restrict by = s.y.data() + b0;
        const Real* __restrict bz = s.z.data() + b0;
        const Real* __restrict bie2 = s.invEps2.data() + b0;
        Real* __restrict rx = blk.rx;
        Real* __restrict ry = blk.ry;
        Real* __restrict rz = blk.rz;
        Real* __restrict r2 = blk.r2;
        Real* __restrict rho2 = blk.rho2;
        Real rho2Min = kernel::kExpArgumentMax;
#pragma omp simd reduction(min : rho2Min)
        for (std::size_t k = 0; k < n; ++k) {
            rx[k] = px - bx[k];
            ry[k] = py - by[k];
            rz[k] = pz - bz[k];
            r2[k] = rx[k] * rx[k] + ry[k] * ry[k] + rz[k] * rz[k];
            rho2[k] = r2[k] * bie2[k];
            rho2Min = rho2Min < rho2[k] ? rho2Min : rho2[k];
        }
        if (rho2Min >= rho2Singular) {
            if constexpr (!kVel && !kGrad) continue;
            p2pRadial<kVel, kGrad, kVort, P2PBranch::Singular>(s, b0, n, blk, uv, ga, wv);
        } else if (kernel::usesSmallBranch(rho2Min)) {
            p2pRadial<kVel, kGrad, kVort, P2PBranch::LargeAndSmall>(s, b0, n, blk, uv, ga, wv);
        } else {
            p2pRadial<kVel, kGrad, kVort, P2PBranch::Large>(s, b0, n, blk, uv, ga, wv);
        }
        if constexpr (kGrad) {
            const Real* __restrict bax = s.ax.data() + b0;
            const Real* __restrict bay = s.ay.data() + b0;
            const Real* __restrict baz = s.az.data() + b0;
            const Real* __restrict fb = blk.fb;
#pragma omp simd reduction(+ : t00, t01, t02, t10, t11, t12, t20, t21, t22)
            for (std::size_t k = 0; k < n; ++k) {
                const Real qx = fb[k] * (bay[k] * rz[k] - baz[k] * ry[k]);
                const Real qy = fb[k] * (baz[k] * rx[k] - bax[k] * rz[k]);
                const Real qz = fb[k] * (bax[k] * ry[k] - bay[k] * rx[k]);
                t00 += qx * rx[k];
                t01 += qx * ry[k];
                t02 += qx * rz[k];
                t10 += qy * rx[k];
                t11 += qy * ry[k];
                t12 += qy * rz[k];
                t20 += qz * rx[k];
                t21 += qz * ry[k];
                t22 += qz * rz[k];
            }
        }
    }
    const Real u0 = uv[0], u1 = uv[1], u2 = uv[2], ga0 = ga[0], ga1 = ga[1], ga2 = ga[2];
    const Real w0 = wv[0], w1 = wv[1], w2 = wv[2];
    if constexpr (kVel) {
        acc.u[0] += u0;
        acc.u[1] += u1;
        acc.u[2] += u2;
    }
    if constexpr (kGrad) {
        // eps_{iak} alpha_a: row x = (0, -a_z, a_y), row y = (a_z, 0, -a_x), row z = (-a_y, a_x,
        // 0).
        acc.g[0] += t00;
        acc.g[1] += t01 - ga2;
        acc.g[2] += t02 + ga1;
        acc.g[3] += t10 + ga2;
        acc.g[4] += t11;
        acc.g[5] += t12 - ga0;
        acc.g[6] += t20 - ga1;
        acc.g[7] += t21 + ga0;
        acc.g[8] += t22;
    }
    if constexpr (kVort) {
        acc.w[0] += w0;
        acc.w[1] += w1;
        acc.w[2] += w2;
    }
}

/// Dispatch on the request flags (rho2Singular as for p2p).
inline void p2pRequest(const FieldRequest& r,
                       const PreparedSources& s,
                       std::size_t jb,
                       std::size_t je,
                       Real px,
                       Real py,
                       Real pz,
                       Real rho2Singular,
                       TargetSums& acc) {
    if (r.gradient) {
        if (r.vorticity) {
            p2p<true, true, true>(s, jb, je, px, py, pz, rho2Singular, acc);
        } else {
            p2p<true, true, false>(s, jb, je, px, py, pz, rho2Singular, acc);
        }
    } else if (r.velocity) {
        if (r.vorticity) {
            p2p<true, false, true>(s, jb, je, px, py, pz, rho2Singular, acc);
        } else {
            p2p<true, false, false>(s, jb, je, px, py, pz, rho2Singular, acc);
        }
    } else if (r.vorticity) {
        p2p<false, false, true>(s, jb, je, px, py, pz, rho2Singular, acc);
    }
}

/// Adds the accumulated sums of target i into out.
inline void store(const FieldRequest& r, const TargetSums& acc, std::size_t i, FieldSamples& out) {
    if (r.velocity) {
        for (int c = 0; c < 3; ++c) {
            out.velocity[c][i] += acc.u[c];
        }
    }
    if (r.gradient) {
        for (int c = 0; c < 9; ++c) {
            out.gradient[c][i] += acc.g[c];
        }
    }
    if (r.vorticity) {
        for (int c = 0; c < 3; ++c) {
            out.vorticity[c][i] += acc.w[c];
        }
    }
}

/// PSE exchange of target particle i (strength ti, volume vi, core ei) with sources [jb, je):
/// adds (2/eps_ij^2) sum_j (V_i alpha_j - V_j alpha_i) zeta_{eps_ij}(r) into d (times nu outside).
inline void psePair(const Real* __restrict x,
                    const Real* __restrict y,
                    const Real* __restrict z,
                    const Real* __restrict ax,
                    const Real* __restrict ay,
                    const Real* __restrict az,
                    const Real* __restrict eps,
                    const Real* __restrict vol,
                    std::size_t jb,
                    std::size_t je,
                    Real px,
                    Real py,
                    Real pz,
                    Real tax,
                    Real tay,
                    Real taz,
                    Real tv,
                    Real te,
                    Real d[3]) {
    // (2 pi)^{-3/2}
    constexpr Real kGaussNorm = 0.063493635934240969;
    Real d0 = 0, d1 = 0, d2 = 0;
#pragma omp simd reduction(+ : d0, d1, d2)
    for (std::size_t j = jb; j < je; ++j) {
        const Real rx = px - x[j];
        const Real ry = py - y[j];
        const Real rz = pz - z[j];
        const Real e2 = 0.5 * (te * te + eps[j] * eps[j]);
        const Real inv = 1.0 / e2;
        const Real zeta = kGaussNorm * inv * std::sqrt(inv) *
                          kernel::expNegative(0.5 * (rx * rx + ry * ry + rz * rz) * inv);
        const Real f = 2.0 * inv * zeta;
        d0 += f * (tv * ax[j] - vol[j] * tax);
        d1 += f * (tv * ay[j] - vol[j] * tay);
        d2 += f * (tv * az[j] - vol[j] * taz);
    }
    d[0] += d0;
    d[1] += d1;
    d[2] += d2;
}

}  // namespace mantafsi::vortex::detail
