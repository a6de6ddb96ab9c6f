#include <gtest/gtest.h>
#include <immintrin.h>

#include <cmath>
#include <random>

#include "P2PKernelFloat.hpp"
#include "ReferenceKernel.hpp"
#include "mantafsi/vortex/FastSummation.hpp"

// The single-precision near field of the fast summation (engine/src/vortex/P2PKernelFloat.hpp):
// its inline exp, A(rho) and 1/sqrt against long double, and whole near fields against the
// double direct sum.

namespace mantafsi::vortex {
namespace {

using test::LD;
using test::referenceA;

/// f applied to eight floats at once.
template <typename F>
void lanes(F f, const float (&in)[8], float (&out)[8]) {
    _mm256_storeu_ps(out, f(_mm256_loadu_ps(in)));
}

TEST(NearFieldFloat, InlineExpMeetsItsStatedRelativeErrorBound) {
    double worst = 0.0;
    for (int i = 0; i < 80000; i += 8) {
        float s[8], e[8];
        for (int l = 0; l < 8; ++l) {
            s[l] = detail::kExpFloatArgumentMax * static_cast<float>(i + l) / 80000.0f;
        }
        lanes([](__m256 v) { return detail::floatk::expNegative(v); }, s, e);
        for (int l = 0; l < 8; ++l) {
            const LD ref = std::exp(-static_cast<LD>(s[l]));
            worst = std::fmax(worst, static_cast<double>(std::fabs((e[l] - ref) / ref)));
        }
    }
    std::printf("float exp(-s), 0 <= s <= 80: max relative error %.3g\n", worst);
    EXPECT_LE(worst, detail::kExpFloatRelativeError);
}

TEST(NearFieldFloat, ReciprocalSquareRootMeetsItsBoundOverFortyDecades) {
    double worst = 0.0;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> decade(-20.0, 20.0);
    for (int i = 0; i < 100000; i += 8) {
        float x[8], y[8];
        for (float& v : x) {
            v = static_cast<float>(std::pow(10.0, decade(rng)));
        }
        lanes([](__m256 v) { return detail::floatk::rsqrt(v); }, x, y);
        for (int l = 0; l < 8; ++l) {
            const LD ref = 1.0L / std::sqrt(static_cast<LD>(x[l]));
            worst = std::fmax(worst, static_cast<double>(std::fabs((y[l] - ref) / ref)));
        }
    }
    std::printf("float 1/sqrt(x): max relative error %.3g\n", worst);
    EXPECT_LE(worst, 3.0e-7);
}

TEST(NearFieldFloat, RegularisedAMeetsItsStatedRelativeErrorBound) {
    // As the kernel evaluates it: the small interpolant below rho = 2.5, else u^3 - e u^2 P(u)
    // from the float exp and u = 1/rho.
    double worst = 0.0;
    for (int i = 0; i < 60000; i += 8) {
        float rho2[8], u[8], e[8], small[8], large[8];
        for (int l = 0; l < 8; ++l) {
            const float rho = 30.0f * static_cast<float>(i + l) / 60000.0f;
            rho2[l] = rho * rho;
            u[l] = rho > 0.0f ? 1.0f / rho : 1.0e10f;
        }
        lanes(
            [](__m256 v) {
                return detail::floatk::expNegative(_mm256_mul_ps(_mm256_set1_ps(0.5f), v));
            },
            rho2, e);
        lanes([](__m256 v) { return detail::floatk::aSmall(v); }, rho2, small);
        _mm256_storeu_ps(large, detail::floatk::aLarge(_mm256_loadu_ps(u), _mm256_loadu_ps(e)));
        for (int l = 0; l < 8; ++l) {
            const LD ref = referenceA(std::sqrt(static_cast<LD>(rho2[l])));
            const float a = rho2[l] < 6.25f ? small[l] : large[l];
            worst = std::fmax(worst, static_cast<double>(std::fabs((a - ref) / ref)));
        }
    }
    std::printf("float A(rho), 0 <= rho <= 30: max relative error %.3g\n", worst);
    EXPECT_LE(worst, detail::kAFloatRelativeError);
}

/// 1500 particles in a cube of side 2 `scale` about `centre`, strengths of order `strength`, cores
/// of `eps` `scale` (times a random factor in [1 - spread, 1]).
ParticleSet cluster(Real scale, Real strength, const Vec3& centre, Real eps, Real spread = 0.0) {
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<Real> u(-1.0, 1.0);
    ParticleSet p;
    for (int i = 0; i < 1500; ++i) {
        p.add({centre.x + scale * u(rng), centre.y + scale * u(rng), centre.z + scale * u(rng)},
              {strength * u(rng), strength * u(rng), strength * u(rng)},
              eps * scale * (1.0 - spread * 0.5 * (1.0 + u(rng))));
    }
    return p;
}

struct NearErrors {
    Real velocity, gradient, vorticity;
    double singlePairs, nearPairs;
};

/// Relative RMS errors of the fast summation (leaves of 32) against the double direct sum,
/// self-evaluation. The cases are built so that no cell pair is translated: this compares the
/// near-field kernel alone.
NearErrors nearErrors(const ParticleSet& p, FastSummationOptions opt) {
    const FieldRequest req{true, true, true};
    FieldSamples ref;
    ref.reset(p.size(), req);
    addDirect(p.sources(), p.points(), req, ref);
    opt.directBelowPairs = 0.0;
    opt.leafSize = 32;
    FastSummation fmm(opt);
    FieldSamples fast;
    fast.reset(p.size(), req);
    fmm.evaluateSelf(p, req, fast, 0.0, nullptr, nullptr, nullptr);
    EXPECT_TRUE(fmm.stats().usedFast);
    EXPECT_EQ(fmm.stats().m2lCount, 0u);
    auto rms = [&](const std::vector<Real>* a, const std::vector<Real>* b, int n) {
        std::vector<const std::vector<Real>*> x, y;
        for (int c = 0; c < n; ++c) {
            x.push_back(&a[c]);
            y.push_back(&b[c]);
        }
        return relativeRms(x, y);
    };
    return {rms(fast.velocity.data(), ref.velocity.data(), 3),
            rms(fast.gradient.data(), ref.gradient.data(), 9),
            rms(fast.vorticity.data(), ref.vorticity.data(), 3), fmm.stats().singlePrecisionPairs,
            fmm.stats().nearPairs};
}

TEST(NearFieldFloat, MatchesTheDoubleDirectSumInAnyUnitsAndAtAnyDistanceFromTheOrigin) {
    // The same cluster in metres at the origin, in micrometres with tiny strengths, and 10 km away:
    // the gathered frame (leaf centre, largest core, largest strength) keeps the error the same.
    // Cores spread over 0.35..0.5 take the per-source constants through the float frame too. Cores
    // of 0.5 in a cube of side 2: every cell pair lies inside the near-field radius.
    struct Case {
        const char* name;
        Real scale, strength;
        Vec3 centre;
        Real spread;
    };
    for (const Case& c : {Case{"unit cube", 1.0, 1e-3, {0, 0, 0}, 0.0},
                          Case{"micrometres", 1e-6, 1e-21, {0, 0, 0}, 0.0},
                          Case{"10 km away", 1.0, 1e-3, {1e4, -3e3, 2e3}, 0.0},
                          Case{"mixed cores", 1.0, 1e-3, {0, 0, 0}, 0.3}}) {
        const NearErrors e = nearErrors(cluster(c.scale, c.strength, c.centre, 0.5, c.spread), {});
        std::printf("%s: velocity %.3g gradient %.3g vorticity %.3g (float pairs %.3g of %.3g)\n",
                    c.name, e.velocity, e.gradient, e.vorticity, e.singlePairs, e.nearPairs);
        EXPECT_EQ(e.singlePairs, e.nearPairs) << c.name;
        EXPECT_LT(e.velocity, 1e-6) << c.name;
        EXPECT_LT(e.gradient, 1e-6) << c.name;
        EXPECT_LT(e.vorticity, 1e-6) << c.name;
    }
    FastSummationOptions inDouble;
    inDouble.singlePrecisionNearField = false;
    const NearErrors d = nearErrors(cluster(1.0, 1e-3, {0, 0, 0}, 0.5), inDouble);
    std::printf("double near field: velocity %.3g gradient %.3g\n", d.velocity, d.gradient);
    EXPECT_EQ(d.singlePairs, 0.0);
    EXPECT_LT(d.velocity, 1e-12);
    EXPECT_LT(d.gradient, 1e-12);
}

TEST(NearFieldFloat, ASpreadOutNearFieldIsSummedInDouble) {
    // Cores of 0.01 in a cube of side 2 with everything in the near field (an opening angle so
    // small no cell pair is well separated): the gathered sources lie up to 300 cores from a
    // leaf's centre, beyond the float frame's 64. The tolerance of 1e-15 keeps the singular
    // kernel's cut-off below the 1e-12 asserted.
    FastSummationOptions opt;
    opt.theta = 0.01;
    opt.regularisationTolerance = 1e-15;
    const NearErrors e = nearErrors(cluster(1.0, 1e-3, {0, 0, 0}, 0.01), opt);
    EXPECT_EQ(e.singlePairs, 0.0);
    EXPECT_LT(e.velocity, 1e-12);
    EXPECT_LT(e.gradient, 1e-12);
}

}  // namespace
}  // namespace mantafsi::vortex
