// The panel solver on the product's geometry generator meshes (geometry::buildLiftingSurface).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "mantafsi/geometry/LiftingSurface.hpp"
#include "mantafsi/panel/PanelSolver.hpp"

namespace mantafsi::panel {
namespace {

geometry::LiftingSurface mantaBaseline() {
    model::Geometry g;
    g.kind = model::Geometry::Kind::MantaPlanform;
    g.sections = {{0.0, 0.22}, {0.176, 0.16}, {1.0, 0.08}};
    return geometry::buildLiftingSurface(g);
}

TEST(PanelSolver, DetectedTrailingEdgeOfTheMantaMeshMatchesTheGenerator) {
    const auto surf = mantaBaseline();
    const auto found = detectTrailingEdge(surf.mesh, 60.0 * std::numbers::pi / 180.0, {1, 0, 0});
    ASSERT_EQ(found.size(), surf.mesh.trailingEdge.size());
    for (const auto& ref : surf.mesh.trailingEdge) {
        EXPECT_TRUE(std::any_of(found.begin(), found.end(),
                                [&](const auto& s) {
                                    return s.upperPanel == ref.upperPanel &&
                                           s.lowerPanel == ref.lowerPanel;
                                }))
            << "upper panel " << ref.upperPanel;
    }
}

TEST(PanelSolver, StaticMantaAtIncidenceGivesLiftAndConsistentCirculation) {
    const auto surf = mantaBaseline();
    PanelOptions opt;
    opt.steady = true;
    PanelSolver solver(surf.mesh, opt);
    StepInput in;
    in.freeStream = {1.0, 0.0, 0.2};  // SPEC §9 study 5
    const StepResult r = solver.solve(in);
    const double q = 0.5 * opt.density * norm2(in.freeStream);
    const double cl = r.forceWithImage.z / (q * surf.planformArea);
    // Kutta–Joukowski lift from the wake circulation, both halves.
    double circulation = 0.0;
    for (std::size_t s = 0; s < surf.mesh.trailingEdge.size(); ++s) {
        const auto& seg = surf.mesh.trailingEdge[s];
        circulation +=
            r.kuttaMu[s] * std::abs(surf.mesh.nodes[seg.nodeB].y - surf.mesh.nodes[seg.nodeA].y);
    }
    const double clKj =
        2.0 * opt.density * norm(in.freeStream) * circulation / (q * surf.planformArea);
    std::printf("manta baseline, %d panels (half): CL = %.4f (pressure), %.4f (Kutta-Joukowski)\n",
                solver.panelCount(), cl, clKj);
    EXPECT_GT(cl, 0.0);
    // Pressure and circulation lift of a coarse thick low-aspect-ratio body agree to ~15 %
    // (the same mesh effect as in the AR 6 wing test, stronger for the 22 % thick body).
    constexpr double kLiftConsistency = 0.15;
    EXPECT_NEAR(cl / clKj, 1.0, kLiftConsistency) << "cl " << cl << " kj " << clKj;
    // The symmetric half carries no side force through the image.
    EXPECT_EQ(r.forceWithImage.y, 0.0);
}

}  // namespace
}  // namespace mantafsi::panel
