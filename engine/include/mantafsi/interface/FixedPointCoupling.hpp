#pragma once
// Per-time-step Dirichlet–Neumann fixed point d = S(F(d)) on the interface displacement
// (SPEC §5, §11 step 2-3): predictor, explicit pass, constant relaxation, Aitken, IQN-ILS.

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace mantafsi::coupling {

/// Which update turns (d^k, d~^k) into d^{k+1}.
enum class CouplingScheme {
    Explicit,            ///< One pass per step, no convergence check is enforced (comparison only).
    ConstantRelaxation,  ///< Block Gauss–Seidel, d^{k+1} = d^k + omega0 r^k (omega0 = 1: plain).
    /// Dynamic relaxation (Küttler & Wall 2008): d^{k+1} = d^k + omega^k r^k with
    /// omega^k = -omega^{k-1} r^{k-1}.(r^k - r^{k-1}) / |r^k - r^{k-1}|^2, |omega^k| <= omegaMax;
    /// the first iteration of each step uses the AitkenStart rule. The older residual r^{k-1}
    /// in the numerator is what makes the factor exact (1/(1 - lambda)) for an affine map of
    /// slope lambda; SPEC §5 prints r^k there, which would give 1/(1 - lambda) - omega^{k-1}.
    Aitken,
    /// Interface quasi-Newton with a least-squares inverse Jacobian (Degroote et al. 2009):
    /// V = [r^{i+1} - r^i], W = [d~^{i+1} - d~^i] (this step's columns, then those of the last
    /// reuseSteps steps, newest first, QR2-filtered); alpha = argmin |V alpha + r^k|,
    /// d^{k+1} = d~^k + W alpha. Without any column (first iteration of the first step, or
    /// reuseSteps = 0) it relaxes with omega0.
    IqnIls,
    /// Interface quasi-Newton with a multi-vector inverse Jacobian (Lindner et al. 2015): a dense
    /// approximation H of dd~/dr carried from step to step, updated in each step with this
    /// step's columns only, H_k = H_0 + (W - H_0 V)(VᵀV)⁻¹Vᵀ (QR2-filtered, newest first), and
    /// d^{k+1} = d~^k - H_k r^k. H_0 is the H of the last converged step (steps that ran out of
    /// iterations leave it alone), so the stiff modes learnt once keep their slopes across the
    /// steps where IQN-ILS starts afresh; IQN-ILS is the case H_0 = 0. While H_0 is still zero
    /// (the first step) the first iteration relaxes with omega0. Memory n² doubles.
    IqnImvj,
};

/// Extrapolation of the step's first guess d^0 from the converged d of earlier steps
/// (constant step size assumed; falls back to a lower order while fewer steps exist).
enum class Predictor {
    Constant,   ///< d^0 = d_n.
    Linear,     ///< d^0 = 2 d_n - d_{n-1}.
    Quadratic,  ///< d^0 = 3 d_n - 3 d_{n-1} + d_{n-2}.
};

/// The relaxation factor of the first iteration of each step (Aitken only).
enum class AitkenStart {
    InitialOmega,         ///< omega0 in every step (SPEC §5; default).
    PreviousStepCapped,   ///< The previous step's last omega, |omega| capped by omegaMax
                          ///< (omega0 in the first step).
};

/// What happens when a step reaches maxIterations without converging.
enum class NonConvergencePolicy {
    /// Accept the best iterate (the d^k of least residual), flag the step record, carry on.
    /// When that is not the last iterate the caller evaluates S(F(d)) once more at
    /// bestIterate() (the map is deterministic) and hands the result to acceptReevaluation().
    Warn,
    Fail,  ///< Throw NumericalError(FailureKind::CouplingDiverged) with step and iteration.
};

/// Settings of a coupling scheme. Residual norms are RMS norms ||v||_2 / sqrt(n) of the interface
/// vector (m for displacements), so tolerances do not depend on the number of interface points.
struct CouplingSettings {
    CouplingScheme scheme = CouplingScheme::Aitken;  ///< Update rule.
    Predictor predictor = Predictor::Linear;         ///< First guess of each step.
    /// Relaxation of the first iteration (Aitken, IQN-ILS without stored columns) and the constant
    /// factor of ConstantRelaxation; dimensionless (SPEC baseline 0.1).
    double omega0 = 0.1;
    /// Cap on |omega| for Aitken (and on the carried-over first omega), dimensionless.
    double omegaMax = 1.0;
    AitkenStart aitkenStart = AitkenStart::InitialOmega;  ///< First omega of each step (Aitken).
    /// Converged when rms(r^k) <= absoluteTolerance (m) OR rms(r^k) <= relativeTolerance * rms(d~^k).
    double absoluteTolerance = 1e-10;
    double relativeTolerance = 1e-6;  ///< See absoluteTolerance; dimensionless.
    int maxIterations = 50;           ///< Evaluations of S(F(d)) per step, >= 1.
    NonConvergencePolicy policy = NonConvergencePolicy::Warn;  ///< At the iteration cap.
    /// A residual larger than divergenceRatio * (first residual of the step) means divergence:
    /// NumericalError(CouplingDiverged) is thrown whatever the policy (0 disables the check).
    double divergenceRatio = 1e8;
    int reuseSteps = 8;  ///< IQN-ILS: difference columns kept from the last q converged steps.
    /// IQN-ILS QR2 filter (Haelterman et al. 2016): a column is dropped when its part orthogonal to
    /// the newer columns is below qrFilter times its own norm; dimensionless.
    double qrFilter = 1e-8;
};

/// Record of one time step's coupling iterations.
struct CouplingStepRecord {
    long step = -1;            ///< Step index given to beginStep.
    int iterations = 0;        ///< Evaluations of S(F(d)) in this step.
    bool converged = false;    ///< The tolerance was met (Explicit: whether the single pass met it).
    std::vector<double> residualNorms;          ///< rms(r^k) per iteration, m.
    std::vector<double> relativeResidualNorms;  ///< rms(r^k) / rms(d~^k) per iteration.
    /// Relaxation factor applied after each non-final iteration (Explicit/IQN-ILS: omega of
    /// relaxation steps only, quasi-Newton steps record 0).
    std::vector<double> omegas;
    int quasiNewtonColumns = 0;  ///< IQN-ILS: columns used in the last least-squares solve.
    int filteredColumns = 0;     ///< IQN-ILS: columns the QR filter removed in this step (total).
    std::string warning;         ///< Non-empty when the step was accepted unconverged.
    int bestIteration = 0;       ///< 0-based iteration of the least residual (what a capped step accepts).
};

/// Drives the coupling iterations of one time step after another:
///
///     std::vector<double> d = coupling.beginStep(n);          // predictor d^0
///     for (;;) {
///         std::vector<double> dTilde = structure(fluid(d));    // S(F(d^k))
///         d = coupling.iterate(d, dTilde);                     // d^{k+1}, or the accepted d~
///         if (coupling.stepFinished()) break;
///     }
///     const CouplingStepRecord& rec = coupling.endStep();      // d~ stored for the predictor
///
/// The residual is r^k = d~^k - d^k. When the step finishes (converged, explicit pass, or cap
/// under policy Warn), iterate returns d~^k, the structure's own state, which is what the run
/// accepts; endStep stores it as the step's converged interface displacement.
class FixedPointCoupling {
public:
    /// size: length of the interface vector; initial: d at t = 0 (empty means zeros).
    FixedPointCoupling(int size, const CouplingSettings& settings, std::vector<double> initial = {});
    ~FixedPointCoupling();
    FixedPointCoupling(FixedPointCoupling&&) noexcept;
    FixedPointCoupling& operator=(FixedPointCoupling&&) noexcept;
    FixedPointCoupling(const FixedPointCoupling&) = delete;
    FixedPointCoupling& operator=(const FixedPointCoupling&) = delete;

    /// Starts step `step` and returns the predicted d^0.
    std::vector<double> beginStep(long step);
    /// Takes d^k (what the fluid saw) and d~^k = S(F(d^k)); returns d^{k+1} or, when the step
    /// finishes, d~^k. Throws NumericalError(NonFinite) for a non-finite d~, and
    /// NumericalError(CouplingDiverged) on divergence or at the cap under policy Fail.
    std::vector<double> iterate(std::span<const double> d, std::span<const double> dTilde);
    /// Whether the last iterate met the tolerance.
    bool converged() const;
    /// Whether the step is over (converged, explicit pass, or cap reached under policy Warn).
    bool stepFinished() const;
    /// True when the step ended at the cap under policy Warn and an earlier iterate had a
    /// smaller residual than the last: the run must re-evaluate at bestIterate() before it
    /// accepts, so that the structure's state is the one of the best iterate.
    bool needsReevaluation() const;
    /// d^k of the least residual in this step.
    std::vector<double> bestIterate() const;
    /// Takes d~ = S(F(bestIterate())) of the re-evaluation and makes it the accepted d~; the
    /// evaluation is counted in the record.
    void acceptReevaluation(std::span<const double> dTilde);
    /// Ends the step: stores the accepted d~ for the predictor (and IQN-ILS columns for reuse).
    const CouplingStepRecord& endStep();
    /// Record of the current (or, after endStep, the last) step.
    const CouplingStepRecord& record() const;
    /// The settings in use.
    const CouplingSettings& settings() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace mantafsi::coupling
