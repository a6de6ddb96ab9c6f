#include "mantafsi/interface/FixedPointCoupling.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <deque>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "mantafsi/core/Error.hpp"

namespace mantafsi::coupling {

namespace {

/// What to try when the fixed point diverges, for the scheme that diverged.
const char* divergenceAdvice(CouplingScheme scheme) {
    switch (scheme) {
        case CouplingScheme::Explicit:
        case CouplingScheme::ConstantRelaxation:
            return "lower omega0, use Aitken or IQN-ILS, or reduce the time step";
        case CouplingScheme::Aitken:
            return "lower omega0 or omegaMax, use IQN-ILS, or reduce the time step";
        case CouplingScheme::IqnIls:
        case CouplingScheme::IqnImvj:
            break;
    }
    return "raise iqnFilter (it drops nearly dependent secant pairs), lower omega0 (the first "
           "iteration's relaxation), or reduce the time step";
}

using Vector = Eigen::VectorXd;

double rms(const Vector& v) {
    return v.size() > 0 ? v.norm() / std::sqrt(static_cast<double>(v.size())) : 0.0;
}

// Difference columns of one step: V holds residual differences r^{i+1} - r^i, W the matching
// differences of d~ (Degroote et al. 2009, eq. for the IQN-ILS least-squares Jacobian).
struct Columns {
    std::vector<Vector> v;
    std::vector<Vector> w;
};

}  // namespace

struct FixedPointCoupling::Impl {
    int size = 0;
    CouplingSettings settings;
    std::deque<Vector> accepted;  // converged d of the last steps, newest first (at most 3)
    CouplingStepRecord record;
    bool inStep = false;
    bool finished = false;
    bool converged = false;
    Vector acceptedThisStep;
    Vector bestInput;  // d^k of the least residual in this step
    bool reevaluate = false;
    // Aitken state.
    Vector previousResidual;
    double omega = 0.0;
    double lastStepOmega = 0.0;
    bool haveLastStepOmega = false;
    // IQN-ILS state: residuals and d~ of this step's iterations, and reused columns (newest first).
    std::vector<Vector> residuals;
    std::vector<Vector> dTildes;
    std::deque<Columns> reused;
    // IQN-IMVJ state: the inverse Jacobian carried over from the last converged step.
    Eigen::MatrixXd carriedJacobian;
    bool haveCarriedJacobian = false;
    double firstResidual = 0.0;

    // Checks d~ and counts one evaluation of S(F(d)), residual r = d~ - d, in the record;
    // returns |r| and |d~| (RMS).
    std::pair<double, double> recordEvaluation(const Vector& r, const Vector& dTilde) {
        if (!dTilde.allFinite()) {
            throw NumericalError(FailureKind::NonFinite,
                                 "coupling: the structure returned a non-finite interface displacement",
                                 record.step, record.iterations);
        }
        const double rNorm = rms(r);
        const double dNorm = rms(dTilde);
        record.iterations += 1;
        record.residualNorms.push_back(rNorm);
        record.relativeResidualNorms.push_back(dNorm > 0.0 ? rNorm / dNorm : (rNorm == 0.0 ? 0.0 : INFINITY));
        return {rNorm, dNorm};
    }

    double bestResidual() const { return record.residualNorms[static_cast<std::size_t>(record.bestIteration)]; }

    Columns stepColumns() const {
        Columns c;
        for (std::size_t i = residuals.size(); i-- > 1;) {
            c.v.push_back(residuals[i] - residuals[i - 1]);
            c.w.push_back(dTildes[i] - dTildes[i - 1]);
        }
        return c;
    }

    /// The QR2-filtered thin QR factorisation of the columns V: V(:, keep) = Q R.
    struct FilteredQr {
        std::vector<Vector> q;
        Eigen::MatrixXd r;
        std::vector<std::size_t> keep;  // indices of the kept columns
    };

