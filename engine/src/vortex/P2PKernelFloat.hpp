#pragma once

// Private to mantafsi_vortex: the single-precision kernel of the fast summation's near field.
//
// Why single precision: the fast summation promises a relative RMS error of 1e-4 (its far field
// and its regularisation cut-off), so a near-field pair needs ~1e-6, not double's 1e-15. In float
// AVX2 takes eight pairs an instruction instead of four, 1/|r| comes from the hardware's
// approximate reciprocal square root and one Newton step instead of a square root and a division,
// and exp and A(rho) need polynomials of half the degree. The direct sum (BiotSavart.cpp) stays
// in double: it is the reference the fast summation is checked against.
//
// Precision: a target leaf's near sources are gathered once into float arrays relative to the
// leaf's centre, so the coordinates' magnitude costs no digits, in units of the largest core L and
// the largest strength component S of all the sources, so that nothing over- or underflows
// whatever the units. The
// sums of each group of kGroupBlocks blocks (32 terms a lane) are carried into double. Stated
// bounds (tested in tests/unit/vortex/NearFieldFloatTest.cpp against long double and the double
// direct sum):
//
// * floatk::expNegative(s): relative error <= kExpFloatRelativeError for 0 <= s <= 80;
// * A(rho) from floatk::aSmall / aLarge: relative error <= kAFloatRelativeError;
// * floatk::rsqrt: relative error <= 3e-7;
// * a whole near field (1 500 particles, every pair near): relative RMS error of velocity,
//   gradient and vorticity below 1e-6 (2e-7 measured), in any units and 10 km from the origin.

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

#include "P2PKernel.hpp"
#include "mantafsi/core/Real.hpp"

#if !defined(__AVX2__) || !defined(__FMA__)
#error "the fast summation's near field is written for AVX2 and FMA (-march=x86-64-v3 or newer)"
#endif

