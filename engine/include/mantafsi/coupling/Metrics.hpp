#pragma once

#include <optional>
#include <string>
#include <vector>

#include "mantafsi/coupling/CoupledSimulation.hpp"

namespace mantafsi::coupling {

/// Amplitude and phase of a signal's component at the flapping frequency:
/// v(t) ≈ mean + amplitude · cos(ω t − phase).
struct Harmonic {
    double mean = 0.0;
    double amplitude = 0.0;
    double phase = 0.0;  ///< rad; a larger phase lags.
};

/// Least-squares fit of mean + a cos ωt + b sin ωt to the samples with t in [t0, t1].
Harmonic fitHarmonic(const std::vector<double>& t, const std::vector<double>& v, double frequency, double t0, double t1);

/// Trapezoidal time average of v over the samples with t in [t0, t1].
double timeAverage(const std::vector<double>& t, const std::vector<double>& v, double t0, double t1);

/// Averages over one window of whole flapping cycles.
struct CycleAverages {
    double t0 = 0.0;               ///< Window start, s.
    double t1 = 0.0;               ///< Window end, s.
    int cycles = 0;                ///< Whole cycles in the window.
    Vec3 meanForce;                ///< F̄, N.
    double thrustCoefficient = 0;  ///< C_T = −2 F̄_x / (ρ U² c̄ S), –.
    double meanInputPower = 0.0;   ///< P̄_in, W.
    double meanMotorPower = 0.0;   ///< Mean power of the motors, W.
    std::optional<double> efficiency;  ///< η = −F̄_x U / P̄_in, when P̄_in > 0.
    /// Part of F̄ carried by panels where potential flow puts the pressure below the vapour
    /// pressure (StepRecord::forceBelowVapour), N.
    Vec3 meanForceBelowVapour;
};

/// A tracked quantity's harmonic, with its phase relative to a reference signal.
struct TrackedHarmonic {
    std::string name;
    double amplitude = 0.0;    ///< In the signal's unit (tracked points: fraction of root chord; ribs: rad).
    double phaseLagDeg = 0.0;  ///< Phase relative to the reference, degrees in (−180, 180]; > 0 lags.
};

/// A step accepted with a warning (so far: its coupling unconverged at the cap).
struct StepWarning {
    long step = 0;
    double time = 0.0;  ///< s.
    std::string message;
};

/// Everything summary.json reports about a (possibly partial) run.
struct RunSummary {
    long steps = 0;
    double endTime = 0.0;
    /// The last complete cycle (when one exists). Cycles count from t = 0: a run that stopped
    /// early ends its windows with the last cycle it finished.
    std::optional<CycleAverages> lastCycle;
    std::optional<CycleAverages> allCycles;   ///< Every complete cycle from t = 0.
    Vec3 peakForce;                           ///< Largest |component| per axis, N (signed).
    double heaveAmplitude = 0.0;              ///< Body (or root) heave amplitude over the last cycle, m.
    std::vector<TrackedHarmonic> tracked;     ///< Relative to the first tracked point (R1) or, for a heaving root, the root.
    std::vector<TrackedHarmonic> ribPitch;    ///< Relative to the flapping angle φ(t).
    std::optional<double> tipRootAmplitudeRatio;  ///< Heaving wing: last tracked point / root heave.
    std::optional<double> tipPhaseLagDeg;         ///< Heaving wing: tip phase lag behind the root, degrees.
    double fsiIterationsMean = 0.0;
    int fsiIterationsMax = 0;
    long fsiIterationsTotal = 0;
    long fsiUnconvergedSteps = 0;
    double mappingErrorMax = 0.0;             ///< Largest StepRecord::mappingError, –.
    /// Every step accepted unconverged, with the coupling's message.
    std::vector<StepWarning> fsiWarnings;
    StageTimes wall;                          ///< Summed over the steps.
    long particlesAtEnd = 0;
    long remeshes = 0;                   ///< Steps that redistributed particles onto the lattice.
    double remeshDroppedStrength = 0.0;  ///< Σ over those steps of |Σα| dropped, m³/s.
    /// Lowest StepRecord::minimumPressure of the run (gauge, Pa) and the step that had it.
    double lowestPressure = 0.0;
    long lowestPressureStep = 0;
    double lowestPressureTime = 0.0;
    long stepsBelowVapour = 0;           ///< Steps with a panel below the vapour pressure.
};

/// How far a run is from periodic after whole cycle `cycles`: the relative changes of the
/// cycle-averaged C_T and mean input power from the cycle before (numerics.untilPeriodic).
struct Periodicity {
    int cycles = 0;             ///< The later of the two cycles compared (1-based).
    double thrustChange = 0.0;  ///< |C_T,n − C_T,n−1| / |C_T,n|, –.
    double powerChange = 0.0;   ///< |P̄_n − P̄_n−1| / |P̄_n|, –.
    bool reached(double tolerance) const { return thrustChange <= tolerance && powerChange <= tolerance; }
};

/// The Periodicity of cycles `cycles` − 1 and `cycles` of a run from t = 0 (steps recorded at
/// least to the end of cycle `cycles`); empty for fewer than two cycles. A cycle whose C_T or
/// input power is zero never counts as periodic.
std::optional<Periodicity> periodicity(const std::vector<StepRecord>& steps, const RunReference& ref, int cycles);

/// How settled a static run's force is (numerics.untilSteady): the force averaged over
/// successive windows of one chord of travel each, from t = 0, and the relative change of each
/// window's mean from the one before.
struct Steadiness {
    double window = 0.0;          ///< Window length: one chord of travel, s.
    int chords = 0;               ///< Whole windows recorded.
    Vec3 meanForce;               ///< Mean force over the last whole window, N.
    std::vector<double> changes;  ///< |F̄_k − F̄_k−1| / |F̄_k| for windows k = 2 … chords, –.
    /// The last `count` changes are each at most `tolerance` (and there are that many).
    bool reached(double tolerance, int count) const {
        if (count < 1 || static_cast<int>(changes.size()) < count) return false;
        for (std::size_t k = changes.size() - static_cast<std::size_t>(count); k < changes.size(); ++k)
            if (!(changes[k] <= tolerance)) return false;
        return true;
    }
};

/// The Steadiness of a run from t = 0 over windows of `window` seconds (the window ends nearest
/// each multiple of it among the recorded times); empty before two whole windows. A window whose
/// mean force is zero never counts as settled.
std::optional<Steadiness> steadiness(const std::vector<StepRecord>& steps, const RunReference& ref, double window);

/// Averages over whole cycle `cycle` (1-based, from t = 0) of a run recorded at least to its
/// end; empty when the run has no frequency or has not reached it.
std::optional<CycleAverages> wholeCycle(const std::vector<StepRecord>& steps, const RunReference& ref, int cycle);

/// Most efficiency a whole cycle that produces thrust may show. Over a periodic cycle the
/// power put into the water is the useful power T̄U plus the kinetic energy the wake carries
/// away (never negative), so η ≤ 1; the 5 % margin is twice the gap between the motors' work
/// and the panels' input power measured on manta-baseline's last cycle (2.3 %, time
/// discretisation).
inline constexpr double kMaxCycleEfficiency = 1.05;

/// Why cycle averages `a` break the energy balance, or nothing: a cycle with thrust (F̄_x < 0)
/// whose useful power −F̄_x U exceeds kMaxCycleEfficiency × P̄_in (so also any thrust with no
/// power put in) by more than 1e-3 of the flow's power scale ½ρU³ c̄ S (round-off of a
/// settling, barely driven run). Not checked for undriven runs.
std::optional<std::string> energyBalanceViolation(const CycleAverages& a, const RunReference& ref);

/// Computes the summary of the steps recorded so far. `heavingRoot`: the reference for the
/// tracked phases is the prescribed root heave (bodyZ) instead of the first tracked point.
RunSummary summarize(const std::vector<StepRecord>& steps, const RunReference& ref, bool heavingRoot);

}  // namespace mantafsi::coupling