    FilteredQr filteredQr(const Columns& all) {
        // Incremental modified Gram–Schmidt with the QR2 filter (Haelterman et al. 2016).
        FilteredQr f;
        Eigen::MatrixXd rFactor = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(all.v.size()),
                                                        static_cast<Eigen::Index>(all.v.size()));
        int filtered = 0;
        for (std::size_t j = 0; j < all.v.size(); ++j) {
            Vector u = all.v[j];
            const double original = u.norm();
            Vector coeff(static_cast<Eigen::Index>(f.q.size()));
            for (std::size_t i = 0; i < f.q.size(); ++i) {
                coeff(static_cast<Eigen::Index>(i)) = f.q[i].dot(u);
                u -= coeff(static_cast<Eigen::Index>(i)) * f.q[i];
            }
            const double remaining = u.norm();
            if (original == 0.0 || remaining < settings.qrFilter * original ||
                static_cast<int>(f.q.size()) >= size) {
                ++filtered;
                continue;
            }
            const auto col = static_cast<Eigen::Index>(f.q.size());
            rFactor.col(col).head(col) = coeff;
            rFactor(col, col) = remaining;
            f.q.push_back(u / remaining);
            f.keep.push_back(j);
        }
        const auto m = static_cast<Eigen::Index>(f.q.size());
        f.r = rFactor.topLeftCorner(m, m);
        record.filteredColumns = filtered;
        record.quasiNewtonColumns = static_cast<int>(m);
        return f;
    }

    /// c = (VᵀV)⁻¹Vᵀ x = R⁻¹Qᵀ x for the kept columns.
    static Vector leastSquares(const FilteredQr& f, const Vector& x) {
        const auto m = static_cast<Eigen::Index>(f.q.size());
        Vector rhs(m);
        for (Eigen::Index i = 0; i < m; ++i) {
            rhs(i) = f.q[static_cast<std::size_t>(i)].dot(x);
        }
        return f.r.triangularView<Eigen::Upper>().solve(rhs);
    }

    Vector quasiNewton(const Vector& r, const Vector& dTilde) {
        // Columns newest first: this step's, then the reused steps' (newest step first), so the
        // QR filter drops the older of two nearly dependent columns.
        Columns all = stepColumns();
        for (const Columns& c : reused) {
            all.v.insert(all.v.end(), c.v.begin(), c.v.end());
            all.w.insert(all.w.end(), c.w.begin(), c.w.end());
        }
        const FilteredQr f = filteredQr(all);
        if (f.q.empty()) {
            return {};
        }
        // min ||V alpha + r||: alpha = -R⁻¹Qᵀ r, so d^{k+1} = d~^k + W alpha = d~^k - W R⁻¹Qᵀ r.
        return dTilde - keptCombination(all.w, f, leastSquares(f, r));
    }

    /// Σ_i c_i x[keep_i]: the kept columns of `x` (V or W) combined with coefficients c.
    Vector keptCombination(const std::vector<Vector>& x, const FilteredQr& f, const Vector& c) const {
        Vector sum = Vector::Zero(size);
        for (std::size_t i = 0; i < f.keep.size(); ++i) {
            sum += c(static_cast<Eigen::Index>(i)) * x[f.keep[i]];
        }
        return sum;
    }

    /// H_k = H_0 + (W - H_0 V) R⁻¹Qᵀ with this step's columns (H_0 the carried Jacobian); formed
    /// once per converged step, to carry it into the next.
    Eigen::MatrixXd multiVectorJacobian() {
        Eigen::MatrixXd h = haveCarriedJacobian ? carriedJacobian : Eigen::MatrixXd::Zero(size, size);
        const Columns c = stepColumns();
        const FilteredQr f = filteredQr(c);
        const auto m = static_cast<Eigen::Index>(f.q.size());
        if (m == 0) return h;
        Eigen::MatrixXd update(size, m);  // W - H_0 V
        Eigen::MatrixXd q(size, m);
        for (Eigen::Index i = 0; i < m; ++i) {
            const std::size_t j = f.keep[static_cast<std::size_t>(i)];
            update.col(i) = c.w[j] - h * c.v[j];
            q.col(i) = f.q[static_cast<std::size_t>(i)];
        }
        // (W - H_0 V) R⁻¹ Qᵀ: solve from the right with the upper-triangular R.
        const Eigen::MatrixXd scaled = f.r.transpose().triangularView<Eigen::Lower>().solve(update.transpose()).transpose();
        h.noalias() += scaled * q.transpose();
        return h;
    }