namespace mantafsi::vortex::detail {

/// Largest argument of floatk::expNegative; larger ones are clamped (exp(-80) ~ 2e-35, normal).
inline constexpr float kExpFloatArgumentMax = 80.0f;
/// Bound on floatk::expNegative's relative error (Taylor remainder 0.347^8/8! = 5e-9, rounding).
inline constexpr double kExpFloatRelativeError = 3.0e-7;
/// Bound on the float A(rho)'s relative error (interpolation 1.6e-7 / 2.5e-8, see
/// bench/vortex/KernelFit.cpp `float 9 5`, plus rounding of u^3 - e u^2 P).
inline constexpr double kAFloatRelativeError = 6.0e-7;

namespace floatk {
// Degree-9 and degree-5 power-basis interpolants, as kSmall / kLarge of GaussianKernel.hpp but
// fitted for float (vortex_kernel_fit float 9 5).
inline constexpr float kSmall[10] = {
    1.135441481e-01f,  -8.669337710e-02f, 4.303635335e-02f,  -1.618287407e-02f, 4.914407543e-03f,
    -1.252111540e-03f, 2.743061305e-04f,  -5.286462529e-05f, 9.597912271e-06f,  -1.479439487e-06f,
};
inline constexpr float kLarge[6] = {
    8.471034782e-01f,  5.282817715e-02f, 1.216695555e-02f,
    -1.187095277e-03f, 1.338244535e-05f, 2.490990575e-05f,
};

inline __m256 set(float v) {
    return _mm256_set1_ps(v);
}

/// c[0] + c[1] t + ... by Estrin's scheme (short dependency chains, as GaussianKernel.hpp's).
template <int N>
inline __m256 estrin(const float (&c)[N], __m256 t) {
    static_assert(N >= 2 && N <= 16);
    __m256 pair[8];
    int m = 0;
    for (int k = 0; k < N; k += 2) {
        pair[m++] = k + 1 < N ? _mm256_fmadd_ps(set(c[k + 1]), t, set(c[k])) : set(c[k]);
    }
    __m256 power = _mm256_mul_ps(t, t);
    while (m > 1) {
        int next = 0;
        for (int k = 0; k < m; k += 2) {
            pair[next++] = k + 1 < m ? _mm256_fmadd_ps(pair[k + 1], power, pair[k]) : pair[k];
        }
        m = next;
        power = _mm256_mul_ps(power, power);
    }
    return pair[0];
}

/// exp(-s), s >= 0: Cody-Waite reduction s = n ln2 - r, |r| <= ln2/2, degree-7 Taylor polynomial,
/// 2^-n in the exponent bits.
inline __m256 expNegative(__m256 s) {
    constexpr float kTaylor[8] = {1.0f,         1.0f,          0.5f,          1.0f / 6.0f,
                                  1.0f / 24.0f, 1.0f / 120.0f, 1.0f / 720.0f, 1.0f / 5040.0f};
    const __m256 y =
        _mm256_sub_ps(_mm256_setzero_ps(), _mm256_min_ps(s, set(kExpFloatArgumentMax)));
    const __m256 n = _mm256_round_ps(_mm256_mul_ps(y, set(1.44269504f)),
                                     _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    const __m256 r =
        _mm256_fnmadd_ps(n, set(1.42860677e-06f), _mm256_fnmadd_ps(n, set(0.693145752f), y));
    const __m256 p = estrin(kTaylor, r);
    const __m256i bits =
        _mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
    return _mm256_mul_ps(p, _mm256_castsi256_ps(bits));
}

/// 1/sqrt(x) for x > 0 normal: the hardware estimate (relative error <= 1.5 2^-12) and one Newton
/// step (relative error ~3 (1.5 2^-12)^2 / 2 + rounding < 3e-7).
inline __m256 rsqrt(__m256 x) {
    const __m256 y = _mm256_rsqrt_ps(x);
    const __m256 h = _mm256_mul_ps(set(0.5f), x);
    return _mm256_mul_ps(y, _mm256_fnmadd_ps(h, _mm256_mul_ps(y, y), set(1.5f)));
}

/// A(rho) for rho^2 < 6.25 (larger rho^2 clamped), as regularisedASmall.
inline __m256 aSmall(__m256 rho2) {
    const __m256 x = _mm256_min_ps(rho2, set(6.25f));
    return estrin(kSmall, _mm256_fmsub_ps(set(0.32f), x, set(1.0f)));
}

/// A(rho) = u^3 - exp(-rho^2/2) u^2 P(u) for rho >= 2.5 (u = 1/rho clamped into [1/9, 0.4] for P).
inline __m256 aLarge(__m256 u, __m256 e) {
    constexpr float kUMin = 1.0f / 9.0f;
    constexpr float kUMax = 0.4f;
    constexpr float kScale = 2.0f / (kUMax - kUMin);
    constexpr float kShift = (kUMax + kUMin) / (kUMax - kUMin);
    const __m256 uc = _mm256_min_ps(_mm256_max_ps(u, set(kUMin)), set(kUMax));
    const __m256 p = estrin(kLarge, _mm256_fmsub_ps(set(kScale), uc, set(kShift)));
    const __m256 u3 = _mm256_mul_ps(_mm256_mul_ps(u, u), u);
    return _mm256_fnmadd_ps(_mm256_mul_ps(e, _mm256_mul_ps(uc, uc)), p, u3);
}

/// Sum of the eight lanes, in double.
inline double sum(__m256 v) {
    const __m256d lo = _mm256_cvtps_pd(_mm256_castps256_ps128(v));
    const __m256d hi = _mm256_cvtps_pd(_mm256_extractf128_ps(v, 1));
    const __m256d s = _mm256_add_pd(lo, hi);
    const __m128d t = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd(s, 1));
    return _mm_cvtsd_f64(_mm_add_sd(t, _mm_unpackhi_pd(t, t)));
}
}  // namespace floatk

/// The sources' strengths and core constants in float, in the fast summation's sorted order: in
/// units of the largest strength component `strength` and the largest core `length` (so nothing
/// over- or underflows whatever the units). Built once an evaluation; a leaf's gather copies them.
struct FloatSources {
    std::vector<float> ax, ay, az, eps, invEps2, coef;
    double length = 1.0;
    double strength = 0.0;  // 0: every strength is zero, nothing to add

