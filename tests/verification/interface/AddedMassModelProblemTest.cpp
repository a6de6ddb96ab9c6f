// Partitioned Dirichlet–Neumann coupling of a structure with an added-mass fluid (the classical
// model of Causin, Gerbeau & Nobile 2005 and Küttler & Wall 2008): the fluid returns
// F(d) = -M_a a(d) + f(t), the structure M_s a + K x = F, both Newmark (beta = 1/4, gamma = 1/2).
// The interface map d -> d~ is affine with Jacobian J = -(M_s + beta dt^2 K)^{-1} M_a, so plain
// Gauss–Seidel contracts only when the spectral radius of J (about m_a/m_s) is below one.

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "mantafsi/core/Error.hpp"
#include "mantafsi/interface/FixedPointCoupling.hpp"

namespace mantafsi::coupling {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kBeta = 0.25;
constexpr double kGamma = 0.5;
constexpr double kDt = 1e-3;  // s

struct ModelProblem {
    MatrixXd ms, ma, k;
    VectorXd x, v, a;  // state at t_n
    double t = 0.0;

    ModelProblem(MatrixXd msIn, MatrixXd maIn, MatrixXd kIn)
        : ms(std::move(msIn)), ma(std::move(maIn)), k(std::move(kIn)) {
        const auto n = ms.rows();
        x = VectorXd::Constant(n, 0.01);  // m, initial deflection
        v = VectorXd::Zero(n);
        a = (ms + ma).ldlt().solve(force(0.0) - k * x);
    }
    VectorXd force(double time) const {
        VectorXd f(ms.rows());
        for (Eigen::Index i = 0; i < f.size(); ++i) {
            f(i) = std::sin(2.0 * std::numbers::pi * (1.0 + static_cast<double>(i)) * time);  // N
        }
        return f;
    }
    // Newmark acceleration at t_{n+1} implied by the displacement d.
    VectorXd accel(const VectorXd& d) const {
        return (d - x - kDt * v) / (kBeta * kDt * kDt) - (0.5 / kBeta - 1.0) * a;
    }
    // d~ = S(F(d)): fluid load from d, then the structural Newmark step.
    VectorXd partitioned(const VectorXd& d) const {
        const VectorXd load = -ma * accel(d) + force(t + kDt);
        const MatrixXd lhs = ms / (kBeta * kDt * kDt) + k;
        const VectorXd rhs =
            load + ms * ((x + kDt * v) / (kBeta * kDt * kDt) + (0.5 / kBeta - 1.0) * a);
        return lhs.ldlt().solve(rhs);
    }
    // The monolithic Newmark step of (M_s + M_a) a + K x = f (reference).
    VectorXd monolithic() const {
        const MatrixXd m = ms + ma;
        const MatrixXd lhs = m / (kBeta * kDt * kDt) + k;
        const VectorXd rhs =
            force(t + kDt) + m * ((x + kDt * v) / (kBeta * kDt * kDt) + (0.5 / kBeta - 1.0) * a);
        return lhs.ldlt().solve(rhs);
    }
    void accept(const VectorXd& d) {
        const VectorXd aNew = accel(d);
        v += kDt * ((1.0 - kGamma) * a + kGamma * aNew);
        a = aNew;
        x = d;
        t += kDt;
    }
    // Jacobian of the interface map.
    MatrixXd jacobian() const { return -(ms + kBeta * kDt * kDt * k).ldlt().solve(ma); }
};

std::vector<double> toStd(const VectorXd& v) { return {v.data(), v.data() + v.size()}; }
VectorXd toEigen(const std::vector<double>& v) {
    return Eigen::Map<const VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

ModelProblem oneDof(double ratio) {
    const double ms = 1.0;                      // kg
    const double k = ms * std::pow(2.0 * std::numbers::pi, 2);  // N/m: 1 Hz in vacuo
    return {MatrixXd::Constant(1, 1, ms), MatrixXd::Constant(1, 1, ratio * ms),
            MatrixXd::Constant(1, 1, k)};
}

// 2-DOF: a coupled structure and a full added-mass matrix; ratio = largest eigenvalue of
// M_s^{-1} M_a.
ModelProblem twoDof(double ratio) {
    MatrixXd ms(2, 2), ma(2, 2), k(2, 2);
    ms << 1.0, 0.0, 0.0, 0.5;
    ma << 1.0, 0.4, 0.4, 0.3;
    k << 60.0, -20.0, -20.0, 40.0;
    const double lmax =
        Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd>(ma, ms).eigenvalues().maxCoeff();
    return {ms, ma * (ratio / lmax), k};
}

struct RunStats {
    int maxIterations = 0;
    double meanIterations = 0.0;
    double maxDeviation = 0.0;  // |partitioned - monolithic| / max |x|
    bool allConverged = true;
};

// Runs `steps` coupled steps and compares every step with the monolithic step from the same state.
RunStats run(ModelProblem p, const CouplingSettings& cfg, int steps) {
    FixedPointCoupling coupling(static_cast<int>(p.x.size()), cfg, toStd(p.x));
    RunStats s;
    double scale = 0.0, total = 0.0;
    for (int n = 0; n < steps; ++n) {
        std::vector<double> d = coupling.beginStep(n);
        for (;;) {
            const std::vector<double> dt = toStd(p.partitioned(toEigen(d)));
            d = coupling.iterate(d, dt);
            if (coupling.stepFinished()) {
                break;
            }
        }
        const CouplingStepRecord& rec = coupling.endStep();
        const VectorXd reference = p.monolithic();
        scale = std::max(scale, reference.cwiseAbs().maxCoeff());
        s.maxDeviation = std::max(s.maxDeviation, (toEigen(d) - reference).cwiseAbs().maxCoeff());
        s.maxIterations = std::max(s.maxIterations, rec.iterations);
        s.allConverged = s.allConverged && rec.converged;
        total += rec.iterations;
        p.accept(toEigen(d));
    }
    s.meanIterations = total / steps;
    s.maxDeviation /= scale;
    return s;
}

CouplingSettings scheme(CouplingScheme type) {
    CouplingSettings cfg;
    cfg.scheme = type;
    cfg.omega0 = 0.1;
    cfg.absoluteTolerance = 0.0;
    cfg.relativeTolerance = 1e-10;
    cfg.maxIterations = 100;
    cfg.policy = NonConvergencePolicy::Fail;
    return cfg;
}

// Deviation from the monolithic solution allowed when every step is converged to 1e-10 relative:
// the error per step is of that order and is not amplified by the (stable) Newmark scheme.
constexpr double kMonolithicTol = 1e-8;

TEST(AddedMassModelProblem, PlainGaussSeidelDivergesAboveUnitMassRatio) {
    for (const bool two : {false, true}) {
        for (const double ratio : {1.2, 2.0, 10.0, 100.0}) {
            CouplingSettings cfg = scheme(CouplingScheme::ConstantRelaxation);
            cfg.omega0 = 1.0;
            cfg.maxIterations = 1000;
            cfg.divergenceRatio = 1e6;
            const ModelProblem p = two ? twoDof(ratio) : oneDof(ratio);
            try {
                run(p, cfg, 5);
                ADD_FAILURE() << "Gauss–Seidel converged at m_a/m_s = " << ratio;
            } catch (const NumericalError& e) {
                EXPECT_EQ(e.kind(), FailureKind::CouplingDiverged) << e.what();
                EXPECT_EQ(e.step(), 0);
            }
        }
        // Below one it converges (slowly near one), to the monolithic solution.
        CouplingSettings cfg = scheme(CouplingScheme::ConstantRelaxation);
        cfg.omega0 = 1.0;
        cfg.maxIterations = 500;
        const RunStats s = run(two ? twoDof(0.5) : oneDof(0.5), cfg, 50);
        EXPECT_TRUE(s.allConverged);
        EXPECT_LT(s.maxDeviation, kMonolithicTol);
    }
}

TEST(AddedMassModelProblem, AitkenConvergesForMassRatiosFromTenthToHundred) {
    for (const bool two : {false, true}) {
        for (const double ratio : {0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 30.0, 100.0}) {
            const RunStats s =
                run(two ? twoDof(ratio) : oneDof(ratio), scheme(CouplingScheme::Aitken), 300);
            std::printf("[ Aitken  ] %s m_a/m_s = %6.1f: iterations mean %.2f max %d, "
                        "deviation from monolithic %.2e\n",
                        two ? "2-DOF" : "1-DOF", ratio, s.meanIterations, s.maxIterations,
                        s.maxDeviation);
            EXPECT_TRUE(s.allConverged);
            EXPECT_LT(s.maxDeviation, kMonolithicTol) << "ratio " << ratio;
            if (!two) {
                EXPECT_LE(s.maxIterations, 3);  // affine 1-DOF map: exact after the secant step
            }
        }
    }
}

TEST(AddedMassModelProblem, AitkenSecondFactorIsOneOverOneMinusSlope) {
    for (const double ratio : {0.1, 1.0, 10.0, 100.0}) {
        ModelProblem p = oneDof(ratio);
        const double lambda = p.jacobian()(0, 0);
        CouplingSettings cfg = scheme(CouplingScheme::Aitken);
        cfg.relativeTolerance = 1e-12;
        // Start the coupling from d^0 = 0 (the structure is at 0.01 m), so the residuals are as
        // large as d and forming r = d~ - d loses nothing to cancellation.
        FixedPointCoupling c(1, cfg);
        std::vector<double> d = c.beginStep(0);
        for (;;) {
            d = c.iterate(d, toStd(p.partitioned(toEigen(d))));
            if (c.stepFinished()) {
                break;
            }
        }
        const CouplingStepRecord& rec = c.endStep();
        ASSERT_EQ(rec.omegas.size(), 2u) << "ratio " << ratio;
        EXPECT_EQ(rec.omegas[0], 0.1);
        const double expected = 1.0 / (1.0 - lambda);
        // Round-off of the secant on O(1) residual differences: a few ulps of omega.
        EXPECT_NEAR(rec.omegas[1], expected, 1e-13 * std::abs(expected)) << "ratio " << ratio;
        EXPECT_EQ(rec.iterations, 3);  // d^2 is the fixed point: converged in the next iteration
        std::printf("[ Aitken  ] m_a/m_s = %6.1f: lambda = %.10f, omega_1 = %.15f, "
                    "1/(1-lambda) = %.15f, residuals %.2e %.2e %.2e m\n",
                    ratio, lambda, rec.omegas[1], expected, rec.residualNorms[0],
                    rec.residualNorms[1], rec.residualNorms[2]);
    }
}

TEST(AddedMassModelProblem, IqnIlsSolvesLinearMapsInAtMostNPlusTwoEvaluations) {
    std::mt19937 gen(42);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (const int n : {1, 2, 5, 10}) {
        // d -> A d + b with A = -(I + G)^{-1} (ratio * C C^T): an added-mass-like Jacobian with
        // spectral radius well above one.
        MatrixXd g(n, n), cm(n, n);
        VectorXd b(n);
        for (int i = 0; i < n; ++i) {
            b(i) = normal(gen);
            for (int j = 0; j < n; ++j) {
                g(i, j) = 0.1 * normal(gen);
                cm(i, j) = normal(gen);
            }
        }
        const MatrixXd a = -(MatrixXd::Identity(n, n) + g).lu().solve(
            20.0 * cm * cm.transpose() / n + MatrixXd::Identity(n, n));
        CouplingSettings cfg = scheme(CouplingScheme::IqnIls);
        cfg.reuseSteps = 0;
        FixedPointCoupling c(n, cfg);
        std::vector<double> d = c.beginStep(0);
        for (;;) {
            d = c.iterate(d, toStd(a * toEigen(d) + b));
            if (c.stepFinished()) {
                break;
            }
        }
        const CouplingStepRecord& rec = c.endStep();
        const VectorXd exact = (MatrixXd::Identity(n, n) - a).lu().solve(b);
        std::printf("[ IQN-ILS ] n = %2d: %d evaluations, spectral radius %.1f, error %.2e\n", n,
                    rec.iterations, a.eigenvalues().cwiseAbs().maxCoeff(),
                    (toEigen(d) - exact).norm() / exact.norm());
        EXPECT_TRUE(rec.converged);
        EXPECT_LE(rec.iterations, n + 2) << "n = " << n;
        EXPECT_LT((toEigen(d) - exact).norm(), 1e-8 * exact.norm());
    }
}

TEST(AddedMassModelProblem, IqnImvjCarriesTheJacobianOfALinearMapToLaterSteps) {
    // The same kind of map, d -> A d + b_n, with b_n changing from step to step: the first step
    // learns A's inverse-Jacobian on the span of its columns (at most n + 2 evaluations, as
    // IQN-ILS), and a later step whose first residual lies in that span converges at its second
    // evaluation. IQN-ILS without reuse starts again from nothing in every step.
    std::mt19937 gen(7);
    std::normal_distribution<double> normal(0.0, 1.0);
    const int n = 10;
    MatrixXd g(n, n), cm(n, n);
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
            g(i, j) = 0.1 * normal(gen);
            cm(i, j) = normal(gen);
        }
    }
    const MatrixXd a = -(MatrixXd::Identity(n, n) + g).lu().solve(20.0 * cm * cm.transpose() / n + MatrixXd::Identity(n, n));
    int ilsLater = 0, imvjLater = 0, imvjFirst = 0;
    for (const CouplingScheme which : {CouplingScheme::IqnIls, CouplingScheme::IqnImvj}) {
        CouplingSettings cfg = scheme(which);
        cfg.reuseSteps = 0;
        FixedPointCoupling c(n, cfg);
        for (int step = 0; step < 6; ++step) {
            VectorXd b(n);
            for (int i = 0; i < n; ++i) b(i) = normal(gen);
            std::vector<double> d = c.beginStep(step);
            for (;;) {
                d = c.iterate(d, toStd(a * toEigen(d) + b));
                if (c.stepFinished()) break;
            }
            const CouplingStepRecord& rec = c.endStep();
            const VectorXd exact = (MatrixXd::Identity(n, n) - a).lu().solve(b);
            EXPECT_TRUE(rec.converged);
            EXPECT_LT((toEigen(d) - exact).norm(), 1e-6 * exact.norm());
            if (step == 0 && which == CouplingScheme::IqnImvj) imvjFirst = rec.iterations;
            if (step > 0) (which == CouplingScheme::IqnIls ? ilsLater : imvjLater) = std::max(which == CouplingScheme::IqnIls ? ilsLater : imvjLater, rec.iterations);
        }
    }
    std::printf("[ IQN-IMVJ ] n = %d: first step %d evaluations; later steps at most %d (IQN-ILS: %d)\n", n, imvjFirst,
                imvjLater, ilsLater);
    EXPECT_LE(imvjFirst, n + 2);
    EXPECT_LE(imvjLater, 2);
    EXPECT_GT(ilsLater, 2);
}

