#include <cmath>
#include <map>
#include <utility>

#include <gtest/gtest.h>

#include "mantafsi/geometry/LiftingSurface.hpp"

using mantafsi::Vec3;
using mantafsi::geometry::buildLiftingSurface;
using mantafsi::geometry::LiftingSurface;
using mantafsi::model::Geometry;

namespace {

Geometry mantaGeometry(int nx, int ny, bool symmetric) {
    Geometry g;
    g.sections = {{0.0, 0.22}, {0.176, 0.16}, {1.0, 0.08}};
    g.chordwisePanels = nx;
    g.spanwisePanels = ny;
    g.symmetryPlane = symmetric;
    return g;
}

Vec3 areaVector(const LiftingSurface& s, int p) {
    const auto& q = s.mesh.panels[static_cast<std::size_t>(p)];
    const auto& n = s.mesh.nodes;
    return 0.5 * cross(n[q[2]] - n[q[0]], n[q[3]] - n[q[1]]);
}

}  // namespace

TEST(LiftingSurface, MantaBaselineHas1200PanelsAndASharpTrailingEdge) {
    const auto s = buildLiftingSurface(mantaGeometry(15, 40, false));
    EXPECT_EQ(s.mesh.panelCount(), 1200);
    EXPECT_EQ(s.mesh.trailingEdge.size(), 40u);
    const auto half = buildLiftingSurface(mantaGeometry(15, 40, true));
    EXPECT_EQ(half.mesh.panelCount(), 600);
    EXPECT_TRUE(half.mesh.symmetricAboutY0);
}

TEST(LiftingSurface, FullMeshIsClosedEveryEdgeSharedByTwoPanelsInOppositeDirections) {
    const auto s = buildLiftingSurface(mantaGeometry(6, 12, false));
    std::map<std::pair<int, int>, int> directed;
    for (const auto& q : s.mesh.panels) {
        for (int e = 0; e < 4; ++e) {
            const int a = q[static_cast<std::size_t>(e)], b = q[static_cast<std::size_t>((e + 1) % 4)];
            if (a != b) ++directed[{a, b}];
        }
    }
    for (const auto& [edge, count] : directed) {
        EXPECT_EQ(count, 1) << edge.first << "-" << edge.second;
        EXPECT_EQ(directed.count({edge.second, edge.first}), 1u) << "edge " << edge.first << "-" << edge.second << " is open";
    }
}

TEST(LiftingSurface, AreaVectorsOfTheClosedBodySumToZero) {
    const auto s = buildLiftingSurface(mantaGeometry(10, 20, false));
    Vec3 sum;
    double total = 0.0;
    for (int p = 0; p < s.mesh.panelCount(); ++p) {
        sum += areaVector(s, p);
        total += norm(areaVector(s, p));
    }
    // Exact for planar-diagonal quads of a closed surface: round-off only.
    EXPECT_LT(norm(sum), 1e-12 * total);
}

TEST(LiftingSurface, NormalsPointOutOfTheBody) {
    const auto s = buildLiftingSurface(mantaGeometry(8, 16, true));
    const int nx = s.chordwisePanels;
    for (int j = 0; j < static_cast<int>(s.stationY.size()) - 2; ++j) {
        EXPECT_LT(areaVector(s, s.panelIndex(nx / 2, j)).z, 0.0) << "lower surface, strip " << j;
        EXPECT_GT(areaVector(s, s.panelIndex(nx + nx / 2, j)).z, 0.0) << "upper surface, strip " << j;
    }
    EXPECT_LT(areaVector(s, s.panelIndex(nx - 1, 0)).x, 0.0) << "leading edge faces upstream";
}

TEST(LiftingSurface, BodyAndFinPartsSplitAtTheJunctionStation) {
    const auto s = buildLiftingSurface(mantaGeometry(15, 40, true));
    bool junctionStation = false;
    for (double y : s.stationY) junctionStation |= std::abs(y - 0.176 * 1.6) < 1e-12;
    EXPECT_TRUE(junctionStation);
    for (int p = 0; p < s.mesh.panelCount(); ++p) {
        const auto& q = s.mesh.panels[static_cast<std::size_t>(p)];
        const double yc = 0.25 * (s.mesh.nodes[q[0]].y + s.mesh.nodes[q[1]].y + s.mesh.nodes[q[2]].y + s.mesh.nodes[q[3]].y);
        EXPECT_EQ(s.mesh.panelPart[static_cast<std::size_t>(p)], yc < 0.176 * 1.6 ? 0 : 1) << p;
    }
}

TEST(LiftingSurface, MeanChordFollowsThePlanformIntegral) {
    const auto s = buildLiftingSurface(mantaGeometry(15, 40, true));
    // Independent midpoint-rule integral of c(y) = c0 (x_TE − x_LE) over the half span.
    const int n = 200000;
    double area = 0.0;
    for (int i = 0; i < n; ++i) {
        const double eta = (i + 0.5) / n;
        area += 1.6 * (mantafsi::geometry::mantaTrailingEdge(eta) - mantafsi::geometry::mantaLeadingEdge(eta)) * 1.6 / n;
    }
    EXPECT_NEAR(s.planformArea, 2.0 * area, 1e-8);
    EXPECT_NEAR(s.meanChord, s.planformArea / 3.2, 1e-15);
}

TEST(LiftingSurface, SectionThicknessMatchesNaca4Digit) {
    // NACA 4-digit: maximum half thickness t/2 near 30 % chord.
    double peak = 0.0;
    for (int i = 0; i <= 1000; ++i) peak = std::max(peak, mantafsi::geometry::nacaHalfThickness(0.12, i / 1000.0));
    EXPECT_NEAR(peak, 0.06, 2e-4);
    EXPECT_NEAR(mantafsi::geometry::nacaHalfThickness(0.12, 1.0), 0.0, 1e-15) << "closed trailing edge";
}

TEST(LiftingSurface, RectangularWingHasConstantChord) {
    Geometry g;
    g.kind = Geometry::Kind::RectangularWing;
    g.span = 0.6;
    g.rootChord = 0.1;
    g.sections = {{0.0, 0.12}};
    g.chordwisePanels = 10;
    g.spanwisePanels = 24;
    const auto s = buildLiftingSurface(g);
    EXPECT_EQ(s.mesh.panelCount(), 240);
    EXPECT_NEAR(s.planformArea, 0.06, 1e-12);
    EXPECT_NEAR(s.meanChord, 0.1, 1e-12);
    for (int p = 0; p < s.mesh.panelCount(); ++p) EXPECT_EQ(s.mesh.panelPart[static_cast<std::size_t>(p)], 1);
}
