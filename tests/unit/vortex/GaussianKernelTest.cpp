#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ReferenceKernel.hpp"
#include "mantafsi/vortex/BiotSavart.hpp"
#include "mantafsi/vortex/GaussianKernel.hpp"

namespace mantafsi::vortex {
namespace {

using test::LD;
using test::referenceA;

TEST(GaussianKernel, InlineExpMeetsItsStatedRelativeErrorBound) {
    Real worst = 0.0;
    for (int i = 0; i <= 200000; ++i) {
        const Real s = 700.0 * i / 200000.0;
        const LD ref = std::exp(-static_cast<LD>(s));
        worst =
            std::fmax(worst, static_cast<Real>(std::fabs((kernel::expNegative(s) - ref) / ref)));
    }
    std::printf("expNegative: max relative error %.3g (bound %.3g)\n", worst,
                kernel::kExpRelativeError);
    EXPECT_LE(worst, kernel::kExpRelativeError);
}

TEST(GaussianKernel, InlineRegularisedFactorMeetsItsStatedRelativeErrorBound) {
    Real worst = 0.0;
    for (int i = 0; i <= 200000; ++i) {
        const Real rho = 20.0 * i / 200000.0;
        const LD ref = referenceA(rho);
        worst =
            std::fmax(worst, static_cast<Real>(std::fabs((kernel::regularisedA(rho) - ref) / ref)));
    }
    std::printf("regularisedA: max relative error %.3g (bound %.3g)\n", worst,
                kernel::kARelativeError);
    EXPECT_LE(worst, kernel::kARelativeError);
    EXPECT_NEAR(kernel::regularisedA(0.0), kernel::kSqrt2OverPi / 3.0, 1e-16);
}

SourcesView oneSource(const Real* p, const Real* a, const Real* eps) {
    return {p, p + 1, p + 2, a, a + 1, a + 2, eps, 1};
}

TEST(GaussianKernel, GradientMatchesFiniteDifferenceOfVelocity) {
    const Real p[3] = {0.1, -0.2, 0.05};
    const Real a[3] = {0.3, -0.7, 0.4};
    const Real eps[1] = {0.2};
    const auto src = oneSource(p, a, eps);
    // Central differences with h = 1e-5 eps: truncation ~ h^2 |u'''| and rounding ~ 1e-16 |u|/h;
    // both below 1e-8 of the gradient scale |alpha|/eps^3.
    constexpr Real kH = 2e-6;
    constexpr Real kTolerance = 1e-8;
    const Real scale = 0.86 / (eps[0] * eps[0] * eps[0]);
    for (Real dist : {0.0, 0.03, 0.2, 0.45, 0.5, 0.51, 1.3, 3.0}) {
        const Real t[3] = {p[0] + dist * 0.6, p[1] + dist * 0.48, p[2] + dist * 0.64};
        FieldSamples out;
        out.reset(1, {true, true, true});
        addDirect(src, {t, t + 1, t + 2, 1}, {true, true, true}, out);
        for (int k = 0; k < 3; ++k) {
            Real tp[3] = {t[0], t[1], t[2]};
            Real tm[3] = {t[0], t[1], t[2]};
            tp[k] += kH;
            tm[k] -= kH;
            FieldSamples up;
            FieldSamples um;
            up.reset(1, {});
            um.reset(1, {});
            addDirect(src, {tp, tp + 1, tp + 2, 1}, {}, up);
            addDirect(src, {tm, tm + 1, tm + 2, 1}, {}, um);
            for (int i = 0; i < 3; ++i) {
                const Real fd = (up.velocity[i][0] - um.velocity[i][0]) / (2 * kH);
                EXPECT_NEAR(out.gradient[3 * i + k][0], fd, kTolerance * scale) << "dist " << dist;
            }
        }
    }
}

TEST(GaussianKernel, FarFieldTendsToSingularBiotSavartAndVorticityToGaussian) {
    const Real p[3] = {0, 0, 0};
    const Real a[3] = {0, 0, 1.0};
    const Real eps[1] = {0.1};
    const Real t[3] = {1.0, 0.0, 0.0};
    FieldSamples out;
    out.reset(1, {true, false, true});
    addDirect(oneSource(p, a, eps), {t, t + 1, t + 2, 1}, {true, false, true}, out);
    // At rho = 10 the regularisation is below 1e-20: alpha x r / (4 pi r^3) = (0, 1/(4 pi), 0).
    EXPECT_NEAR(out.velocity[1][0], 1.0 / (4 * M_PI), 1e-15);
    const Real zeta = std::exp(-50.0) / (std::pow(2 * M_PI, 1.5) * 1e-3);
    EXPECT_NEAR(out.vorticity[2][0], zeta, 1e-12 * zeta);
}

TEST(GaussianKernel, QCriterionIsPositiveInTheCoreOfASingleParticle) {
    const Real p[3] = {0, 0, 0};
    const Real a[3] = {0, 0, 1e-3};
    const Real eps[1] = {0.1};
    const Real t[3] = {0.01, 0.0, 0.0};
    FieldSamples out;
    out.reset(1, {true, true, false});
    addDirect(oneSource(p, a, eps), {t, t + 1, t + 2, 1}, {true, true, false}, out);
    // Near the centre the flow is a solid-body rotation about z with rate omega/2 ~ coef A alpha:
    // Q = -1/2 (2 G_xy G_yx) = (coef A alpha_z)^2 > 0 to leading order.
    const Real rate = 1e-3 * kernel::kInv4Pi / 1e-3 * kernel::regularisedA(0.1);
    const auto q = qCriterion(out);
    EXPECT_NEAR(q[0], rate * rate, 1e-2 * rate * rate);
}

}  // namespace
}  // namespace mantafsi::vortex
