#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "mantafsi/panel/Influence.hpp"
#include "mantafsi/panel/PanelField.hpp"

namespace mantafsi::panel {
namespace {

Vec3 mirrorY(const Vec3& v) {
    return {v.x, -v.y, v.z};
}

/// A warped 12 × 8 sheet of source–doublet panels above y = 0 plus a 3-row doublet-only wake
/// behind it, with random strengths: several blocks, near and far from any point of interest.
std::vector<PanelField::Element> sheetWithWake(std::mt19937& rng) {
    std::uniform_real_distribution<Real> strength(-1.0, 1.0);
    auto node = [](int i, int j) {
        const Real x = 0.01 * i;
        const Real y = 0.02 + 0.0125 * j;
        return Vec3{x, y, 0.004 * std::sin(30.0 * x) * (1.0 + 3.0 * y)};
    };
    std::vector<PanelField::Element> out;
    for (int i = 0; i < 15; ++i) {
        for (int j = 0; j < 8; ++j) {
            PanelField::Element e;
            e.shape =
                makePanelShape(node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1));
            e.sigma = i < 12 ? strength(rng) : 0.0;
            e.mu = strength(rng);
            out.push_back(e);
        }
    }
    return out;
}

/// The reference: every panel through the influence functions, images included.
Vec3 directSum(const std::vector<PanelField::Element>& elements,
               const Vec3& x,
               Real ratio,
               Real core) {
    Vec3 u{};
    Vec3 ui{};
    for (const auto& e : elements) {
        if (e.sigma != 0.0) {
            u += sourceVelocity(e.shape, x, ratio) * e.sigma;
            ui += sourceVelocity(e.shape, mirrorY(x), ratio) * e.sigma;
        }
        u += doubletVelocity(e.shape, x, ratio, core) * e.mu;
        ui += doubletVelocity(e.shape, mirrorY(x), ratio, core) * e.mu;
    }
    return u + mirrorY(ui);
}

TEST(PanelField, VelocityEqualsThePanelByPanelSumNearAndFar) {
    std::mt19937 rng(7);
    const auto elements = sheetWithWake(rng);
    constexpr Real kRatio = 5.0;
    constexpr Real kCore = 1e-4;
    const PanelField field(elements, true, kRatio, kCore);
    EXPECT_EQ(field.size(), elements.size());
    // Points on and near the sheet (inside many near fields), in the wake, and far away.
    std::uniform_real_distribution<Real> u01(0.0, 1.0);
    std::vector<Vec3> points;
    for (int k = 0; k < 300; ++k) {
        const Real scale = k < 100 ? 0.2 : (k < 200 ? 0.6 : 4.0);
        points.push_back(
            {scale * (u01(rng) - 0.3), scale * (u01(rng) - 0.2), scale * (u01(rng) - 0.5) * 0.3});
    }
    std::vector<Vec3> fast(points.size());
    field.velocity(points, fast);
    // Summation order differs (blocks): agreement to round-off of the largest terms.
    constexpr Real kRoundOff = 1e-12;
    Real worst = 0.0;
    for (std::size_t k = 0; k < points.size(); ++k) {
        const Vec3 ref = directSum(elements, points[k], kRatio, kCore);
        const Real err = norm(fast[k] - ref) / std::max(norm(ref), 1e-3);
        worst = std::max(worst, err);
        ASSERT_LT(err, kRoundOff) << "point " << k;
    }
    std::printf("PanelField: worst relative difference to the direct sum %.2e\n", worst);
}

/// Largest |G - central difference of velocityAt| over the 9 entries, relative to max |G|.
Real gradientMismatch(const PanelField& field, const Vec3& x, Real h) {
    Vec3 u{};
    std::array<Real, 9> g{};
    field.velocityGradientAt(x, u, g);
    EXPECT_LT(norm(u - field.velocityAt(x)), 1e-13 * std::max(norm(u), 1e-3));
    Real err = 0.0;
    Real scale = 0.0;
    for (int k = 0; k < 3; ++k) {
        Vec3 xp = x;
        Vec3 xm = x;
        xp[k] += h;
        xm[k] -= h;
        const Vec3 d = (field.velocityAt(xp) - field.velocityAt(xm)) * (0.5 / h);
        for (int i = 0; i < 3; ++i) {
            err = std::max(err, std::abs(g[static_cast<std::size_t>(3 * i + k)] - d[i]));
            scale = std::max(scale, std::abs(g[static_cast<std::size_t>(3 * i + k)]));
        }
    }
    return err / scale;
}

TEST(PanelField, GradientIsTheDerivativeOfTheVelocityNearAndFar) {
    std::mt19937 rng(5);
    const auto elements = sheetWithWake(rng);
    std::uniform_real_distribution<Real> u01(0.0, 1.0);
    // Central differences of velocityAt with h = 1e-6 m: truncation ~(h / 0.01 m)^2, round-off
    // ~1e-16 / h of the velocity, both well below 1e-6 of the gradient.
    constexpr Real kH = 1e-6;
    constexpr Real kTol = 1e-6;
    // Exact formulas for every panel (no far-field switch): the near-field gradient formulas.
    const PanelField exact(elements, true, kExactOnly, 1e-4);
    // Point formulas for every panel of a field seen from far: the analytic far-field gradient.
    const PanelField far(elements, true, 5.0, 1e-4);
    Real worstNear = 0.0;
    Real worstFar = 0.0;
    Real worstBand = 0.0;
    for (int k = 0; k < 40; ++k) {
        // 3-4.5 panel diameters above the sheet: its nearest panels in the Gauss-point tier.
        const Vec3 xb{0.14 * u01(rng), 0.03 + 0.08 * u01(rng), 0.05 + 0.02 * u01(rng)};
        worstBand = std::max(worstBand, gradientMismatch(far, xb, kH));
        const Vec3 xn{0.16 * u01(rng) - 0.005, 0.14 * u01(rng) - 0.03,
                      (k % 2 ? 0.008 : 0.015) + 0.03 * u01(rng)};
        worstNear = std::max(worstNear, gradientMismatch(exact, xn, kH));
        const Vec3 xf{2.0 * u01(rng) - 1.0 + 1.5, 2.0 * u01(rng) - 1.0, 2.0 * u01(rng) + 0.8};
        worstFar = std::max(worstFar, gradientMismatch(far, xf, kH));
        // The point formulas' gradient is symmetric and traceless (irrotational, solenoidal).
        Vec3 u{};
        std::array<Real, 9> g{};
        far.velocityGradientAt(xf, u, g);
        const Real gs = std::abs(g[0]) + std::abs(g[4]) + std::abs(g[8]) + std::abs(g[1]);
        EXPECT_LT(std::abs(g[0] + g[4] + g[8]), 1e-12 * gs);
        EXPECT_LT(std::abs(g[1] - g[3]) + std::abs(g[2] - g[6]) + std::abs(g[5] - g[7]),
                  1e-12 * gs);
    }
    std::printf(
        "PanelField gradient against differences of the velocity: near %.2e, band %.2e, far "
        "%.2e\n",
        worstNear, worstBand, worstFar);
    EXPECT_LT(worstNear, kTol);
    EXPECT_LT(worstBand, kTol);
    EXPECT_LT(worstFar, kTol);
    // The batch call gives the single-point values.
    std::vector<Vec3> pts{{0.05, 0.07, 0.02}, {0.3, -0.2, 0.1}, {3.0, 1.0, 2.0}};
    std::vector<Vec3> vel(pts.size());
    std::vector<std::array<Real, 9>> grad(pts.size());
    far.velocityGradient(pts, vel, grad);
    for (std::size_t k = 0; k < pts.size(); ++k) {
        Vec3 u{};
        std::array<Real, 9> g{};
        far.velocityGradientAt(pts[k], u, g);
        EXPECT_EQ(norm(u - vel[k]), 0.0);
        for (std::size_t i = 0; i < 9; ++i)
            EXPECT_EQ(g[i], grad[k][i]);
    }
}

TEST(PanelField, WithoutImageIsTheRealPanelsAlone) {
    std::mt19937 rng(11);
    const auto elements = sheetWithWake(rng);
    const PanelField field(elements, false, 5.0, 1e-4);
    const Vec3 x{0.05, 0.07, 0.01};
    Vec3 ref{};
    for (const auto& e : elements) {
        if (e.sigma != 0.0) ref += sourceVelocity(e.shape, x, 5.0) * e.sigma;
        ref += doubletVelocity(e.shape, x, 5.0, 1e-4) * e.mu;
    }
    EXPECT_LT(norm(field.velocityAt(x) - ref), 1e-12 * norm(ref));
}

}  // namespace
}  // namespace mantafsi::panel
