#pragma once

// Inline, branch-free (SIMD-friendly) evaluation of the Gaussian-regularised Biot-Savart kernel of
// SPEC §3.2. No libm call is made here, so these functions vectorise inside `omp simd` loops.
//
// With r = x - x_j, rho = |r|/eps and s = rho^2/2 the Gaussian core gives (Winckelmans & Leonard
// 1993, regularised kernels; q is the regularised lower incomplete gamma function P(3/2, s))
//   zeta_eps(r) = exp(-s) / ((2 pi)^{3/2} eps^3)                          smoothing function
//   q(rho)      = erf(rho/sqrt2) - sqrt(2/pi) rho exp(-s)                 fraction of circulation
//   u(x)        = sum_j q(rho)/(4 pi |r|^3) alpha_j x r = sum_j A(rho)/(4 pi eps^3) alpha_j x r
// with A(rho) = q(rho)/rho^3, a smooth even function (A(0) = sqrt(2/pi)/3). Its derivative gives the
// velocity gradient: d/ds A = (sqrt(2/pi) exp(-s) - 3 A)/rho^2.
//
// Stated error bounds (tested in tests/unit/vortex/GaussianKernelTest.cpp against long double):
//   expNegative(s):   relative error <= kExpRelativeError for 0 <= s <= kExpArgumentMax;
//   regularisedA:     relative error <= kARelativeError for all rho >= 0.

#include <bit>
#include <cstdint>

#include "mantafsi/core/Real.hpp"

namespace mantafsi::vortex::kernel {

/// sqrt(2/pi), the Gaussian's q'(rho)/rho^2 at rho = 0.
inline constexpr Real kSqrt2OverPi = 0.79788456080286535588;
/// 1/(4 pi).
inline constexpr Real kInv4Pi = 0.07957747154594766788;
/// Bound on the relative error of expNegative (Taylor remainder 0.347^13/13! plus rounding).
inline constexpr Real kExpRelativeError = 1.0e-15;
/// Largest argument of expNegative; larger arguments are clamped (exp(-700) ~ 1e-304 is zero here).
inline constexpr Real kExpArgumentMax = 700.0;
/// Bound on the relative error of regularisedA (Chebyshev truncation <= 5.4e-16, see
/// bench/vortex/KernelFit.cpp, plus double-precision Clenshaw rounding).
inline constexpr Real kARelativeError = 4.0e-15;

/// exp(-s) for s >= 0 without libm: Cody-Waite reduction s = n ln2 - r, |r| <= ln2/2, degree-12
/// Taylor polynomial for exp(-r), and 2^-n assembled in the exponent bits.
inline Real expNegative(Real s) {
    constexpr Real kLog2e = 1.4426950408889634074;
    constexpr Real kLn2Hi = 6.93147180369123816490e-01;
    constexpr Real kLn2Lo = 1.90821492927058770002e-10;
    constexpr Real kShifter = 6755399441055744.0;  // 1.5 * 2^52: rounds to an integer in the low bits
    const Real y = -(s < kExpArgumentMax ? s : kExpArgumentMax);
    const Real shifted = y * kLog2e + kShifter;
    const Real n = shifted - kShifter;
    const Real r = (y - n * kLn2Hi) - n * kLn2Lo;
    Real p = 1.0 / 479001600.0;
    p = p * r + 1.0 / 39916800.0;
    p = p * r + 1.0 / 3628800.0;
    p = p * r + 1.0 / 362880.0;
    p = p * r + 1.0 / 40320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    const std::uint64_t bits = (std::bit_cast<std::uint64_t>(shifted) + 1023u) << 52;
    return p * std::bit_cast<Real>(bits);
}

namespace detail {
// Chebyshev coefficients of A(rho) in t = 0.32 rho^2 - 1 (rho^2 in [0, 6.25]).
inline constexpr Real kSmall[16] = {
    1.36993572732065838266e-01,  -9.96427408621258826023e-02, 2.41081605291950771966e-02,
    -4.45483501907665042881e-03, 6.67832885621361337934e-04,  -8.42470858086294813446e-05,
    9.17193609380593678280e-06,  -8.78021314626642516944e-07, 7.49836896165994753517e-08,
    -5.77906049719041430782e-09, 4.05761330736366089772e-10,  -2.61586863950749224338e-11,
    1.55874635539233943188e-12,  -8.63412048766345162354e-14, 4.46769518556706761447e-15,
    -2.16855681090151464208e-16,
};
// Chebyshev coefficients of P(u) = u W(1/u), W(rho) = exp(rho^2/2) erfc(rho/sqrt2) + sqrt(2/pi) rho,
// in t = (2u - (1/9 + 2/5)) / (2/5 - 1/9), u = 1/rho in [1/9, 2/5].
inline constexpr Real kLarge[15] = {
    8.53191974417101556695e-01,  5.19534243804181034843e-02,  6.09016899720018866104e-03,
    -2.88989473772143560485e-04, 1.67280566927155581913e-06,  1.55686910966035529100e-06,
    -1.91828762309911938556e-07, 8.96543972491020409003e-09,  1.02875357725642720998e-09,
    -2.84774876209691616205e-10, 3.22857786241425442908e-11,  -1.04796453429694715054e-12,
    -3.78069713665059314867e-13, 9.41913427544285516979e-14,  -1.16916499810597318554e-14,
};
inline constexpr Real kRho2Split = 6.25;  // rho = 2.5
inline constexpr Real kUMin = 1.0 / 9.0;
inline constexpr Real kUMax = 0.4;

template <int N>
inline Real clenshaw(const Real (&c)[N], Real t) {
    Real b1 = 0.0;
    Real b2 = 0.0;
    const Real t2 = 2.0 * t;
    for (int k = N - 1; k >= 1; --k) {
        const Real b0 = c[k] + t2 * b1 - b2;
        b2 = b1;
        b1 = b0;
    }
    return c[0] + t * b1 - b2;
}
}  // namespace detail

/// A(rho) = q(rho)/rho^3 of the Gaussian core, from rho^2 and u = 1/rho (u is only used when
/// rho > 2.5, so any value, even inf, may be passed for small rho) and the precomputed exp(-rho^2/2).
inline Real regularisedA(Real rho2, Real u, Real expMinusS) {
    const Real xs = rho2 < detail::kRho2Split ? rho2 : detail::kRho2Split;
    const Real aSmall = detail::clenshaw(detail::kSmall, 0.32 * xs - 1.0);
    const Real uc = u < detail::kUMin ? detail::kUMin : (u > detail::kUMax ? detail::kUMax : u);
    constexpr Real kScale = 2.0 / (detail::kUMax - detail::kUMin);
    constexpr Real kShift = (detail::kUMax + detail::kUMin) / (detail::kUMax - detail::kUMin);
    const Real p = detail::clenshaw(detail::kLarge, kScale * uc - kShift);
    const Real u2 = uc * uc;
    const Real aLarge = u * u * u - expMinusS * u2 * p;
    return rho2 < detail::kRho2Split ? aSmall : aLarge;
}

/// Regularised A(rho) from rho alone (convenience for tests and scalar code).
inline Real regularisedA(Real rho) {
    const Real rho2 = rho * rho;
    const Real u = rho > 0.0 ? 1.0 / rho : 0.0;
    return regularisedA(rho2, u, expNegative(0.5 * rho2));
}

}  // namespace mantafsi::vortex::kernel
