#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mantafsi/vortex/Remesh.hpp"

namespace mantafsi::vortex {
namespace {

/// Sum over particles of x_a x_b alpha_c (the second moments M4' must keep).
Real secondMoment(const ParticleSet& p, int a, int b, int c) {
    Real s = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec3 x = p.position(i);
        s += x[a] * x[b] * p.strength(i)[c];
    }
    return s;
}

ParticleSet randomParticles(std::size_t n, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<Real> u(-1.0, 1.0);
    ParticleSet p;
    for (std::size_t i = 0; i < n; ++i) {
        p.add({u(rng), 0.5 * u(rng), 0.2 * u(rng) + 3.0}, {u(rng), u(rng), u(rng)},
              0.1 + 0.02 * u(rng));
    }
    return p;
}

TEST(Remesh, KernelIsAPartitionOfUnityWithVanishingFirstAndSecondMoments) {
    EXPECT_EQ(m4Prime(0.0), 1.0);
    EXPECT_EQ(m4Prime(1.0), 0.0);
    EXPECT_EQ(m4Prime(-2.0), 0.0);
    EXPECT_EQ(m4Prime(2.5), 0.0);
    for (Real s : {0.0, 0.1, 0.37, 0.5, 0.81, 0.999}) {
        Real m0 = 0, m1 = 0, m2 = 0;
        for (int q = -1; q <= 2; ++q) {
            const Real w = m4Prime(s - q);
            m0 += w;
            m1 += (s - q) * w;
            m2 += (s - q) * (s - q) * w;
        }
        EXPECT_NEAR(m0, 1.0, 1e-15) << "s = " << s;
        EXPECT_NEAR(m1, 0.0, 1e-15) << "s = " << s;
        EXPECT_NEAR(m2, 0.0, 1e-15) << "s = " << s;
    }
}

TEST(Remesh, KeepsTotalStrengthImpulseAndSecondMomentsToRoundOff) {
    ParticleSet p = randomParticles(500, 7);
    const Vec3 w0 = p.totalVorticity();
    const Vec3 i0 = p.linearImpulse();
    const Real m0 = secondMoment(p, 0, 1, 2);
    const Real m1 = secondMoment(p, 2, 2, 0);
    RemeshOptions o;
    o.spacing = 0.1;
    o.threshold = 0.0;
    const RemeshReport r = remesh(p, o);
    EXPECT_EQ(r.moved, 500u);
    EXPECT_EQ(r.dropped, 0u);
    EXPECT_EQ(p.size(), r.created);
    EXPECT_GT(r.created, 500u);
    EXPECT_LT(norm(p.totalVorticity() - w0), 1e-12 * norm(w0) + 1e-13);
    EXPECT_LT(norm(p.linearImpulse() - i0), 1e-12 * norm(i0));
    EXPECT_NEAR(secondMoment(p, 0, 1, 2), m0, 1e-11 * std::fabs(m0) + 1e-12);
    EXPECT_NEAR(secondMoment(p, 2, 2, 0), m1, 1e-11 * std::fabs(m1) + 1e-12);
    for (std::size_t i = 0; i < p.size(); ++i) {
        EXPECT_NEAR(p.volume()[i], 1e-3, 1e-15);
        EXPECT_GE(p.eps()[i], 0.08 - 1e-12);  // weighted means of cores in [0.08, 0.12]
        EXPECT_LE(p.eps()[i], 0.12 + 1e-12);
    }
}

TEST(Remesh, ParticlesOnTheLatticeAreReproduced) {
    const Real h = 0.25;
    ParticleSet p;
    p.add({2 * h, -3 * h, 5 * h}, {0.1, -0.2, 0.3}, 0.3);
    p.add({7 * h, 0.0, -h}, {-1.0, 0.5, 0.0}, 0.3);
    RemeshOptions o;
    o.spacing = h;
    o.threshold = 1e-10;
    const RemeshReport r = remesh(p, o);
    EXPECT_EQ(r.moved, 2u);
    ASSERT_EQ(p.size(), 2u) << "a particle on a node lands on that node alone";
    EXPECT_LT(norm(p.position(0) - Vec3{2 * h, -3 * h, 5 * h}), 1e-15);
    EXPECT_LT(norm(p.strength(0) - Vec3{0.1, -0.2, 0.3}), 1e-15);
    EXPECT_LT(norm(p.strength(1) - Vec3{-1.0, 0.5, 0.0}), 1e-15);
    EXPECT_NEAR(p.eps()[1], 0.3, 1e-15);
}

TEST(Remesh, LeavesTheKeepBoxAloneAndReportsWhatTheThresholdDrops) {
    ParticleSet p = randomParticles(300, 11);
    const std::size_t inside = 17;
    for (std::size_t k = 0; k < inside; ++k) {
        p.add({0.01 * k, 0.0, 0.0}, {0.0, 1e-3 * k, 0.0}, 0.05);
    }
    const Vec3 w0 = p.totalVorticity();
    RemeshOptions o;
    o.spacing = 0.1;
    o.threshold = 1e-2;
    o.keepMin = {-0.5, -0.5, -0.5};
    o.keepMax = {0.5, 0.5, 0.5};
    const RemeshReport r = remesh(p, o);
    EXPECT_EQ(r.moved, 300u);
    EXPECT_GT(r.dropped, 0u);
    ASSERT_EQ(p.size(), inside + r.created);
    // The kept particles come first, unchanged and in order.
    for (std::size_t k = 0; k < inside; ++k) {
        EXPECT_EQ(p.position(k).x, 0.01 * k);
        EXPECT_EQ(p.strength(k).y, 1e-3 * k);
        EXPECT_EQ(p.eps()[k], 0.05);
    }
    EXPECT_LT(norm(p.totalVorticity() + r.droppedStrength - w0), 1e-12 * norm(w0));
}

}  // namespace
}  // namespace mantafsi::vortex
