#include "mantafsi/panel/LinearSolver.hpp"

#include <cmath>
#include <string>

#include "mantafsi/core/Error.hpp"

extern "C" {
void dgetrf_(const int* m, const int* n, double* a, const int* lda, int* ipiv, int* info);
void dgetrs_(const char* trans,
             const int* n,
             const int* nrhs,
             const double* a,
             const int* lda,
             const int* ipiv,
             double* b,
             const int* ldb,
             int* info);
}

namespace mantafsi::panel {

void LuFactorization::factor(const Eigen::MatrixXd& A) {
    MANTAFSI_ASSERT(A.rows() == A.cols(), "rows " << A.rows() << " cols " << A.cols());
    lu_ = A;
    const int n = static_cast<int>(A.rows());
    pivots_.assign(static_cast<std::size_t>(n), 0);
    int info = 0;
    n_ = 0;
    dgetrf_(&n, &n, lu_.data(), &n, pivots_.data(), &info);
    if (info != 0) {
        throw NumericalError(
            FailureKind::LinearSolveFailed,
            "panel influence matrix LU failed (dgetrf info = " + std::to_string(info) +
                "): the panel mesh is probably degenerate or not closed");
    }
    n_ = n;
}

void LuFactorization::solveInPlace(Eigen::VectorXd& b) const {
    MANTAFSI_ASSERT(valid() && b.size() == n_, "n " << n_ << " b " << b.size());
    const char trans = 'N';
    const int nrhs = 1;
    int info = 0;
    dgetrs_(&trans, &n_, &nrhs, lu_.data(), &n_, pivots_.data(), b.data(), &n_, &info);
    MANTAFSI_ASSERT(info == 0, "dgetrs info " << info);
}

GmresReport gmres(const std::function<void(const Eigen::VectorXd&, Eigen::VectorXd&)>& applyA,
                  const std::function<void(Eigen::VectorXd&)>& applyMinv,
                  const Eigen::VectorXd& b,
                  Eigen::VectorXd& x,
                  Real tolerance,
                  int maxIterations,
                  int restart) {
    // Saad & Schultz (1986) GMRES with modified Gram–Schmidt and Givens rotations, right
    // preconditioned so the monitored residual is the true residual of A x = b.
    GmresReport report;
    const Eigen::Index n = b.size();
    const Real bnorm = b.norm();
    if (bnorm == 0.0) {
        x.setZero();
        report.converged = true;
        return report;
    }
    Eigen::VectorXd r(n), w(n), z(n);
    Eigen::MatrixXd V(n, restart + 1);
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(restart + 1, restart);
    Eigen::VectorXd cs(restart), sn(restart), g(restart + 1);
    while (true) {
        applyA(x, r);
        r = b - r;
        Real beta = r.norm();
        report.relativeResidual = beta / bnorm;
        if (report.relativeResidual <= tolerance) {
            report.converged = true;
            return report;
        }
        if (report.iterations >= maxIterations) {
            return report;
        }
        V.col(0) = r / beta;
        g.setZero();
        g(0) = beta;
        H.setZero();
        int k = 0;
        for (; k < restart && report.iterations < maxIterations; ++k) {
            z = V.col(k);
            applyMinv(z);
            applyA(z, w);
            for (int i = 0; i <= k; ++i) {
                H(i, k) = w.dot(V.col(i));
                w -= H(i, k) * V.col(i);
            }
            H(k + 1, k) = w.norm();
            if (H(k + 1, k) > 0.0) {
                V.col(k + 1) = w / H(k + 1, k);
            }
            for (int i = 0; i < k; ++i) {
                const Real t = cs(i) * H(i, k) + sn(i) * H(i + 1, k);
                H(i + 1, k) = -sn(i) * H(i, k) + cs(i) * H(i + 1, k);
                H(i, k) = t;
            }
            const Real rho = std::hypot(H(k, k), H(k + 1, k));
            cs(k) = H(k, k) / rho;
            sn(k) = H(k + 1, k) / rho;
            H(k, k) = rho;
            H(k + 1, k) = 0.0;
            g(k + 1) = -sn(k) * g(k);
            g(k) = cs(k) * g(k);
            ++report.iterations;
            if (std::abs(g(k + 1)) / bnorm <= tolerance) {
                ++k;
                break;
            }
        }
        // y = H⁻¹ g (upper triangular k × k), x += M⁻¹ V y.
        Eigen::VectorXd y = H.topLeftCorner(k, k).triangularView<Eigen::Upper>().solve(g.head(k));
        z = V.leftCols(k) * y;
        applyMinv(z);
        x += z;
        if (!std::isfinite(x.squaredNorm())) {
            throw NumericalError(FailureKind::NonFinite, "GMRES produced a non-finite solution");
        }
    }
}

}  // namespace mantafsi::panel