    /// d~ - H_k r without forming H_k: with c = R⁻¹Qᵀ r, H_k r = W c + H_0 (r - V c), one
    /// product with the dense H_0 per iteration instead of one per column.
    Vector multiVectorStep(const Vector& r, const Vector& dTilde) {
        if (!haveCarriedJacobian && residuals.size() < 2) return {};
        const Columns cols = stepColumns();
        const FilteredQr f = filteredQr(cols);
        const Vector c = leastSquares(f, r);  // empty when no column is kept
        Vector step = keptCombination(cols.w, f, c);
        if (haveCarriedJacobian) step.noalias() += carriedJacobian * (r - keptCombination(cols.v, f, c));
        return dTilde - step;
    }
};

FixedPointCoupling::FixedPointCoupling(int size, const CouplingSettings& settings,
                                       std::vector<double> initial)
    : impl_(std::make_unique<Impl>()) {
    if (size < 1) {
        throw std::invalid_argument("FixedPointCoupling: the interface vector is empty (size " +
                                    std::to_string(size) + "); it needs at least one entry");
    }
    if (settings.maxIterations < 1) {
        throw std::invalid_argument("FixedPointCoupling: maxIterations is " +
                                    std::to_string(settings.maxIterations) + "; use 1 or more");
    }
    if (!initial.empty() && static_cast<int>(initial.size()) != size) {
        throw std::invalid_argument("FixedPointCoupling: initial displacement has " +
                                    std::to_string(initial.size()) + " entries, expected " +
                                    std::to_string(size));
    }
    impl_->size = size;
    impl_->settings = settings;
    impl_->accepted.push_front(initial.empty()
                                   ? Vector::Zero(size)
                                   : Vector(Eigen::Map<const Vector>(initial.data(), size)));
}

FixedPointCoupling::~FixedPointCoupling() = default;
FixedPointCoupling::FixedPointCoupling(FixedPointCoupling&&) noexcept = default;
FixedPointCoupling& FixedPointCoupling::operator=(FixedPointCoupling&&) noexcept = default;

std::vector<double> FixedPointCoupling::beginStep(long step) {
    Impl& s = *impl_;
    MANTAFSI_ASSERT(!s.inStep, "beginStep(" << step << ") while step " << s.record.step
                                            << " is not ended");
    s.inStep = true;
    s.finished = false;
    s.converged = false;
    s.record = CouplingStepRecord{};
    s.record.step = step;
    s.residuals.clear();
    s.dTildes.clear();
    s.previousResidual.resize(0);
    s.reevaluate = false;

    const auto& a = s.accepted;
    Vector d0;
    if (s.settings.predictor == Predictor::Quadratic && a.size() >= 3) {
        d0 = 3.0 * a[0] - 3.0 * a[1] + a[2];
    } else if (s.settings.predictor != Predictor::Constant && a.size() >= 2) {
        d0 = 2.0 * a[0] - a[1];
    } else {
        d0 = a[0];
    }
    return {d0.data(), d0.data() + d0.size()};
}

