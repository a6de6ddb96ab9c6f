#include "mantafsi/interface/FixedPointCoupling.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "mantafsi/core/Error.hpp"

namespace mantafsi::coupling {
namespace {

using Map = std::function<std::vector<double>(const std::vector<double>&)>;

// Runs one step with the fixed-point map S and returns the record.
CouplingStepRecord runStep(FixedPointCoupling& c, long step, const Map& s,
                           std::vector<double>* accepted = nullptr) {
    std::vector<double> d = c.beginStep(step);
    for (;;) {
        const std::vector<double> dt = s(d);
        d = c.iterate(d, dt);
        if (c.stepFinished()) {
            break;
        }
    }
    if (accepted) {
        *accepted = d;
    }
    return c.endStep();
}

// Affine scalar map d -> lambda d + b (slope lambda).
Map affine(double lambda, double b) {
    return [=](const std::vector<double>& d) { return std::vector<double>{lambda * d[0] + b}; };
}

TEST(FixedPointCoupling, PredictorsExtrapolateConstantLinearAndQuadratic) {
    for (const Predictor p : {Predictor::Constant, Predictor::Linear, Predictor::Quadratic}) {
        CouplingSettings cfg;
        cfg.scheme = CouplingScheme::Explicit;
        cfg.predictor = p;
        FixedPointCoupling c(1, cfg, {0.0});
        // The structure returns d_n = n^2 whatever it is given; d_0 = 0 is the initial value,
        // so step n has n stored values.
        for (long n = 1; n <= 5; ++n) {
            const std::vector<double> d0 = c.beginStep(n);
            auto sq = [](long k) { return static_cast<double>(k * k); };
            double expected = sq(n - 1);
            if (p == Predictor::Linear && n >= 2) {
                expected = 2.0 * sq(n - 1) - sq(n - 2);
            }
            if (p == Predictor::Quadratic) {
                expected = n >= 3 ? 3.0 * sq(n - 1) - 3.0 * sq(n - 2) + sq(n - 3)
                                  : (n >= 2 ? 2.0 * sq(n - 1) - sq(n - 2) : sq(n - 1));
            }
            EXPECT_DOUBLE_EQ(d0[0], expected) << "predictor " << static_cast<int>(p) << " step " << n;
            if (p == Predictor::Quadratic && n >= 3) {
                EXPECT_DOUBLE_EQ(d0[0], sq(n));  // exact for a quadratic history
            }
            c.iterate(d0, std::vector<double>{static_cast<double>(n * n)});
            EXPECT_TRUE(c.stepFinished());
            c.endStep();
        }
    }
}

TEST(FixedPointCoupling, ExplicitSchemeMakesOnePass) {
    CouplingSettings cfg;
    cfg.scheme = CouplingScheme::Explicit;
    FixedPointCoupling c(1, cfg);
    const auto rec = runStep(c, 0, affine(-0.5, 1.0));
    EXPECT_EQ(rec.iterations, 1);
    EXPECT_FALSE(rec.converged);
}

TEST(FixedPointCoupling, ConstantRelaxationAppliesOmega) {
    CouplingSettings cfg;
    cfg.scheme = CouplingScheme::ConstantRelaxation;
    cfg.omega0 = 0.25;
    FixedPointCoupling c(1, cfg);
    std::vector<double> d = c.beginStep(0);
    const auto next = c.iterate(d, std::vector<double>{2.0});
    EXPECT_DOUBLE_EQ(next[0], 0.5);
    EXPECT_FALSE(c.stepFinished());
}

TEST(FixedPointCoupling, AitkenStartsEachStepWithOmega0) {
    CouplingSettings cfg;
    cfg.omega0 = 0.1;
    cfg.predictor = Predictor::Constant;
    FixedPointCoupling c(1, cfg);
    for (long n = 0; n < 3; ++n) {
        const auto rec = runStep(c, n, affine(-0.6, 1.0 + static_cast<double>(n)));
        ASSERT_GE(rec.omegas.size(), 2u);
        EXPECT_EQ(rec.omegas.front(), 0.1) << "step " << n;
        EXPECT_TRUE(rec.converged);
    }
}

TEST(FixedPointCoupling, AitkenCanStartFromThePreviousStepsOmegaCapped) {
    CouplingSettings cfg;
    cfg.omega0 = 0.1;
    cfg.omegaMax = 0.5;
    cfg.aitkenStart = AitkenStart::PreviousStepCapped;
    cfg.predictor = Predictor::Constant;
    FixedPointCoupling c(1, cfg);
    // Slope -0.25: the Aitken factor 1/(1 - lambda) = 0.8 exceeds omegaMax and is capped.
    const auto first = runStep(c, 0, affine(-0.25, 1.0));
    ASSERT_GE(first.omegas.size(), 2u);
    EXPECT_EQ(first.omegas.front(), 0.1);
    EXPECT_DOUBLE_EQ(first.omegas[1], 0.5);
    const auto second = runStep(c, 1, affine(-0.25, 2.0));
    ASSERT_FALSE(second.omegas.empty());
    EXPECT_DOUBLE_EQ(second.omegas.front(), first.omegas.back());

    // Slope 0.5: factor 2 is capped at omegaMax = 1.5, and the next step starts at the cap.
    cfg.omegaMax = 1.5;
    FixedPointCoupling c2(1, cfg);
    const auto a = runStep(c2, 0, affine(0.5, 1.0));
    ASSERT_GE(a.omegas.size(), 2u);
    EXPECT_DOUBLE_EQ(a.omegas[1], 1.5);
    const auto b = runStep(c2, 1, affine(0.5, 3.0));
    ASSERT_FALSE(b.omegas.empty());
    EXPECT_LE(std::abs(b.omegas.front()), 1.5);
    EXPECT_DOUBLE_EQ(b.omegas.front(), a.omegas.back());
}

TEST(FixedPointCoupling, ConvergesOnAbsoluteOrRelativeResidual) {
    CouplingSettings cfg;
    cfg.scheme = CouplingScheme::ConstantRelaxation;
    cfg.omega0 = 1.0;
    cfg.absoluteTolerance = 0.0;
    cfg.relativeTolerance = 1e-3;
    FixedPointCoupling c(2, cfg);
    c.beginStep(0);
    // rms(r) = 1e-3 / sqrt(2) m against rms(d~) of about 100 m: relative 7e-6 < 1e-3.
    c.iterate(std::vector<double>{100.0, 100.0}, std::vector<double>{100.001, 100.0});
    EXPECT_TRUE(c.converged());
    const double rmsDTilde = std::sqrt(0.5 * (100.001 * 100.001 + 100.0 * 100.0));
    EXPECT_NEAR(c.record().relativeResidualNorms[0], std::sqrt(0.5) * 1e-3 / rmsDTilde, 1e-15);
    c.endStep();

    cfg.absoluteTolerance = 1e-6;
    cfg.relativeTolerance = 0.0;
    FixedPointCoupling a(1, cfg);
    a.beginStep(0);
    a.iterate(std::vector<double>{0.0}, std::vector<double>{5e-7});
    EXPECT_TRUE(a.converged());
}

// Constant relaxation by omega, at most maxIterations per step, accepting at the cap.
CouplingSettings cappedRelaxation(double omega, int maxIterations) {
    CouplingSettings cfg;
    cfg.scheme = CouplingScheme::ConstantRelaxation;
    cfg.omega0 = omega;
    cfg.maxIterations = maxIterations;
    cfg.policy = NonConvergencePolicy::Warn;
    return cfg;
}

TEST(FixedPointCoupling, NonConvergencePolicyWarnsOrFails) {
    CouplingSettings cfg = cappedRelaxation(0.01, 5);
    FixedPointCoupling warn(1, cfg);
    const auto rec = runStep(warn, 3, affine(0.0, 1.0));
    EXPECT_EQ(rec.iterations, 5);
    EXPECT_FALSE(rec.converged);
    EXPECT_FALSE(rec.warning.empty());

    cfg.policy = NonConvergencePolicy::Fail;
    FixedPointCoupling fail(1, cfg);
    try {
        runStep(fail, 7, affine(0.0, 1.0));
        FAIL() << "expected NumericalError";
    } catch (const NumericalError& e) {
        EXPECT_EQ(e.kind(), FailureKind::CouplingDiverged);
        EXPECT_EQ(e.step(), 7);
        EXPECT_EQ(e.iteration(), 4);
    }
}

TEST(FixedPointCoupling, CappedStepAcceptsItsBestIterate) {
    // Constant relaxation with omega 1.5 on d -> -0.5 d + 1 (fixed point 2/3): the iteration
    // factor 1 + 1.5 (-1.5) = -1.25 makes every residual larger than the one before, so the best
    // iterate is the predictor d^0 = 0 with residual 1.
    FixedPointCoupling c(1, cappedRelaxation(1.5, 6));
    const Map s = affine(-0.5, 1.0);
    std::vector<double> d = c.beginStep(1);
    for (;;) {
        d = c.iterate(d, s(d));
        if (c.stepFinished()) break;
    }
    ASSERT_TRUE(c.needsReevaluation());
    EXPECT_EQ(c.record().bestIteration, 0);
    const std::vector<double> best = c.bestIterate();
    ASSERT_EQ(best.size(), 1u);
    EXPECT_EQ(best[0], 0.0);
    c.acceptReevaluation(s(best));
    EXPECT_FALSE(c.needsReevaluation());
    const CouplingStepRecord rec = c.endStep();
    EXPECT_EQ(rec.iterations, 7);
    EXPECT_DOUBLE_EQ(rec.residualNorms.back(), 1.0);
    EXPECT_NE(rec.warning.find("accepting iteration 1"), std::string::npos) << rec.warning;
    // The accepted d~ = S(0) = 1 seeds the next step's linear predictor: 2 * 1 - 0.
    EXPECT_DOUBLE_EQ(c.beginStep(2)[0], 2.0);

    // A capped step whose last iterate is its best needs no re-evaluation.
    FixedPointCoupling monotone(1, cappedRelaxation(0.01, 6));
    runStep(monotone, 1, affine(0.0, 1.0));
    EXPECT_FALSE(monotone.needsReevaluation());
    EXPECT_EQ(monotone.record().bestIteration, 5);
}

TEST(FixedPointCoupling, DivergenceAndNonFiniteValuesThrow) {
    CouplingSettings cfg;
    cfg.scheme = CouplingScheme::ConstantRelaxation;
    cfg.omega0 = 1.0;
    cfg.maxIterations = 200;
    cfg.divergenceRatio = 1e6;
    FixedPointCoupling c(1, cfg);
    try {
        runStep(c, 2, affine(-3.0, 1.0));  // plain Gauss–Seidel with |slope| > 1
        FAIL() << "expected NumericalError";
    } catch (const NumericalError& e) {
        EXPECT_EQ(e.kind(), FailureKind::CouplingDiverged);
        EXPECT_EQ(e.step(), 2);
        EXPECT_GT(e.iteration(), 5);
    }
    FixedPointCoupling n(1, cfg);
    n.beginStep(0);
    try {
        n.iterate(std::vector<double>{0.0}, std::vector<double>{NAN});
        FAIL() << "expected NumericalError";
    } catch (const NumericalError& e) {
        EXPECT_EQ(e.kind(), FailureKind::NonFinite);
    }
}

TEST(FixedPointCoupling, IqnIlsStartsWithOmega0ThenTakesQuasiNewtonSteps) {
    CouplingSettings cfg;
    cfg.scheme = CouplingScheme::IqnIls;
    cfg.omega0 = 0.1;
    FixedPointCoupling c(1, cfg);
    const auto rec = runStep(c, 0, affine(-2.0, 1.0));
    ASSERT_GE(rec.omegas.size(), 1u);
    EXPECT_EQ(rec.omegas[0], 0.1);
    // A scalar affine map is solved by the first secant step: 3 evaluations.
    EXPECT_EQ(rec.iterations, 3);
    EXPECT_TRUE(rec.converged);
}

TEST(FixedPointCoupling, IqnImvjRelaxesOnlyUntilItHasAJacobianThenStartsStepsWithIt) {
    CouplingSettings cfg;
    cfg.scheme = CouplingScheme::IqnImvj;
    cfg.omega0 = 0.1;
    FixedPointCoupling c(1, cfg);
    const auto first = runStep(c, 0, affine(-2.0, 1.0));
    ASSERT_GE(first.omegas.size(), 1u);
    EXPECT_EQ(first.omegas[0], 0.1);
    EXPECT_EQ(first.iterations, 3);  // as IQN-ILS: one relaxed step, then the secant
    EXPECT_TRUE(first.converged);
    // The next step of the same slope: the carried Jacobian is exact, no relaxation is needed.
    const auto second = runStep(c, 1, affine(-2.0, 3.0));
    ASSERT_GE(second.omegas.size(), 1u);
    EXPECT_EQ(second.omegas[0], 0.0);
    EXPECT_EQ(second.iterations, 2);
    EXPECT_TRUE(second.converged);
}

TEST(FixedPointCoupling, AitkenAndIqnIlsSolveANonlinearMapIqnIlsInFewerEvaluations) {
    // d~_i = -c_i d_i + 0.5 sin(d_{i+1}) + 1 + 0.2 d_i^2 / (1 + d_i^2), slopes c_i from 0.5 to 8:
    // divergent without relaxation, and no single omega suits every component.
    const int n = 6;
    auto s = [](const std::vector<double>& d) {
        std::vector<double> out(d.size());
        for (std::size_t i = 0; i < d.size(); ++i) {
            const double next = d[(i + 1) % d.size()];
            constexpr double c[] = {0.5, 1.0, 2.0, 4.0, 8.0, 3.0};
            out[i] = -c[i] * d[i] + 0.5 * std::sin(next) + 1.0 + 0.2 * d[i] * d[i] / (1.0 + d[i] * d[i]);
        }
        return out;
    };
    int evaluations[2] = {0, 0};
    for (int which = 0; which < 2; ++which) {
        CouplingSettings cfg;
        cfg.scheme = which == 0 ? CouplingScheme::Aitken : CouplingScheme::IqnIls;
        cfg.absoluteTolerance = 1e-12;
        cfg.relativeTolerance = 0.0;
        cfg.maxIterations = 100;
        cfg.policy = NonConvergencePolicy::Fail;
        FixedPointCoupling c(n, cfg);
        std::vector<double> d;
        const auto rec = runStep(c, 0, s, &d);
        EXPECT_TRUE(rec.converged);
        const auto check = s(d);
        for (int i = 0; i < n; ++i) {
            EXPECT_NEAR(check[static_cast<std::size_t>(i)], d[static_cast<std::size_t>(i)], 1e-10);
        }
        evaluations[which] = rec.iterations;
    }
    std::printf("[ nonlinear ] Aitken %d evaluations, IQN-ILS %d\n", evaluations[0], evaluations[1]);
    EXPECT_LT(evaluations[1], evaluations[0]);
}

}  // namespace
}  // namespace mantafsi::coupling