TEST(AddedMassModelProblem, IqnIlsOnTheTwoDofProblemReusesPastStepsWithTheQrFilter) {
    for (const double ratio : {0.1, 1.0, 10.0, 100.0}) {
        CouplingSettings noReuse = scheme(CouplingScheme::IqnIls);
        noReuse.reuseSteps = 0;
        const RunStats plain = run(twoDof(ratio), noReuse, 300);
        EXPECT_TRUE(plain.allConverged);
        EXPECT_LE(plain.maxIterations, 4);  // n + 2 with n = 2
        EXPECT_LT(plain.maxDeviation, kMonolithicTol);

        // Reuse of 5 steps: 10+ columns for a 2-vector, so the QR filter must drop all but two.
        CouplingSettings reuse = scheme(CouplingScheme::IqnIls);
        reuse.reuseSteps = 5;
        ModelProblem p = twoDof(ratio);
        FixedPointCoupling c(2, reuse, toStd(p.x));
        int maxLater = 0, filtered = 0;
        for (int n = 0; n < 300; ++n) {
            std::vector<double> d = c.beginStep(n);
            for (;;) {
                d = c.iterate(d, toStd(p.partitioned(toEigen(d))));
                if (c.stepFinished()) {
                    break;
                }
            }
            const CouplingStepRecord& rec = c.endStep();
            EXPECT_TRUE(rec.converged);
            if (n > 0) {
                maxLater = std::max(maxLater, rec.iterations);
            }
            filtered = std::max(filtered, rec.filteredColumns);
            p.accept(toEigen(d));
        }
        std::printf("[ IQN-ILS ] 2-DOF m_a/m_s = %6.1f: no reuse mean %.2f max %d; reuse 5 "
                    "steps: max %d after step 0, up to %d columns filtered\n",
                    ratio, plain.meanIterations, plain.maxIterations, maxLater, filtered);
        // The interface Jacobian is the same every step: reused columns give it exactly.
        EXPECT_LE(maxLater, 2);
        EXPECT_GT(filtered, 0);
    }
}

}  // namespace
}  // namespace mantafsi::coupling
