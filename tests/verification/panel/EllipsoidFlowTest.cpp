// Triaxial 3:2:1 ellipsoid, flow along the long axis: Cp_min = 1 − (2 / (2 − α₀))² = −0.4048,
// α₀ = abc ∫₀^∞ dλ / ((a² + λ)^{3/2} (b² + λ)^{1/2} (c² + λ)^{1/2}) (Lamb, Hydrodynamics §114).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "PanelTestMeshes.hpp"
#include "mantafsi/panel/PanelSolver.hpp"

namespace mantafsi::panel {
namespace {

TEST(PanelSolver, TriaxialEllipsoidMinimumPressureMatchesTheAnalyticValue) {
    // Odd row count: a panel row straddles the x = 0 ring where the minimum lies.
    const auto mesh = testing::ellipsoid(3.0, 2.0, 1.0, 41, 48, true);
    PanelOptions opt;
    opt.steady = true;
    PanelSolver solver(mesh, opt);
    StepInput in;
    in.freeStream = {1.0, 0.0, 0.0};
    const StepResult r = solver.solve(in);
    const double cpMin = *std::min_element(r.cp.begin(), r.cp.end());
    constexpr double kCpMinExact = -0.4048;
    std::printf(
        "3:2:1 ellipsoid, %d panels on the half: Cp_min = %.5f (exact %.4f), error %.2f %%\n",
        solver.panelCount(), cpMin, kCpMinExact, 100.0 * (cpMin / kCpMinExact - 1.0));
    // Issue 3, test 2: within 3 %.
    constexpr double kRelativeTolerance = 0.03;
    EXPECT_NEAR(cpMin / kCpMinExact, 1.0, kRelativeTolerance);
}

}  // namespace
}  // namespace mantafsi::panel
