// Steady rectangular wing of aspect ratio 6 with a thin symmetric section: lift slope against the
// converged flat-plate vortex-lattice value 4.21 /rad (issue 3, test 3).
//
// The pressure-integrated lift converges from below and more slowly than the circulation
// (Kutta–Joukowski) lift: the suction peak on the 4 % section's small nose radius (≈ 0.002 c)
// needs many chordwise panels. At the root strip the pressure/circulation lift ratio is 0.90,
// 0.97 and 0.99 for 12, 24 and 48 panels per surface, while the circulation lift slope is
// already within 0.3 % of its limit (≈ 4.31 /rad, +2.4 % over the flat plate: thickness).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "PanelTestMeshes.hpp"
#include "mantafsi/panel/PanelSolver.hpp"

namespace mantafsi::panel {
namespace {

constexpr double kChord = 1.0;
constexpr double kSemiSpan = 3.0;    // AR = 2 s / c = 6
constexpr double kThickness = 0.04;  // NACA 0004
constexpr double kAlphaDeg = 2.0;

// Lift slope (per rad) from the pressure-integrated lift at ±α on a half wing with the
// symmetry plane; `kjSlope` receives the Kutta–Joukowski slope ρU∫Γdy of the same solutions
// (Γ = the wake doublet strength), printed for comparison.
double liftSlope(int nc, int ns, double& kjSlope) {
    const auto mesh = testing::rectangularWing(kChord, kSemiSpan, kThickness, nc, ns, true);
    PanelOptions opt;
    opt.steady = true;
    opt.steadyWakeLength = 100.0 * kChord;  // a long flat wake of doublets along +x
    PanelSolver solver(mesh, opt);
    const double area = 2.0 * kSemiSpan * kChord;
    double cl[2];
    double clKj[2];
    for (int k = 0; k < 2; ++k) {
        const double a = (k == 0 ? 1.0 : -1.0) * kAlphaDeg * std::numbers::pi / 180.0;
        StepInput in;
        in.freeStream = {std::cos(a), 0.0, std::sin(a)};
        const StepResult r = solver.solve(in);
        const double lift = -r.forceWithImage.x * std::sin(a) + r.forceWithImage.z * std::cos(a);
        cl[k] = lift / (0.5 * opt.density * area);
        double circulation = 0.0;  // ∫Γ dy over the half span, m³/s
        for (std::size_t q = 0; q < mesh.trailingEdge.size(); ++q) {
            const auto& seg = mesh.trailingEdge[q];
            circulation +=
                r.kuttaMu[q] * std::abs(mesh.nodes[seg.nodeB].y - mesh.nodes[seg.nodeA].y);
        }
        clKj[k] = 2.0 * circulation / (0.5 * area);  // both halves, U = 1 m/s
    }
    const double twoAlpha = 2.0 * kAlphaDeg * std::numbers::pi / 180.0;
    kjSlope = (clKj[0] - clKj[1]) / twoAlpha;
    return (cl[0] - cl[1]) / twoAlpha;
}

TEST(PanelSolver, RectangularWingLiftSlopeConvergesMonotonicallyToTheLatticeValue) {
    const std::vector<std::pair<int, int>> meshes{{8, 6}, {12, 9}, {16, 12}, {24, 18}};
    std::vector<double> slope;
    for (const auto& [nc, ns] : meshes) {
        double kj = 0.0;
        slope.push_back(liftSlope(nc, ns, kj));
        std::printf(
            "AR 6 wing, %d x %d panels per surface (half): CL_alpha = %.4f /rad "
            "(pressure), %.4f /rad (Kutta-Joukowski)\n",
            nc, ns, slope.back(), kj);
    }
    // Monotone convergence: successive changes keep their sign and shrink.
    for (std::size_t k = 2; k < slope.size(); ++k) {
        const double d1 = slope[k - 1] - slope[k - 2];
        const double d2 = slope[k] - slope[k - 1];
        EXPECT_GT(d1 * d2, 0.0) << "mesh " << k;
        EXPECT_LT(std::abs(d2), std::abs(d1)) << "mesh " << k;
    }
    constexpr double kLatticeSlope = 4.21;
    // Issue 3, test 3: within 6 % (the 4 % thickness adds roughly +3 % in 2-D).
    constexpr double kRelativeTolerance = 0.06;
    EXPECT_NEAR(slope.back() / kLatticeSlope, 1.0, kRelativeTolerance);
}

}  // namespace
}  // namespace mantafsi::panel
