#include <gtest/gtest.h>

#include <random>

#include "mantafsi/vortex/FastSummation.hpp"

namespace mantafsi::vortex {
namespace {

ParticleSet randomCube(std::size_t n, unsigned seed, Real eps) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<Real> u(-1.0, 1.0);
    ParticleSet p;
    for (std::size_t i = 0; i < n; ++i) {
        p.add({u(rng), u(rng), u(rng)}, {u(rng) * 1e-3, u(rng) * 1e-3, u(rng) * 1e-3}, eps);
    }
    return p;
}

struct Errors {
    Real velocity;
    Real gradient;
};

Errors compare(const ParticleSet& p, const PointsView& targets, FastSummationOptions opt) {
    const FieldRequest req{true, true, false};
    FieldSamples ref;
    ref.reset(targets.count, req);
    addDirect(p.sources(), targets, req, ref);
    opt.directBelowPairs = 0.0;
    FastSummation fmm(opt);
    FieldSamples fast;
    fast.reset(targets.count, req);
    fmm.evaluate(p.sources(), targets, req, fast);
    EXPECT_TRUE(fmm.stats().usedFast);
    EXPECT_GT(fmm.stats().m2lCount, 0u);
    std::vector<const std::vector<Real>*> ua, ub, ga, gb;
    for (int c = 0; c < 3; ++c) {
        ua.push_back(&fast.velocity[c]);
        ub.push_back(&ref.velocity[c]);
    }
    for (int c = 0; c < 9; ++c) {
        ga.push_back(&fast.gradient[c]);
        gb.push_back(&ref.gradient[c]);
    }
    return {relativeRms(ua, ub), relativeRms(ga, gb)};
}

TEST(FastSummation, NearFieldRadiusIsAboutFiveAndAHalfCoresAtOneInAMillion) {
    EXPECT_NEAR(FastSummation::nearFieldRadius(1e-6), 5.55, 0.05);
}

TEST(FastSummation, MatchesDirectSumAtSeparateTargetsAndImprovesWithOrder) {
    const ParticleSet p = randomCube(4000, 1, 0.02);
    const ParticleSet t = randomCube(1500, 2, 0.02);
    Real previous = 1.0;
    for (int order : {3, 5, 7, 9}) {
        FastSummationOptions opt;
        opt.order = order;
        opt.leafSize = 32;
        const Errors e = compare(p, t.points(), opt);
        std::printf("order %d: velocity %.3g gradient %.3g\n", order, e.velocity, e.gradient);
        EXPECT_LT(e.gradient, previous);
        previous = e.gradient;
    }
    // Default options promise 1e-4 relative RMS (SPEC §3.2, issue 3).
    const Errors e = compare(p, t.points(), FastSummationOptions{});
    EXPECT_LT(e.velocity, 1e-4);
    EXPECT_LT(e.gradient, 1e-4);
}

TEST(FastSummation, SelfEvaluationWithPseMatchesDirect) {
    ParticleSet p = randomCube(3000, 3, 0.08);
    const FieldRequest req{true, false, true};
    FieldSamples ref;
    ref.reset(p.size(), req);
    addDirect(p.sources(), p.points(), req, ref);
    std::vector<Real> rx(p.size(), 0.0), ry(p.size(), 0.0), rz(p.size(), 0.0);
    addPseDirect(p, 1e-3, rx, ry, rz);
    FastSummationOptions opt;
    opt.directBelowPairs = 0.0;
    opt.leafSize = 32;
    FastSummation fmm(opt);
    FieldSamples fast;
    fast.reset(p.size(), req);
    std::vector<Real> fx(p.size(), 0.0), fy(p.size(), 0.0), fz(p.size(), 0.0);
    fmm.evaluateSelf(p, req, fast, 1e-3, &fx, &fy, &fz);
    EXPECT_LT(relativeRms({&fast.velocity[0], &fast.velocity[1], &fast.velocity[2]},
                          {&ref.velocity[0], &ref.velocity[1], &ref.velocity[2]}),
              1e-4);
    // Vorticity and PSE are Gaussian-short-ranged: the near field alone holds them to the
    // regularisation tolerance (1e-6) times the local/peak ratio.
    EXPECT_LT(relativeRms({&fast.vorticity[0], &fast.vorticity[1], &fast.vorticity[2]},
                          {&ref.vorticity[0], &ref.vorticity[1], &ref.vorticity[2]}),
              1e-5);
    EXPECT_LT(relativeRms({&fx, &fy, &fz}, {&rx, &ry, &rz}), 1e-5);
}

}  // namespace
}  // namespace mantafsi::vortex