std::vector<double> FixedPointCoupling::iterate(std::span<const double> dSpan,
                                                std::span<const double> dTildeSpan) {
    Impl& s = *impl_;
    const CouplingSettings& cfg = s.settings;
    MANTAFSI_ASSERT(s.inStep && !s.finished, "iterate outside a running step (step "
                                                 << s.record.step << ")");
    MANTAFSI_ASSERT(static_cast<int>(dSpan.size()) == s.size &&
                        static_cast<int>(dTildeSpan.size()) == s.size,
                    "d " << dSpan.size() << ", d~ " << dTildeSpan.size() << ", size " << s.size);
    const Vector d = Eigen::Map<const Vector>(dSpan.data(), s.size);
    const Vector dTilde = Eigen::Map<const Vector>(dTildeSpan.data(), s.size);
    const int k = s.record.iterations;
    const Vector r = dTilde - d;
    const auto [rNorm, dNorm] = s.recordEvaluation(r, dTilde);
    s.converged = rNorm <= cfg.absoluteTolerance || rNorm <= cfg.relativeTolerance * dNorm;
    s.record.converged = s.converged;
    if (k == 0 || rNorm < s.bestResidual()) {
        s.bestInput = d;
        s.record.bestIteration = k;
    }
    if (k == 0) {
        s.firstResidual = rNorm;
    } else if (cfg.divergenceRatio > 0.0 && rNorm > cfg.divergenceRatio * s.firstResidual) {
        std::ostringstream os;
        os << "coupling diverged in step " << s.record.step << ": residual " << rNorm
           << " m at iteration " << k << " exceeds " << cfg.divergenceRatio
           << " x the first residual " << s.firstResidual << " m; " << divergenceAdvice(cfg.scheme);
        throw NumericalError(FailureKind::CouplingDiverged, os.str(), s.record.step, k);
    }
    if (cfg.scheme == CouplingScheme::IqnIls || cfg.scheme == CouplingScheme::IqnImvj) {
        s.residuals.push_back(r);
        s.dTildes.push_back(dTilde);
    }

    auto finish = [&]() {
        s.finished = true;
        s.acceptedThisStep = dTilde;
        return std::vector<double>(dTilde.data(), dTilde.data() + dTilde.size());
    };
    if (cfg.scheme == CouplingScheme::Explicit || s.converged) {
        return finish();
    }
    if (s.record.iterations >= cfg.maxIterations) {
        std::ostringstream os;
        os << "coupling did not converge in step " << s.record.step << " within "
           << cfg.maxIterations << " iterations: residual " << rNorm << " m (relative "
           << s.record.relativeResidualNorms.back() << "), tolerances " << cfg.absoluteTolerance
           << " m / " << cfg.relativeTolerance << " relative";
        if (cfg.policy == NonConvergencePolicy::Fail) {
            throw NumericalError(FailureKind::CouplingDiverged, os.str(), s.record.step, k);
        }
        if (s.record.bestIteration != k) {
            os << "; accepting iteration " << s.record.bestIteration + 1 << ", residual " << s.bestResidual() << " m";
            s.reevaluate = true;
        }
        s.record.warning = os.str();
        return finish();
    }

    Vector next;
    switch (cfg.scheme) {
        case CouplingScheme::ConstantRelaxation:
            next = d + cfg.omega0 * r;
            s.record.omegas.push_back(cfg.omega0);
            break;
        case CouplingScheme::Aitken: {
            double omega = 0.0;
            if (k == 0) {
                omega = (cfg.aitkenStart == AitkenStart::PreviousStepCapped && s.haveLastStepOmega)
                            ? s.lastStepOmega
                            : cfg.omega0;
            } else {
                // Küttler & Wall 2008: omega^k = -omega^{k-1} r^{k-1}.(r^k - r^{k-1}) / |r^k - r^{k-1}|^2.
                const Vector dr = r - s.previousResidual;
                const double denominator = dr.squaredNorm();
                omega = denominator > 0.0 ? -s.omega * s.previousResidual.dot(dr) / denominator
                                          : s.omega;
            }
            if (std::abs(omega) > cfg.omegaMax) {
                omega = std::copysign(cfg.omegaMax, omega);
            }
            s.omega = omega;
            s.previousResidual = r;
            next = d + omega * r;
            s.record.omegas.push_back(omega);
            break;
        }
        case CouplingScheme::IqnIls:
        case CouplingScheme::IqnImvj:
            next = cfg.scheme == CouplingScheme::IqnIls ? s.quasiNewton(r, dTilde) : s.multiVectorStep(r, dTilde);
            // Without a Jacobian yet: relax with omega0 (recorded; 0 marks a quasi-Newton step).
            if (next.size() == 0) {
                next = d + cfg.omega0 * r;
                s.record.omegas.push_back(cfg.omega0);
            } else {
                s.record.omegas.push_back(0.0);
            }
            break;
        case CouplingScheme::Explicit:
            break;
    }
    return {next.data(), next.data() + next.size()};
}

