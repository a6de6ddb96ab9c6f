#include <gtest/gtest.h>

#include "mantafsi/vortex/ParticleSet.hpp"

namespace mantafsi::vortex {
namespace {

TEST(ParticleSet, MedianCoreIsTheMiddleCoreInAnyOrder) {
    ParticleSet p;
    EXPECT_EQ(p.medianCore(), 0.0);
    for (Real e : {0.4, 0.1, 0.3, 0.2, 0.5}) {
        p.add({0, 0, 0}, {0, 0, 1}, e);
    }
    EXPECT_EQ(p.medianCore(), 0.3);
    EXPECT_EQ(p.eps()[0], 0.4) << "the particles' own order is untouched";
}

TEST(ParticleSet, AddKeepAndDiagnostics) {
    ParticleSet p;
    p.reserve(4);
    EXPECT_GE(p.capacity(), 4u);
    p.add({1, 0, 0}, {0, 1, 0}, 0.1);
    p.add({0, 2, 0}, {0, 0, 1}, 0.2, 0.5);
    p.add({0, 0, 3}, {1, 0, 0}, 0.3);
    EXPECT_EQ(p.size(), 3u);
    EXPECT_DOUBLE_EQ(p.volume()[0], 1e-3);
    EXPECT_DOUBLE_EQ(p.volume()[1], 0.5);
    const Vec3 w = p.totalVorticity();
    EXPECT_DOUBLE_EQ(w.x, 1.0);
    EXPECT_DOUBLE_EQ(w.y, 1.0);
    EXPECT_DOUBLE_EQ(w.z, 1.0);
    // 1/2 [(1,0,0)x(0,1,0) + (0,2,0)x(0,0,1) + (0,0,3)x(1,0,0)] = 1/2 (2, 3, 1)
    const Vec3 imp = p.linearImpulse();
    EXPECT_DOUBLE_EQ(imp.x, 1.0);
    EXPECT_DOUBLE_EQ(imp.y, 1.5);
    EXPECT_DOUBLE_EQ(imp.z, 0.5);
    EXPECT_EQ(p.keepIf({1, 0, 1}), 1u);
    EXPECT_EQ(p.size(), 2u);
    EXPECT_DOUBLE_EQ(p.position(1).z, 3.0);
    EXPECT_DOUBLE_EQ(p.eps()[1], 0.3);
}

}  // namespace
}  // namespace mantafsi::vortex
