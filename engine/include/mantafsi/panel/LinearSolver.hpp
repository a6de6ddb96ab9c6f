#pragma once

#include <Eigen/Dense>
#include <functional>
#include <vector>

#include "mantafsi/core/Real.hpp"

/// Dense linear algebra of the panel method: LAPACK LU (OpenBLAS) and right-preconditioned
/// restarted GMRES that reuses an older LU as preconditioner.
namespace mantafsi::panel {

/// LU factorisation P A = L U of a square dense matrix through LAPACK dgetrf/dgetrs.
/// Owns a copy of the factors; independent of the matrix it was built from.
class LuFactorization {
  public:
    /// Factors `A` (copied). Throws NumericalError(LinearSolveFailed) when A is singular.
    void factor(const Eigen::MatrixXd& A);
    /// True once factor() succeeded.
    bool valid() const { return n_ > 0; }
    /// Order of the factored matrix.
    int size() const { return n_; }
    /// Overwrites `b` with A⁻¹ b.
    void solveInPlace(Eigen::VectorXd& b) const;

  private:
    Eigen::MatrixXd lu_;
    std::vector<int> pivots_;
    int n_ = 0;
};

/// Outcome of an iterative solve.
struct GmresReport {
    int iterations = 0;         ///< Inner (Krylov) iterations over all restarts.
    Real relativeResidual = 0;  ///< ‖b − A x‖ / ‖b‖ at exit.
    bool converged = false;     ///< relativeResidual ≤ tolerance within maxIterations.
};

/// Restarted GMRES(restart) on A x = b with right preconditioner M⁻¹ (x = M⁻¹ y), starting
/// from the given x. `applyA(v, out)` computes out = A v; `applyMinv(v)` overwrites v with M⁻¹ v.
GmresReport gmres(const std::function<void(const Eigen::VectorXd&, Eigen::VectorXd&)>& applyA,
                  const std::function<void(Eigen::VectorXd&)>& applyMinv,
                  const Eigen::VectorXd& b,
                  Eigen::VectorXd& x,
                  Real tolerance,
                  int maxIterations,
                  int restart);

}  // namespace mantafsi::panel
