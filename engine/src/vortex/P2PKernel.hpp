#pragma once

// Private to mantafsi_vortex: the SIMD particle-to-particle kernel shared by the direct sum and
// the near field of the fast summation.

#include <cmath>
#include <cstddef>
#include <vector>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/vortex/BiotSavart.hpp"
#include "mantafsi/vortex/GaussianKernel.hpp"

namespace mantafsi::vortex::detail {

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
/// alpha_j (GaussianKernel.hpp). Branch-free so that the loop vectorises (AVX2: 4 pairs per
/// instruction).
template <bool kVel, bool kGrad, bool kVort>
inline void p2p(const PreparedSources& s,
                std::size_t jb,
                std::size_t je,
                Real px,
                Real py,
                Real pz,
                TargetSums& acc) {
    const Real* __restrict sx = s.x.data();
    const Real* __restrict sy = s.y.data();
    const Real* __restrict sz = s.z.data();
    const Real* __restrict sax = s.ax.data();
    const Real* __restrict say = s.ay.data();
    const Real* __restrict saz = s.az.data();
    const Real* __restrict seps = s.eps.data();
    const Real* __restrict sie2 = s.invEps2.data();
    const Real* __restrict sco = s.coef.data();
    Real u0 = 0, u1 = 0, u2 = 0;
    Real ga0 = 0, ga1 = 0, ga2 = 0;  // sum coef A alpha (antisymmetric part of the gradient)
    Real t00 = 0, t01 = 0, t02 = 0, t10 = 0, t11 = 0, t12 = 0, t20 = 0, t21 = 0, t22 = 0;
    Real w0 = 0, w1 = 0, w2 = 0;
#pragma omp simd reduction(+ : u0, u1, u2, ga0, ga1, ga2, t00, t01, t02, t10, t11, t12, t20, t21, t22, w0, w1, w2)
    for (std::size_t j = jb; j < je; ++j) {
        const Real rx = px - sx[j];
        const Real ry = py - sy[j];
        const Real rz = pz - sz[j];
        const Real r2 = rx * rx + ry * ry + rz * rz;
        const Real rho2 = r2 * sie2[j];
        const Real e = kernel::expNegative(0.5 * rho2);
        if constexpr (kVort) {
            const Real cw = sco[j] * kernel::kSqrt2OverPi * e;
            w0 += cw * sax[j];
            w1 += cw * say[j];
            w2 += cw * saz[j];
        }
        if constexpr (kVel || kGrad) {
            const Real r2s = r2 > 1e-300 ? r2 : 1e-300;
            const Real invR = 1.0 / std::sqrt(r2s);
            const Real a = kernel::regularisedA(rho2, seps[j] * invR, e);
            const Real ca = sco[j] * a;
            const Real cx = say[j] * rz - saz[j] * ry;
            const Real cy = saz[j] * rx - sax[j] * rz;
            const Real cz = sax[j] * ry - say[j] * rx;
            if constexpr (kVel) {
                u0 += ca * cx;
                u1 += ca * cy;
                u2 += ca * cz;
            }
            if constexpr (kGrad) {
                const Real cb = sco[j] * (kernel::kSqrt2OverPi * e - 3.0 * a) * (invR * invR);
                ga0 += ca * sax[j];
                ga1 += ca * say[j];
                ga2 += ca * saz[j];
                const Real bx = cb * cx;
                const Real by = cb * cy;
                const Real bz = cb * cz;
                t00 += bx * rx;
                t01 += bx * ry;
                t02 += bx * rz;
                t10 += by * rx;
                t11 += by * ry;
                t12 += by * rz;
                t20 += bz * rx;
                t21 += bz * ry;
                t22 += bz * rz;
            }
        }
    }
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

/// Dispatch on the request flags.
inline void p2pRequest(const FieldRequest& r,
                       const PreparedSources& s,
                       std::size_t jb,
                       std::size_t je,
                       Real px,
                       Real py,
                       Real pz,
                       TargetSums& acc) {
    if (r.gradient) {
        if (r.vorticity) {
            p2p<true, true, true>(s, jb, je, px, py, pz, acc);
        } else {
            p2p<true, true, false>(s, jb, je, px, py, pz, acc);
        }
    } else if (r.velocity) {
        if (r.vorticity) {
            p2p<true, false, true>(s, jb, je, px, py, pz, acc);
        } else {
            p2p<true, false, false>(s, jb, je, px, py, pz, acc);
        }
    } else if (r.vorticity) {
        p2p<false, false, true>(s, jb, je, px, py, pz, acc);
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
