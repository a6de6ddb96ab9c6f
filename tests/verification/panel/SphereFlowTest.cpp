// Potential flow past a sphere (SPEC §10): surface Cp = 1 − (9/4) sin²θ.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "../ReportFigure.hpp"
#include "PanelTestMeshes.hpp"
#include "mantafsi/panel/PanelSolver.hpp"

namespace mantafsi::panel {
namespace {

// Max |Cp − Cp_exact| over the panels for a half sphere (symmetry plane y = 0) with nTheta
// rows, flow along +x; θ is the angle of the collocation point from the upstream axis.
double sphereMaxCpError(int nTheta) {
    const auto mesh = testing::ellipsoid(1.0, 1.0, 1.0, nTheta, 2 * nTheta, true);
    PanelOptions opt;
    opt.steady = true;
    PanelSolver solver(mesh, opt);
    StepInput in;
    in.freeStream = {1.0, 0.0, 0.0};
    const StepResult r = solver.solve(in);
    double err = 0.0;
    for (int i = 0; i < solver.panelCount(); ++i) {
        const Vec3 c = solver.centroid(i);
        const double cosTheta = -c.x / norm(c);
        const double exact = 1.0 - 2.25 * (1.0 - cosTheta * cosTheta);
        err = std::max(err, std::abs(r.cp[i] - exact));
    }
    return err;
}

TEST(PanelSolver, SphereSurfacePressureConvergesToTheAnalyticSolution) {
    const std::vector<int> rows{8, 16, 32};
    std::vector<double> err;
    for (int n : rows) {
        err.push_back(sphereMaxCpError(n));
        mantafsi::testing::reportFigure("sphere_max_cp_error", n * n, err.back());
        std::printf("sphere nTheta = %d (%d panels on the half): max |Cp error| = %.5f\n", n, n * n,
                    err.back());
    }
    for (std::size_t k = 1; k < err.size(); ++k) {
        const double order = std::log(err[k - 1] / err[k]) / std::log(2.0);
        std::printf("observed order %d -> %d: %.2f\n", rows[k - 1], rows[k], order);
        // Constant-strength panels with a least-squares gradient: first order at least.
        constexpr double kMinOrder = 1.0;
        EXPECT_GE(order, kMinOrder);
    }
    // Issue 3, test 1: under 2 % of the dynamic pressure at the finest mesh.
    constexpr double kMaxCpError = 0.02;
    EXPECT_LT(err.back(), kMaxCpError);
}

// Where potential flow's suction exceeds what water can give. The sphere in V∞ = 10 m/s
// (q = 50 kPa) has p = q (1 − 9/4 sin²θ), lowest −62.5 kPa at its equator; with the vapour
// pressure 30 kPa below the ambient the band sin²θ > 1.6 / 2.25 lies below it. Counted: every
// panel whose exact pressure is below by more than the mesh's Cp error (0.02, the test above),
// none above by more. Floored: the half sphere's side force Fy = −2 ∫₀^π p sin²θ dθ (R = 1)
// with p = max(p, p_v − p∞) matches its quadrature within that error over the half's
// projected area (π R²).
TEST(PanelSolver, SpherePressureBelowTheVapourPressureIsCountedAndFlooredWhereTheExactFlowIsBelowIt) {
    constexpr double kSpeed = 10.0;
    constexpr double kRho = 1000.0;
    constexpr double kQ = 0.5 * kRho * kSpeed * kSpeed;
    constexpr double kVapourGauge = -30000.0;
    constexpr double kCpError = 0.02;
    const auto mesh = testing::ellipsoid(1.0, 1.0, 1.0, 32, 64, true);
    const auto exactPressure = [&](double sin2) { return kQ * (1.0 - 2.25 * sin2); };
    StepInput in;
    in.freeStream = {kSpeed, 0.0, 0.0};

    PanelOptions opt;
    opt.steady = true;
    opt.density = kRho;
    opt.vapourGaugePressure = kVapourGauge;
    PanelSolver reported(mesh, opt);
    const StepResult r = reported.solve(in);
    EXPECT_NEAR(r.minimumPressure, exactPressure(1.0), kCpError * kQ);
    EXPECT_LT(r.pressure[static_cast<std::size_t>(r.minimumPressurePanel)], kVapourGauge);
    int surelyBelow = 0, mayBeBelow = 0;
    for (int i = 0; i < reported.panelCount(); ++i) {
        const Vec3 c = reported.centroid(i);
        const double cosTheta = -c.x / norm(c);
        const double exact = exactPressure(1.0 - cosTheta * cosTheta);
        surelyBelow += exact < kVapourGauge - kCpError * kQ ? 1 : 0;
        mayBeBelow += exact < kVapourGauge + kCpError * kQ ? 1 : 0;
    }
    std::printf("panels below the vapour pressure: %d (exact flow: %d to %d of %d)\n", r.panelsBelowVapour,
                surelyBelow, mayBeBelow, reported.panelCount());
    EXPECT_GT(surelyBelow, 0);
    EXPECT_GE(r.panelsBelowVapour, surelyBelow);
    EXPECT_LE(r.panelsBelowVapour, mayBeBelow);

    opt.floorAtVapourPressure = true;
    PanelSolver floored(mesh, opt);
    const StepResult f = floored.solve(in);
    EXPECT_EQ(f.panelsBelowVapour, r.panelsBelowVapour);
    EXPECT_DOUBLE_EQ(f.minimumPressure, r.minimumPressure);
    Vec3 below{};
    for (std::size_t i = 0; i < f.pressure.size(); ++i) {
        EXPECT_EQ(f.pressure[i], std::max(r.pressure[i], kVapourGauge)) << "panel " << i;
        if (r.pressure[i] < kVapourGauge) below += f.panelForce[i];
    }
    EXPECT_NEAR(f.forceBelowVapourWithImage.x, 2.0 * below.x, 1e-9 * kQ);
    EXPECT_NEAR(f.forceBelowVapourWithImage.z, 2.0 * below.z, 1e-9 * kQ);
    constexpr int kQuadrature = 200000;
    double fyExact = 0.0, fyExactUnfloored = 0.0;
    for (int k = 0; k < kQuadrature; ++k) {
        const double theta = (k + 0.5) * std::numbers::pi / kQuadrature;
        const double sin2 = std::sin(theta) * std::sin(theta);
        const double w = -2.0 * sin2 * std::numbers::pi / kQuadrature;
        fyExact += w * std::max(exactPressure(sin2), kVapourGauge);
        fyExactUnfloored += w * exactPressure(sin2);
    }
    std::printf("half sphere's side force: %.1f N floored (exact %.1f), %.1f N unfloored (exact %.1f)\n", f.force.y,
                fyExact, r.force.y, fyExactUnfloored);
    EXPECT_NEAR(f.force.y, fyExact, kCpError * kQ * std::numbers::pi);
    EXPECT_NEAR(r.force.y, fyExactUnfloored, kCpError * kQ * std::numbers::pi);
}

}  // namespace
}  // namespace mantafsi::panel
