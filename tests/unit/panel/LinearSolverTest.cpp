#include <gtest/gtest.h>

#include "mantafsi/core/Error.hpp"
#include "mantafsi/panel/LinearSolver.hpp"

namespace mantafsi::panel {
namespace {

Eigen::MatrixXd testMatrix(int n, double perturbation) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Random(n, n) * 0.1;
    A.diagonal().array() += 1.0;
    if (perturbation != 0.0) {
        srand(7);
        A += perturbation * Eigen::MatrixXd::Random(n, n);
    }
    return A;
}

TEST(LinearSolver, LuSolveReproducesTheRightHandSide) {
    srand(1);
    const Eigen::MatrixXd A = testMatrix(60, 0.0);
    const Eigen::VectorXd x = Eigen::VectorXd::Random(60);
    Eigen::VectorXd b = A * x;
    LuFactorization lu;
    lu.factor(A);
    lu.solveInPlace(b);
    // Well-conditioned 60 × 60 system: error at round-off level.
    constexpr double kRoundOff = 1e-12;
    EXPECT_LT((b - x).norm(), kRoundOff);
}

TEST(LinearSolver, SingularMatrixThrowsNumericalError) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Identity(4, 4);
    A(2, 2) = 0.0;
    LuFactorization lu;
    EXPECT_THROW(lu.factor(A), NumericalError);
}

TEST(LinearSolver, GmresWithOldLuPreconditionerMatchesDirectSolve) {
    srand(3);
    const int n = 200;
    const Eigen::MatrixXd A0 = testMatrix(n, 0.0);
    srand(3);
    const Eigen::MatrixXd A1 = testMatrix(n, 1e-3);  // the "deformed" matrix
    LuFactorization old;
    old.factor(A0);
    const Eigen::VectorXd b = Eigen::VectorXd::Random(n);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    const GmresReport rep =
        gmres([&](const Eigen::VectorXd& v, Eigen::VectorXd& o) { o = A1 * v; },
              [&](Eigen::VectorXd& v) { old.solveInPlace(v); }, b, x, 1e-12, 100, 30);
    LuFactorization fresh;
    fresh.factor(A1);
    Eigen::VectorXd xd = b;
    fresh.solveInPlace(xd);
    EXPECT_TRUE(rep.converged);
    // A small perturbation of a preconditioned identity converges in a handful of iterations.
    constexpr int kMaxExpectedIterations = 10;
    EXPECT_LE(rep.iterations, kMaxExpectedIterations);
    // GMRES tolerance 1e-12 × condition number (≈ 3) bounds the solution error.
    constexpr double kSolutionTolerance = 1e-10;
    EXPECT_LT((x - xd).norm() / xd.norm(), kSolutionTolerance);
}

}  // namespace
}  // namespace mantafsi::panel