    void assign(const PreparedSources& s) {
        const std::size_t n = s.x.size();
        double epsMax = 0.0;
        double alphaMax = 0.0;
#pragma omp simd reduction(max : epsMax, alphaMax)
        for (std::size_t j = 0; j < n; ++j) {
            epsMax = std::max(epsMax, s.eps[j]);
            alphaMax = std::max(alphaMax, std::max(std::abs(s.ax[j]),
                                                   std::max(std::abs(s.ay[j]), std::abs(s.az[j]))));
        }
        length = epsMax > 0.0 ? epsMax : 1.0;
        strength = alphaMax;
        for (auto* v : {&ax, &ay, &az, &eps, &invEps2, &coef}) {
            v->resize(n);
        }
        const double invL = 1.0 / length;
        const double l2 = length * length;
        const double l3 = l2 * length;
        const double invS = strength > 0.0 ? 1.0 / strength : 0.0;
        // Strengths below 1e-30 of the largest are flushed to zero: their float products would be
        // denormal (slow on every x86) and contribute nothing.
        constexpr double kFlush = 1e-30;
#pragma omp simd
        for (std::size_t j = 0; j < n; ++j) {
            const double a0 = s.ax[j] * invS;
            const double a1 = s.ay[j] * invS;
            const double a2 = s.az[j] * invS;
            ax[j] = static_cast<float>(std::abs(a0) < kFlush ? 0.0 : a0);
            ay[j] = static_cast<float>(std::abs(a1) < kFlush ? 0.0 : a1);
            az[j] = static_cast<float>(std::abs(a2) < kFlush ? 0.0 : a2);
            eps[j] = static_cast<float>(s.eps[j] * invL);
            invEps2[j] = static_cast<float>(s.invEps2[j] * l2);
            coef[j] = static_cast<float>(s.coef[j] * l3);
        }
    }
};

/// Farthest a gathered source or a target may lie from the leaf's centre, in units of the largest
/// core among the leaf's near sources, for the float kernel: float coordinates there are exact to
/// 2^-18 of that core (3.8e-6). Leaves reaching farther (sparse, spread-out particles) are summed
/// in double.
inline constexpr double kFloatExtentMax = 64.0;

/// A target leaf's near-field sources in float (see the header comment): positions relative to
/// `centre` in units of the FloatSources' length, padded to a multiple of 8 with strengthless
/// sources far away.
struct NearSourcesFloat {
    std::vector<float> x, y, z, ax, ay, az, eps, invEps2, coef;
    std::size_t count = 0;  // real sources (the arrays hold count rounded up to 8)
    double centre[3] = {0, 0, 0};
    const FloatSources* frame = nullptr;  // the units (length, strength) of the arrays

    /// Whether a leaf whose targets and near sources lie within `extent` (per axis) of its centre,
    /// the largest of those sources' cores being `coreMax`, may be summed in float.
    static bool fits(Real extent, Real coreMax) { return extent <= kFloatExtentMax * coreMax; }