bool FixedPointCoupling::converged() const { return impl_->converged; }

bool FixedPointCoupling::stepFinished() const { return impl_->finished; }

bool FixedPointCoupling::needsReevaluation() const { return impl_->finished && impl_->reevaluate; }

std::vector<double> FixedPointCoupling::bestIterate() const {
    const Vector& b = impl_->bestInput;
    return {b.data(), b.data() + b.size()};
}

void FixedPointCoupling::acceptReevaluation(std::span<const double> dTildeSpan) {
    Impl& s = *impl_;
    MANTAFSI_ASSERT(s.finished && s.reevaluate, "acceptReevaluation without a pending re-evaluation (step "
                                                    << s.record.step << ")");
    MANTAFSI_ASSERT(static_cast<int>(dTildeSpan.size()) == s.size, "d~ " << dTildeSpan.size() << ", size " << s.size);
    const Vector dTilde = Eigen::Map<const Vector>(dTildeSpan.data(), s.size);
    s.recordEvaluation(dTilde - s.bestInput, dTilde);
    s.acceptedThisStep = dTilde;
    s.reevaluate = false;
}

const CouplingStepRecord& FixedPointCoupling::endStep() {
    Impl& s = *impl_;
    MANTAFSI_ASSERT(s.inStep && s.finished, "endStep of step " << s.record.step
                                                << " before it finished (in step " << s.inStep
                                                << ")");
    s.inStep = false;
    s.accepted.push_front(s.acceptedThisStep);
    if (s.accepted.size() > 3) {
        s.accepted.pop_back();
    }
    if (s.settings.scheme == CouplingScheme::Aitken && !s.record.omegas.empty()) {
        s.lastStepOmega = std::abs(s.omega) > s.settings.omegaMax
                              ? std::copysign(s.settings.omegaMax, s.omega)
                              : s.omega;
        s.haveLastStepOmega = true;
    }
    // The same for the carried Jacobian: a step that ran out of iterations leaves it alone.
    if (s.settings.scheme == CouplingScheme::IqnImvj && s.record.converged && s.residuals.size() >= 2) {
        s.carriedJacobian = s.multiVectorJacobian();
        s.haveCarriedJacobian = true;
    }
    // Only a converged step's secant pairs are kept: those of a step that ran out of
    // iterations may come from far outside the region where the map is near linear, and
    // reusing them spoiled the next steps (observed on the manta baseline's first step).
    if (s.settings.scheme == CouplingScheme::IqnIls && s.settings.reuseSteps > 0 && s.record.converged) {
        Columns c = s.stepColumns();
        if (!c.v.empty()) {
            s.reused.push_front(std::move(c));
        }
        while (static_cast<int>(s.reused.size()) > s.settings.reuseSteps) {
            s.reused.pop_back();
        }
    }
    return s.record;
}

const CouplingStepRecord& FixedPointCoupling::record() const { return impl_->record; }

const CouplingSettings& FixedPointCoupling::settings() const { return impl_->settings; }

}  // namespace mantafsi::coupling
