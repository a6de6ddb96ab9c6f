#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>

#include "PanelTestMeshes.hpp"
#include "mantafsi/panel/MeshTopology.hpp"

namespace mantafsi::panel {
namespace {

TEST(MeshTopology, ClosedMeshHasANeighbourAcrossEveryEdge) {
    const auto mesh = testing::ellipsoid(1.0, 1.0, 1.0, 8, 12);
    const auto adj = buildEdgeAdjacency(mesh, defaultMergeTolerance(mesh));
    for (std::size_t i = 0; i < mesh.panels.size(); ++i) {
        const bool tri = mesh.panels[i][3] == mesh.panels[i][2];
        for (int e = 0; e < 4; ++e) {
            if (tri && e == 2) {
                EXPECT_EQ(adj.neighbour[i][e], kNoNeighbour);  // collapsed side
            } else {
                EXPECT_GE(adj.neighbour[i][e], 0) << "panel " << i << " edge " << e;
            }
        }
    }
}

TEST(MeshTopology, HalfMeshEdgesOnTheSymmetryPlaneSeeTheirMirrorImage) {
    const auto mesh = testing::ellipsoid(1.0, 1.0, 1.0, 8, 12, true);
    const auto adj = buildEdgeAdjacency(mesh, defaultMergeTolerance(mesh));
    int mirrored = 0;
    for (const auto& nb : adj.neighbour) {
        mirrored += static_cast<int>(std::count(nb.begin(), nb.end(), kMirrorNeighbour));
    }
    EXPECT_EQ(mirrored, 2 * 8);  // two meridians of 8 panels on y = 0
}

TEST(MeshTopology, DetectedTrailingEdgeMatchesTheWingBuilder) {
    for (const bool half : {true, false}) {
        const auto mesh = testing::rectangularWing(1.0, 3.0, 0.06, 10, 6, half);
        const auto found = detectTrailingEdge(mesh, 60.0 * std::numbers::pi / 180.0, {1, 0, 0});
        ASSERT_EQ(found.size(), mesh.trailingEdge.size()) << "half " << half;
        for (const auto& ref : mesh.trailingEdge) {
            const bool match = std::any_of(found.begin(), found.end(), [&](const auto& s) {
                return s.upperPanel == ref.upperPanel && s.lowerPanel == ref.lowerPanel;
            });
            EXPECT_TRUE(match) << "upper " << ref.upperPanel;
        }
    }
}

TEST(MeshTopology, DuplicatedTrailingEdgeNodesArePairedAsOneEdge) {
    auto mesh = testing::rectangularWing(1.0, 2.0, 0.06, 8, 4, true);
    // Give the lower surface its own copy of every trailing-edge node (an open boundary edge on
    // each side that only coincides geometrically).
    const int loop = 16;
    const int stations = static_cast<int>(mesh.nodes.size()) / loop;
    for (int j = 0; j < stations; ++j) {
        const int te = j * loop;
        mesh.nodes.push_back(mesh.nodes[te]);
        const int copy = static_cast<int>(mesh.nodes.size()) - 1;
        for (std::size_t p = 0; p < mesh.panels.size(); ++p) {
            auto& pn = mesh.panels[p];
            const bool lowerTe = (p % loop == 0) && p < static_cast<std::size_t>(4 * loop);
            for (int& k : pn) {
                if (lowerTe && k == te) {
                    k = copy;
                }
            }
        }
    }
    const auto found = detectTrailingEdge(mesh, 60.0 * std::numbers::pi / 180.0, {1, 0, 0});
    EXPECT_EQ(found.size(), mesh.trailingEdge.size());
}

}  // namespace
}  // namespace mantafsi::panel