    /// Gathers the sources of `ranges` (indices into s and f) about `c`.
    void gather(const PreparedSources& s,
                const FloatSources& f,
                const std::vector<std::pair<std::size_t, std::size_t>>& ranges,
                const Real (&c)[3]) {
        count = 0;
        for (const auto& [jb, je] : ranges) {
            count += je - jb;
        }
        centre[0] = c[0];
        centre[1] = c[1];
        centre[2] = c[2];
        frame = &f;
        const std::size_t padded = (count + 7) / 8 * 8;
        for (auto* v : {&x, &y, &z, &ax, &ay, &az, &eps, &invEps2, &coef}) {
            v->resize(padded);
        }
        if (f.strength == 0.0) {
            return;
        }
        const double invL = 1.0 / f.length;
        std::size_t k = 0;
        for (const auto& [jb, je] : ranges) {
            float* __restrict fx = x.data() + k - jb;
            float* __restrict fy = y.data() + k - jb;
            float* __restrict fz = z.data() + k - jb;
#pragma omp simd
            for (std::size_t j = jb; j < je; ++j) {
                fx[j] = static_cast<float>((s.x[j] - c[0]) * invL);
                fy[j] = static_cast<float>((s.y[j] - c[1]) * invL);
                fz[j] = static_cast<float>((s.z[j] - c[2]) * invL);
            }
            std::copy(f.ax.begin() + jb, f.ax.begin() + je, ax.begin() + k);
            std::copy(f.ay.begin() + jb, f.ay.begin() + je, ay.begin() + k);
            std::copy(f.az.begin() + jb, f.az.begin() + je, az.begin() + k);
            std::copy(f.eps.begin() + jb, f.eps.begin() + je, eps.begin() + k);
            std::copy(f.invEps2.begin() + jb, f.invEps2.begin() + je, invEps2.begin() + k);
            std::copy(f.coef.begin() + jb, f.coef.begin() + je, coef.begin() + k);
            k += je - jb;
        }
        for (; k < padded; ++k) {
            x[k] = y[k] = z[k] = 1.0e4f;
            ax[k] = ay[k] = az[k] = 0.0f;
            eps[k] = invEps2[k] = 1.0f;
            coef[k] = static_cast<float>(kernel::kInv4Pi);
        }
    }
};

/// Sources a block of the float kernel (a multiple of 8).
inline constexpr std::size_t kP2PFloatBlock = 64;
/// Blocks whose float sums are carried into double together (32 terms a lane).
inline constexpr std::size_t kGroupBlocks = 4;

/// Per-block scratch of p2pFloat.
struct P2PFloatBlock {
    alignas(32) float rx[kP2PFloatBlock];
    alignas(32) float ry[kP2PFloatBlock];
    alignas(32) float rz[kP2PFloatBlock];
    alignas(32) float r2[kP2PFloatBlock];
    alignas(32) float rho2[kP2PFloatBlock];
    alignas(32) float e[kP2PFloatBlock];  // exp(-rho^2/2)
    // fb (alpha x r), fb = coef (sqrt(2/pi) e - 3 A) / |r|^2: the outer-product part's row factors
    alignas(32) float qx[kP2PFloatBlock];
    alignas(32) float qy[kP2PFloatBlock];
    alignas(32) float qz[kP2PFloatBlock];
};

/// A group's float sums: velocity, coef A alpha, vorticity, and the outer-product part of the
/// gradient t00 t01 t02 t10 t11 t12 t20 t21 (t22 = -t00 - t11).
struct P2PFloatSums {
    __m256 u[3], ga[3], w[3], t[8];
    void clear() {
        for (int c = 0; c < 3; ++c) {
            u[c] = ga[c] = w[c] = _mm256_setzero_ps();
        }
        for (auto& v : t) {
            v = _mm256_setzero_ps();
        }
    }
};

/// The radial pass over one block (as p2pRadial): fb into the scratch, velocity, coef A alpha and
/// vorticity into the group sums. Accumulators are the loop's own, so they stay in registers.
template <bool kVel, bool kGrad, bool kVort, P2PBranch kBranch>
inline void p2pFloatRadial(const NearSourcesFloat& s,
                           std::size_t b0,
                           std::size_t n,
                           P2PFloatBlock& blk,
                           P2PFloatSums& sums) {
    using namespace floatk;
    __m256 u0 = _mm256_setzero_ps(), u1 = u0, u2 = u0, a0 = u0, a1 = u0, a2 = u0, w0 = u0, w1 = u0,
           w2 = u0;
    if constexpr (kBranch != P2PBranch::Singular) {
        for (std::size_t k = 0; k < n; k += 8) {
            const __m256 d2 = _mm256_max_ps(_mm256_load_ps(&blk.r2[k]), set(1.0e-20f));
            _mm256_store_ps(&blk.r2[k], rsqrt(d2));
            _mm256_store_ps(&blk.e[k],
                            expNegative(_mm256_mul_ps(set(0.5f), _mm256_load_ps(&blk.rho2[k]))));
        }
    }
    for (std::size_t k = 0; k < n; k += 8) {
        const std::size_t j = b0 + k;
        // Clamped: a target on a source (r = 0) takes the small branch, whose outer-product part
        // vanishes with r; the clamp only keeps 1/|r|^2 finite there.
        __m256 invR;
        if constexpr (kBranch == P2PBranch::Singular) {
            invR = rsqrt(_mm256_max_ps(_mm256_load_ps(&blk.r2[k]), set(1.0e-20f)));
        } else {
            invR = _mm256_load_ps(&blk.r2[k]);
        }
        const __m256 invR2 = _mm256_mul_ps(invR, invR);
        __m256 fa;
        __m256 fb = _mm256_setzero_ps();
        if constexpr (kBranch == P2PBranch::Singular) {
            fa =
                _mm256_mul_ps(set(static_cast<float>(kernel::kInv4Pi)), _mm256_mul_ps(invR2, invR));
            if constexpr (kGrad) {
                fb = _mm256_mul_ps(_mm256_mul_ps(set(-3.0f), fa), invR2);
            }
        } else {
            const __m256 q2 = _mm256_load_ps(&blk.rho2[k]);
            const __m256 e = _mm256_load_ps(&blk.e[k]);
            const __m256 co = _mm256_loadu_ps(&s.coef[j]);
            if constexpr (kVort) {
                const __m256 cw = _mm256_mul_ps(
                    co, _mm256_mul_ps(set(static_cast<float>(kernel::kSqrt2OverPi)), e));
                w0 = _mm256_fmadd_ps(cw, _mm256_loadu_ps(&s.ax[j]), w0);
                w1 = _mm256_fmadd_ps(cw, _mm256_loadu_ps(&s.ay[j]), w1);
                w2 = _mm256_fmadd_ps(cw, _mm256_loadu_ps(&s.az[j]), w2);
            }
            if constexpr (!kVel && !kGrad) {
                continue;
            }
            __m256 a = aLarge(_mm256_mul_ps(_mm256_loadu_ps(&s.eps[j]), invR), e);
            if constexpr (kBranch == P2PBranch::LargeAndSmall) {
                a = _mm256_blendv_ps(a, aSmall(q2), _mm256_cmp_ps(q2, set(6.25f), _CMP_LT_OQ));
            }
            fa = _mm256_mul_ps(co, a);
            if constexpr (kGrad) {
                const __m256 g = _mm256_fmsub_ps(set(static_cast<float>(kernel::kSqrt2OverPi)), e,
                                                 _mm256_mul_ps(set(3.0f), a));
                fb = _mm256_mul_ps(_mm256_mul_ps(co, g), invR2);
            }
        }
        const __m256 bx = _mm256_loadu_ps(&s.ax[j]);
        const __m256 by = _mm256_loadu_ps(&s.ay[j]);
        const __m256 bz = _mm256_loadu_ps(&s.az[j]);
        const __m256 x = _mm256_load_ps(&blk.rx[k]);
        const __m256 y = _mm256_load_ps(&blk.ry[k]);
        const __m256 z = _mm256_load_ps(&blk.rz[k]);
        const __m256 cx = _mm256_fmsub_ps(by, z, _mm256_mul_ps(bz, y));
        const __m256 cy = _mm256_fmsub_ps(bz, x, _mm256_mul_ps(bx, z));
        const __m256 cz = _mm256_fmsub_ps(bx, y, _mm256_mul_ps(by, x));
        u0 = _mm256_fmadd_ps(fa, cx, u0);
        u1 = _mm256_fmadd_ps(fa, cy, u1);
        u2 = _mm256_fmadd_ps(fa, cz, u2);
        if constexpr (kGrad) {
            _mm256_store_ps(&blk.qx[k], _mm256_mul_ps(fb, cx));
            _mm256_store_ps(&blk.qy[k], _mm256_mul_ps(fb, cy));
            _mm256_store_ps(&blk.qz[k], _mm256_mul_ps(fb, cz));
            a0 = _mm256_fmadd_ps(fa, bx, a0);
            a1 = _mm256_fmadd_ps(fa, by, a1);
            a2 = _mm256_fmadd_ps(fa, bz, a2);
        }
    }
    sums.u[0] = _mm256_add_ps(sums.u[0], u0);
    sums.u[1] = _mm256_add_ps(sums.u[1], u1);
    sums.u[2] = _mm256_add_ps(sums.u[2], u2);
    sums.ga[0] = _mm256_add_ps(sums.ga[0], a0);
    sums.ga[1] = _mm256_add_ps(sums.ga[1], a1);
    sums.ga[2] = _mm256_add_ps(sums.ga[2], a2);
    sums.w[0] = _mm256_add_ps(sums.w[0], w0);
    sums.w[1] = _mm256_add_ps(sums.w[1], w1);
    sums.w[2] = _mm256_add_ps(sums.w[2], w2);
}

/// The outer-product part of the gradient over one block, (fb alpha x r) r^T.
inline void p2pFloatOuter(std::size_t n, const P2PFloatBlock& blk, P2PFloatSums& sums) {
    __m256 t0 = _mm256_setzero_ps(), t1 = t0, t2 = t0, t3 = t0, t4 = t0, t5 = t0, t6 = t0, t7 = t0;
    for (std::size_t k = 0; k < n; k += 8) {
        const __m256 x = _mm256_load_ps(&blk.rx[k]);
        const __m256 y = _mm256_load_ps(&blk.ry[k]);
        const __m256 z = _mm256_load_ps(&blk.rz[k]);
        const __m256 qx = _mm256_load_ps(&blk.qx[k]);
        const __m256 qy = _mm256_load_ps(&blk.qy[k]);
        const __m256 qz = _mm256_load_ps(&blk.qz[k]);
        t0 = _mm256_fmadd_ps(qx, x, t0);
        t1 = _mm256_fmadd_ps(qx, y, t1);
        t2 = _mm256_fmadd_ps(qx, z, t2);
        t3 = _mm256_fmadd_ps(qy, x, t3);
        t4 = _mm256_fmadd_ps(qy, y, t4);
        t5 = _mm256_fmadd_ps(qy, z, t5);
        t6 = _mm256_fmadd_ps(qz, x, t6);
        t7 = _mm256_fmadd_ps(qz, y, t7);
    }
    const __m256 t[8] = {t0, t1, t2, t3, t4, t5, t6, t7};
    for (int c = 0; c < 8; ++c) {
        sums.t[c] = _mm256_add_ps(sums.t[c], t[c]);
    }
}

/// p2p (P2PKernel.hpp) in float over every source of `s` at the point (px, py, pz) (in s's
/// frame: metres), adding into acc in SI units. Same kernel, same per-block branches (singular
/// beyond rho2Singular, large, large and small); the gradient's zz entry is minus the sum of
/// the other two diagonal ones (each pair's outer-product part (alpha x r) r^T has zero trace).
template <bool kVel, bool kGrad, bool kVort>
inline void p2pFloat(const NearSourcesFloat& s,
                     Real px,
                     Real py,
                     Real pz,
                     Real rho2Singular,
                     TargetSums& acc) {
    using namespace floatk;
    if (s.frame == nullptr || s.frame->strength == 0.0 || s.count == 0) {
        return;
    }
    const double invL = 1.0 / s.frame->length;
    const __m256 tx = set(static_cast<float>((px - s.centre[0]) * invL));
    const __m256 ty = set(static_cast<float>((py - s.centre[1]) * invL));
    const __m256 tz = set(static_cast<float>((pz - s.centre[2]) * invL));
    const float cut = static_cast<float>(std::min(rho2Singular, 1.0e30));
    P2PFloatBlock blk;
    P2PFloatSums sums;
    sums.clear();
    double du[3] = {0, 0, 0}, dga[3] = {0, 0, 0}, dw[3] = {0, 0, 0},
           dt[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    auto flush = [&] {
        for (int c = 0; c < 3; ++c) {
            if constexpr (kVel) du[c] += sum(sums.u[c]);
            if constexpr (kGrad) dga[c] += sum(sums.ga[c]);
            if constexpr (kVort) dw[c] += sum(sums.w[c]);
        }
        if constexpr (kGrad) {
            for (int c = 0; c < 8; ++c) {
                dt[c] += sum(sums.t[c]);
            }
        }
        sums.clear();
    };
    const std::size_t padded = (s.count + 7) / 8 * 8;
    std::size_t blocks = 0;
    for (std::size_t b0 = 0; b0 < padded; b0 += kP2PFloatBlock) {
        const std::size_t n = std::min(kP2PFloatBlock, padded - b0);
        // Separations and rho^2.
        __m256 rmin = set(3.0e38f);
        for (std::size_t k = 0; k < n; k += 8) {
            const std::size_t j = b0 + k;
            const __m256 x = _mm256_sub_ps(tx, _mm256_loadu_ps(&s.x[j]));
            const __m256 y = _mm256_sub_ps(ty, _mm256_loadu_ps(&s.y[j]));
            const __m256 z = _mm256_sub_ps(tz, _mm256_loadu_ps(&s.z[j]));
            const __m256 d2 = _mm256_fmadd_ps(z, z, _mm256_fmadd_ps(y, y, _mm256_mul_ps(x, x)));
            const __m256 q2 = _mm256_mul_ps(d2, _mm256_loadu_ps(&s.invEps2[j]));
            _mm256_store_ps(&blk.rx[k], x);
            _mm256_store_ps(&blk.ry[k], y);
            _mm256_store_ps(&blk.rz[k], z);
            _mm256_store_ps(&blk.r2[k], d2);
            _mm256_store_ps(&blk.rho2[k], q2);
            rmin = _mm256_min_ps(rmin, q2);
        }
        __m128 m4 = _mm_min_ps(_mm256_castps256_ps128(rmin), _mm256_extractf128_ps(rmin, 1));
        m4 = _mm_min_ps(m4, _mm_movehl_ps(m4, m4));
        const float blockMin = _mm_cvtss_f32(_mm_min_ss(m4, _mm_movehdup_ps(m4)));
        if (blockMin >= cut) {
            if constexpr (!kVel && !kGrad) {
                continue;
            }
            p2pFloatRadial<kVel, kGrad, kVort, P2PBranch::Singular>(s, b0, n, blk, sums);
        } else if (blockMin < 6.25f) {
            p2pFloatRadial<kVel, kGrad, kVort, P2PBranch::LargeAndSmall>(s, b0, n, blk, sums);
        } else {
            p2pFloatRadial<kVel, kGrad, kVort, P2PBranch::Large>(s, b0, n, blk, sums);
        }
        if constexpr (kGrad) {
            p2pFloatOuter(n, blk, sums);
        }
        if (++blocks == kGroupBlocks) {
            flush();
            blocks = 0;
        }
    }
    flush();
    // Back to SI units: velocity S / L^2, gradient and vorticity S / L^3.
    const double su = s.frame->strength * invL * invL;
    const double sg = su * invL;
    if constexpr (kVel) {
        for (int c = 0; c < 3; ++c) {
            acc.u[c] += su * du[c];
        }
    }
    if constexpr (kGrad) {
        // eps_{iak} alpha_a: row x = (0, -a_z, a_y), row y = (a_z, 0, -a_x), row z = (-a_y, a_x,
        // 0).
        acc.g[0] += sg * dt[0];
        acc.g[1] += sg * (dt[1] - dga[2]);
        acc.g[2] += sg * (dt[2] + dga[1]);
        acc.g[3] += sg * (dt[3] + dga[2]);
        acc.g[4] += sg * dt[4];
        acc.g[5] += sg * (dt[5] - dga[0]);
        acc.g[6] += sg * (dt[6] - dga[1]);
        acc.g[7] += sg * (dt[7] + dga[0]);
        acc.g[8] -= sg * (dt[0] + dt[4]);
    }
    if constexpr (kVort) {
        for (int c = 0; c < 3; ++c) {
            acc.w[c] += sg * dw[c];
        }
    }
}

/// Dispatch on the request flags, as p2pRequest.
inline void p2pFloatRequest(const FieldRequest& r,
                            const NearSourcesFloat& s,
                            Real px,
                            Real py,
                            Real pz,
                            Real rho2Singular,
                            TargetSums& acc) {
    if (r.gradient) {
        if (r.vorticity) {
            p2pFloat<true, true, true>(s, px, py, pz, rho2Singular, acc);
        } else {
            p2pFloat<true, true, false>(s, px, py, pz, rho2Singular, acc);
        }
    } else if (r.velocity) {
        if (r.vorticity) {
            p2pFloat<true, false, true>(s, px, py, pz, rho2Singular, acc);
        } else {
            p2pFloat<true, false, false>(s, px, py, pz, rho2Singular, acc);
        }
    } else if (r.vorticity) {
        p2pFloat<false, false, true>(s, px, py, pz, rho2Singular, acc);
    }
}

}  // namespace mantafsi::vortex::detail
