#include <gtest/gtest.h>

#include <cmath>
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
            e.shape = makePanelShape(node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1));
            e.sigma = i < 12 ? strength(rng) : 0.0;
            e.mu = strength(rng);
            out.push_back(e);
        }
    }
    return out;
}

/// The reference: every panel through the influence functions, images included.
Vec3 directSum(const std::vector<PanelField::Element>& elements, const Vec3& x, Real ratio, Real core) {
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
        points.push_back({scale * (u01(rng) - 0.3), scale * (u01(rng) - 0.2), scale * (u01(rng) - 0.5) * 0.3});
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
