#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "mantafsi/core/Error.hpp"
#include "mantafsi/vortex/VortexSolver.hpp"

namespace mantafsi::vortex {
namespace {

TEST(VortexSolver, ExternalFreeStreamTranslatesAnIsolatedParticleExactly) {
    VortexSolver s;
    s.addParticle({0.1, 0.2, 0.3}, {0.0, 0.0, 1e-3}, 0.05);
    const ExternalVelocity freeStream = [](Real, const PointsView& p, FieldSamples& out) {
        for (std::size_t i = 0; i < p.count; ++i) {
            out.velocity[0][i] = 1.5;
            out.velocity[2][i] = -0.5;
        }
    };
    for (int k = 0; k < 10; ++k) {
        s.step(0.01 * k, 0.01, freeStream);
    }
    // RK3 integrates a constant velocity exactly up to rounding of ten steps.
    EXPECT_NEAR(s.particles().position(0).x, 0.1 + 0.15, 1e-14);
    EXPECT_NEAR(s.particles().position(0).z, 0.3 - 0.05, 1e-14);
    EXPECT_EQ(s.diagnostics().step, 10);
}

Real strainedStrengthError(StretchingScheme scheme, Real dt) {
    // Uniform strain u = (-x/2, -y/2, z): alpha_z grows as exp(t) under either scheme.
    VortexSolverOptions opt;
    opt.stretching = scheme;
    VortexSolver s(opt);
    s.addParticle({0, 0, 0}, {0, 0, 1e-3}, 0.05);
    const ExternalVelocity strain = [](Real, const PointsView& p, FieldSamples& out) {
        for (std::size_t i = 0; i < p.count; ++i) {
            out.gradient[0][i] = -0.5;
            out.gradient[4][i] = -0.5;
            out.gradient[8][i] = 1.0;
        }
    };
    const int steps = static_cast<int>(std::lround(1.0 / dt));
    for (int k = 0; k < steps; ++k) {
        s.step(k * dt, dt, strain);
    }
    return std::fabs(s.particles().strength(0).z / (1e-3 * std::exp(1.0)) - 1.0);
}

TEST(VortexSolver, ExternalGradientStretchingConvergesAtThirdOrder) {
    for (auto scheme : {StretchingScheme::Transposed, StretchingScheme::Classic}) {
        const Real coarse = strainedStrengthError(scheme, 0.02);
        const Real fine = strainedStrengthError(scheme, 0.01);
        // RK3 global error T dt^3/24 for alpha' = alpha: 3.3e-7 and 4.2e-8.
        EXPECT_LT(fine, 5e-8);
        const Real order = std::log2(coarse / fine);
        std::printf("stretching: errors %.3g, %.3g, observed order %.3f\n", coarse, fine, order);
        EXPECT_NEAR(order, 3.0, 0.1);
    }
}

TEST(VortexSolver, RemovalIsCountedAndTheCapThrows) {
    VortexSolverOptions opt;
    opt.removeOutsideBox = true;
    opt.boxMin = {-1, -1, -1};
    opt.boxMax = {1, 1, 1};
    opt.strengthFloor = 1e-8;
    opt.particleCap = 3;
    VortexSolver s(opt);
    s.addParticle({0, 0, 0}, {0, 0, 1e-3}, 0.1);
    s.addParticle({0.5, 0, 0}, {0, 0, 1e-10}, 0.1);
    s.addParticle({2.0, 0, 0}, {0, 0, 1e-3}, 0.1);
    try {
        s.addParticle({0, 0, 0.5}, {0, 0, 1e-3}, 0.1);
        FAIL() << "cap not enforced";
    } catch (const NumericalError& e) {
        EXPECT_EQ(e.kind(), FailureKind::ParticleCapExceeded);
    }
    s.step(0.0, 1e-3);
    const auto d = s.diagnostics();
    EXPECT_EQ(d.count, 1u);
    EXPECT_EQ(d.removedOutsideBoxLastStep, 1u);
    EXPECT_EQ(d.removedWeakLastStep, 1u);
    EXPECT_EQ(d.removedOutsideBoxTotal, 1u);
}

TEST(VortexSolver, AParticleFasterThanTheSpeedLimitFailsTheStepWithWakeDiverged) {
    // A particle carried at 3 m/s by the external flow: the step passes under a 3.1 m/s limit
    // and with none, and fails with wake-diverged under 2.9 m/s.
    const ExternalVelocity stream = [](Real, const PointsView& p, FieldSamples& out) {
        for (std::size_t i = 0; i < p.count; ++i)
            out.velocity[1][i] = 3.0;
    };
    for (const Real limit : {0.0, 3.1, 2.9}) {
        VortexSolverOptions opt;
        opt.speedLimit = limit;
        VortexSolver s(opt);
        s.addParticle({0, 0, 0}, {0, 0, 1e-3}, 0.05);
        s.addParticle({1, 0, 0}, {0, 0, 1e-3}, 0.05);
        if (limit != 2.9) {
            EXPECT_NO_THROW(s.step(0.0, 0.01, stream)) << "limit " << limit;
            continue;
        }
        try {
            s.step(0.0, 0.01, stream);
            FAIL() << "a particle at 3 m/s passed a 2.9 m/s limit";
        } catch (const NumericalError& e) {
            EXPECT_EQ(e.kind(), FailureKind::WakeDiverged);
            EXPECT_NE(std::string(e.what()).find("limit 2.9 m/s"), std::string::npos) << e.what();
        }
    }
    // setSpeedLimit takes effect from the next step.
    VortexSolver s;
    s.addParticle({0, 0, 0}, {0, 0, 1e-3}, 0.05);
    EXPECT_NO_THROW(s.step(0.0, 0.01, stream));
    s.setSpeedLimit(1.0);
    EXPECT_THROW(s.step(0.01, 0.01, stream), NumericalError);
}

TEST(VortexSolver, TransposedStretchingConservesTotalVorticityToRoundOff) {
    VortexSolver s;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<Real> u(-1.0, 1.0);
    for (int i = 0; i < 400; ++i) {
        s.addParticle({u(rng), u(rng), u(rng)}, {u(rng) * 1e-2, u(rng) * 1e-2, u(rng) * 1e-2},
                      0.15);
    }
    const Vec3 w0 = s.diagnostics().totalVorticity;
    for (int k = 0; k < 5; ++k) {
        s.step(k * 0.01, 0.01);
    }
    const Vec3 w1 = s.diagnostics().totalVorticity;
    // Pairwise antisymmetric exchange: only rounding of 400^2 terms of size ~1e-2 |alpha|.
    constexpr Real kRoundOff = 1e-15;
    EXPECT_NEAR(w1.x, w0.x, kRoundOff);
    EXPECT_NEAR(w1.y, w0.y, kRoundOff);
    EXPECT_NEAR(w1.z, w0.z, kRoundOff);
}

TEST(VortexSolver, SampledFastSummationErrorIsReported) {
    VortexSolverOptions opt;
    opt.fast.directBelowPairs = 0.0;
    opt.fast.errorSampleCount = 200;
    VortexSolver s(opt);
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<Real> u(-1.0, 1.0);
    for (int i = 0; i < 3000; ++i) {
        s.addParticle({u(rng), u(rng), u(rng)}, {u(rng) * 1e-3, u(rng) * 1e-3, u(rng) * 1e-3},
                      0.02);
    }
    s.step(0.0, 1e-3);
    const auto d = s.diagnostics();
    EXPECT_TRUE(d.usedFastSummation);
    EXPECT_GE(d.sampledVelocityError, 0.0);
    EXPECT_LT(d.sampledVelocityError, 1e-4);
    EXPECT_LT(d.sampledGradientError, 1e-4);
}

}  // namespace
}  // namespace mantafsi::vortex
