#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mantafsi/model/Case.hpp"
#include "mantafsi/snapshot/Snapshot.hpp"

namespace mantafsi::coupling {

/// Wall time spent in each stage of one step, s.
struct StageTimes {
    double panels = 0.0;     ///< Panel geometry, influence assembly/solves, loads.
    double particles = 0.0;  ///< Particle-induced velocities, wake convection, particle step.
    double structure = 0.0;  ///< HHT steps.
    double mapping = 0.0;    ///< RBF mapping and interface bookkeeping.
    double total = 0.0;      ///< Whole step.
};

/// What one coupled time step produced (SPEC §7). Frame: inertial = body frame (the body
/// translates at most in z, never rotates). Forces are the fluid's on the whole robot
/// (both halves), N; moments about the body's centre of mass at t = 0 (or the origin), N m.
struct StepRecord {
    long step = 0;                 ///< 1-based index of the step.
    double time = 0.0;             ///< t at the end of the step, s.
    Vec3 force;                    ///< Fluid force on the robot, N.
    Vec3 moment;                   ///< Fluid moment on the robot, N m.
    double thrustCoefficient = 0;  ///< C_T(t) = −2 F_x / (ρ U² c̄ S), –.
    double inputPower = 0.0;       ///< P_in = −Σ f_i·v_i over all panels, W.
    double motorAngle = 0.0;       ///< Prescribed flapping angle φ(t), rad.
    double motorTorque = 0.0;      ///< Motor reaction torque on one fin about its axis, N m.
    double motorPower = 0.0;       ///< Power of both motors, W.
    double bodyZ = 0.0;            ///< Body heave z(t) − z(0), m (root heave s(t) for the wing).
    std::vector<double> trackedZ;  ///< Vertical displacement of each tracked point / root chord, –.
    std::vector<double> ribPitch;  ///< Pitch angle of each rib about the spar, nose up positive, rad.
    int fsiIterations = 0;         ///< Coupling iterations of the step.
    double fsiResidual = 0.0;      ///< Final RMS interface residual, m.
    double fsiRelativeResidual = 0;///< Final residual / RMS displacement, –.
    double omega = 0.0;            ///< Last relaxation factor applied (0 if none).
    bool fsiConverged = true;      ///< The coupling tolerance was met.
    /// Why the step was accepted unconverged (onNonConvergence "warn"), else empty.
    std::string fsiWarning;
    std::vector<double> fsiResiduals;  ///< RMS interface residual of every iteration, m.
    std::vector<double> fsiOmegas;     ///< Relaxation factor after every non-final iteration.
    int newtonIterations = 0;      ///< Structural Newton iterations of the accepted trial.
    /// Mapping check: max over the structure's nodes of |Φ d̃ − u| over the largest |u| of the
    /// run so far (–), where u is a node's displacement and Φ d̃ what the mapping makes of the
    /// interface's; 0 while nothing moves. A run fails with mapping-inconsistent above
    /// kMaxMappedMotionError.
    double mappingError = 0.0;
    long particles = 0;            ///< Vortex particles after the step.
    int particleSubsteps = 1;      ///< Sub-steps the particles took over the step.
    double particleMaxGradient = 0;///< Largest ‖∇u‖ at a particle in the step (Frobenius), 1/s.
    long particlesRemoved = 0;     ///< Removed by box or strength floor in this step.
    long particlesRemeshed = 0;    ///< Particles redistributed onto the lattice in this step.
    double remeshDroppedStrength = 0;  ///< |Σα| of the lattice particles dropped, m³/s.
    /// Lowest gauge pressure p − p∞ that potential flow gives on a panel (before any floor), Pa.
    double minimumPressure = 0.0;
    /// Panels (both halves) where potential flow puts the pressure below the vapour pressure,
    /// and the fluid force on them (as applied: floored when the case floors it), N.
    int panelsBelowVapour = 0;
    Vec3 forceBelowVapour;
    StageTimes wall;               ///< Wall time per stage.
};

/// Reference quantities of a run (for coefficients and output headers).
struct RunReference {
    double speed = 0.0;        ///< U = |V∞|, m/s.
    double density = 0.0;      ///< ρ, kg/m³.
    double ambientPressure = 0.0;  ///< p∞, absolute, Pa.
    double vapourPressure = 0.0;   ///< p_v, Pa.
    bool floorAtVapourPressure = false;  ///< The pressure is held at p_v where it would fall below.
    double span = 0.0;         ///< S, tip to tip, m.
    double meanChord = 0.0;    ///< c̄ = planform area / S, m.
    double rootChord = 0.0;    ///< Root chord, m.
    double frequency = 0.0;    ///< Flapping / heave frequency, Hz.
    /// The motion drives the body (flapping or heaving). A static body does no work on the water:
    /// its input power is the round-off of the fins settling, and it has no efficiency.
    bool driven = true;
    std::vector<std::string> trackedNames;  ///< Tracked point labels.
    std::vector<std::string> ribNames;      ///< "rib<beam id>" per rib.
    int panels = 0;            ///< Panels, both halves.
    int interfacePoints = 0;   ///< Structural interface points (beams, plate nodes, body points).
    /// Largest |entry| of the RBF mapping Φ (–): the most a structural point's displacement is
    /// amplified at a fluid node. O(1) for a well-spread interface; near-coincident interface
    /// points make it large.
    double mappingMaxWeight = 0.0;
    /// Doublet-panel wake rows kept behind the trailing edge before they become particles: the
    /// case's `wakePanelRows`, or for 0 (auto) the fewest rows of |V∞| Δt that reach
    /// kAutoWakePanelCores particle cores behind the edge.
    int wakePanelRows = 0;
};

/// Largest StepRecord::mappingError a step may have. The mapping interpolates the skeleton's
/// motion between its interface points, which the bundled presets do to a few per cent of the
/// motion (summary.json fsi.mappingErrorMax); a surface that does not follow its skeleton (a
/// fin tip moving while the surface stays) misses all of it.
inline constexpr double kMaxMappedMotionError = 0.5;

/// Auto `wakePanelRows`: the panel wake reaches this many particle core radii behind the edge.
inline constexpr double kAutoWakePanelCores = 4.0;

/// A particle, or the particles' velocity at a collocation point, faster than this many times
/// the step's speed scale (|V∞| + the fastest panel) fails the run with `wake-diverged`. A wake
/// that runs away grows by orders of magnitude in a few steps (1e3–1e6 times the scale); the
/// fastest physical wake speeds are of the order of the scale.
inline constexpr double kWakeSpeedFactor = 50.0;

/// The strongly coupled simulation of one case: panels + vortex-particle wake, flexible
/// multibody structure, RBF mapping, Dirichlet–Neumann coupling (SPEC §11).
///
/// One `advance()` is one step of SPEC §11: the prescribed motions at t + Δt, the coupling
/// predictor, iterations of (map d → fluid mesh, panel solve with the particles frozen, loads →
/// structure, HHT trial step), acceptance, then the wake (panel wake convected, particles
/// advanced over Δt by RK3 with the free stream and the panels' velocity and velocity gradient,
/// oldest rows converted to particles, every `remesh.interval` steps the particles away from the
/// body redistributed onto a lattice) and the step record. Deviation from §11, documented: the
/// particles are advanced after the panel wake is convected, both with the body state at t + Δt.
///
/// A wake that runs away (see kWakeSpeedFactor) throws NumericalError(WakeDiverged).
/// Numerical failures throw mantafsi::NumericalError with the step; the object is then left in
/// the state of the last accepted step (snapshot() still works). Not thread-safe.
class CoupledSimulation {
public:
    explicit CoupledSimulation(const model::Case& c);
    ~CoupledSimulation();
    CoupledSimulation(const CoupledSimulation&) = delete;
    CoupledSimulation& operator=(const CoupledSimulation&) = delete;

    /// Steps of the whole run.
    long stepCount() const;
    /// Steps taken so far.
    long step() const;
    /// Simulated time of the last accepted step, s.
    double time() const;
    /// Reference quantities.
    const RunReference& reference() const;

    /// Takes one coupled step and returns its record.
    const StepRecord& advance();

    /// The current state as plain data for rendering and export: the modelled half surface
    /// (with C_p and displacement), the particles on y ≥ 0, and, when `sampleQ`, Q and
    /// vorticity sampled in a narrow band around the particles (grid spacing `qSpacing` m;
    /// 0 = half the median core size). Q comes from the particles' velocity gradient (the
    /// wake's vortex structures; the body's bound vorticity is not part of it).
    snapshot::Snapshot snapshot(bool sampleQ, double qSpacing) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace mantafsi::coupling
