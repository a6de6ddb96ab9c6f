#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "mantafsi/render/RenderError.hpp"
#include "mantafsi/render/SnapshotFile.hpp"

namespace mantafsi::render {
namespace {

snapshot::Snapshot sample(bool withGrid) {
    snapshot::Snapshot s;
    s.time = 2.125;
    s.step = 1700;
    s.caseName = "manta baseline (free)";
    s.symmetricAboutY0 = true;
    s.surface.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.5}};
    s.surface.panels = {{0, 1, 2, 3}, {0, 2, 3, 3}};
    s.surface.cp = {-0.5, 0.75};
    s.surface.displacement = {{0, 0, 1e-3}, {0, 0, 2e-3}, {0, 0, 3e-3}, {0, 0, 4e-3}};
    for (int i = 0; i < 5; ++i) {
        s.particles.position.push_back({1.0 + i, 0.1 * i, -0.2});
        s.particles.alpha.push_back({1e-4, -2e-4 * i, 3e-4});
        s.particles.coreRadius.push_back(0.04);
    }
    if (withGrid) {
        snapshot::GridField g;
        g.origin = {0.5, -0.25, 0.125};
        g.spacing = {0.1, 0.1, 0.05};
        g.dims = {3, 2, 2};
        for (std::size_t i = 0; i < g.pointCount(); ++i) {
            g.q.push_back(0.5 * static_cast<double>(i));
            g.vorticity.push_back({1.0, -2.0, static_cast<double>(i)});
        }
        s.grid = g;
    }
    return s;
}

void expectSame(const snapshot::Snapshot& a, const snapshot::Snapshot& b) {
    EXPECT_EQ(a.time, b.time);
    EXPECT_EQ(a.step, b.step);
    EXPECT_EQ(a.caseName, b.caseName);
    EXPECT_EQ(a.symmetricAboutY0, b.symmetricAboutY0);
    EXPECT_EQ(a.surface.nodes, b.surface.nodes);
    EXPECT_EQ(a.surface.panels, b.surface.panels);
    EXPECT_EQ(a.surface.cp, b.surface.cp);
    EXPECT_EQ(a.surface.displacement, b.surface.displacement);
    EXPECT_EQ(a.particles.position, b.particles.position);
    EXPECT_EQ(a.particles.alpha, b.particles.alpha);
    EXPECT_EQ(a.particles.coreRadius, b.particles.coreRadius);
    EXPECT_EQ(a.particles.vorticityMagnitude, b.particles.vorticityMagnitude);
    ASSERT_EQ(a.grid.has_value(), b.grid.has_value());
    if (a.grid) {
        EXPECT_EQ(a.grid->origin, b.grid->origin);
        EXPECT_EQ(a.grid->spacing, b.grid->spacing);
        EXPECT_EQ(a.grid->dims, b.grid->dims);
        EXPECT_EQ(a.grid->q, b.grid->q);
        EXPECT_EQ(a.grid->vorticity, b.grid->vorticity);
    }
}

TEST(SnapshotFile, RoundTripsEveryFieldExactly) {
    for (bool grid : {false, true}) {
        const auto s = sample(grid);
        std::stringstream buf;
        writeSnapshot(buf, s);
        expectSame(s, readSnapshot(buf));
    }
}

TEST(SnapshotFile, RoundTripsThroughAFile) {
    const auto s = sample(true);
    const auto path = std::filesystem::temp_directory_path() / "mantafsi-snapshot-test.mfsnap";
    writeSnapshotFile(path, s);
    expectSame(s, readSnapshotFile(path));
    std::filesystem::remove(path);
}

TEST(SnapshotFile, RejectsDamagedFiles) {
    std::stringstream buf;
    writeSnapshot(buf, sample(true));
    const std::string bytes = buf.str();
    {
        std::istringstream truncated(bytes.substr(0, bytes.size() - 9));
        EXPECT_THROW(readSnapshot(truncated), RenderError);
    }
    {
        std::string bad = bytes;
        bad[0] = 'X';
        std::istringstream in(bad);
        EXPECT_THROW(readSnapshot(in), RenderError);
    }
    {
        std::string bad = bytes;
        bad[8] = 2;  // version
        std::istringstream in(bad);
        EXPECT_THROW(readSnapshot(in), RenderError);
    }
    EXPECT_THROW(readSnapshotFile("/nonexistent/dir/x.mfsnap"), RenderError);
}

}  // namespace
}  // namespace mantafsi::render
