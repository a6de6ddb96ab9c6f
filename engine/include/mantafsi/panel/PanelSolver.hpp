#pragma once

#include <Eigen/Dense>
#include <array>
#include <functional>
#include <limits>
#include <span>
#include <vector>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/geometry/SurfaceMesh.hpp"
#include "mantafsi/panel/Influence.hpp"
#include "mantafsi/panel/LinearSolver.hpp"
#include "mantafsi/panel/MeshTopology.hpp"
#include "mantafsi/panel/PanelField.hpp"
#include "mantafsi/snapshot/Vec3.hpp"

/// Unsteady source–doublet panel method (SPEC §3.1) with a Kutta wake row and a panel wake.
namespace mantafsi::panel {

/// Where the solver takes the sharp trailing edges from.
enum class TrailingEdgeSource {
    FromMesh,  ///< SurfaceMesh::trailingEdge (empty: non-lifting body).
    Detect,    ///< detectTrailingEdge() on the reference geometry.
    None,      ///< Non-lifting: no Kutta condition, no wake.
};

/// Numerical settings of the panel method. Defaults suit the SPEC's cases.
struct PanelOptions {
    Real farFieldRatio = 5.0;     ///< Point source/doublet beyond this many panel diameters (–).
    Real density = 1000.0;        ///< Fluid density ρ, kg/m³.
    bool steady = false;          ///< Steady: one long flat Kutta row, ∂μ/∂t = 0, no shedding.
    Real steadyWakeLength = 0.0;  ///< Steady wake length, m; ≤ 0 means 50 × the body's size.
    /// Direction of the Kutta wake row in the reference configuration (body frame, unit).
    Vec3 wakeDirection{1.0, 0.0, 0.0};
    /// Unsteady Kutta row length as a fraction of |V∞| Δt (Katz & Plotkin §13.8: 0.2–0.3).
    Real kuttaRowFactor = 0.3;
    int timeDerivativeOrder = 2;   ///< Backward difference of μ: 1 or 2 (BDF2 at constant Δt).
    Real edgeCoreRadius = 1e-4;    ///< Vortex-ring edge core for velocities off the body, m.
    Real gmresTolerance = 1e-10;   ///< Relative residual of the deforming-body GMRES solve.
    int gmresMaxIterations = 200;  ///< GMRES iteration cap per solve.
    int gmresRestart = 40;         ///< GMRES restart length.
    int refactorAfterIterations = 12;  ///< Refactor the LU when a GMRES solve needed more.
    Real rigidTolerance = 1e-9;        ///< Rigid-motion test: max fit residual / body size (–).
    TrailingEdgeSource trailingEdge = TrailingEdgeSource::FromMesh;  ///< Kutta edge source.
    Real maxWedgeAngle = 1.0471975511965976;  ///< Detect mode: sharp if wedge < this, rad (60°).
    /// Gauge pressure p_v − p∞ at which the water boils (vapour pressure less the ambient), Pa.
    /// Potential flow knows no such bound; panels whose pressure falls below it are counted in
    /// StepResult (the model is then outside what water can do there). −∞: nothing counted.
    Real vapourGaugePressure = -std::numeric_limits<Real>::infinity();
    /// Hold the pressure at vapourGaugePressure where potential flow puts it lower (a cavity at
    /// the vapour pressure whose own displacement of the flow is left out).
    bool floorAtVapourPressure = false;
};

/// Input of one panel solve. Spans may be empty (meaning zero) or hold one entry per panel.
struct StepInput {
    Real dt = 0.0;      ///< Time step Δt since the last accepted step, s (ignored when steady).
    Vec3 freeStream{};  ///< Free-stream velocity V∞, m/s, inertial frame.
    /// Kinematic velocity V_body of each panel's collocation point (rigid + elastic), m/s,
    /// inertial frame.
    std::span<const Vec3> panelVelocity{};
    /// Externally induced velocity V_ext at each collocation point (vortex particles), m/s,
    /// inertial frame.
    std::span<const Vec3> externalVelocity{};
};

/// Result of one panel solve; per-panel arrays are indexed like the mesh's panels (the modelled
/// half when the mesh is symmetric).
struct StepResult {
    std::vector<Real> mu;        ///< Doublet strength μ = perturbation potential, m²/s.
    std::vector<Real> sigma;     ///< Source strength σ = −(V∞ − V_body + V_ext)·n, m/s.
    std::vector<Real> dmudt;     ///< ∂μ/∂t following the panel (backward difference), m²/s².
    std::vector<Real> pressure;  ///< Gauge pressure p − p∞, Pa.
    std::vector<Real> cp;        ///< (p − p∞) / (½ ρ |V∞|²) (zero when V∞ = 0), –.
    /// Fluid velocity relative to the panel, tangential, at the collocation point, m/s, inertial.
    std::vector<Vec3> surfaceVelocity;
    std::vector<Vec3> panelForce;  ///< Fluid force on each panel −(p − p∞) A n, N, inertial.
    std::vector<Real> kuttaMu;  ///< Kutta row strength μ_upper − μ_lower per TE segment, m²/s.
    Vec3 force{};               ///< Σ panelForce over the modelled panels, N, inertial.
    Vec3 forceWithImage{};     ///< Force on the whole symmetric body (= force if not symmetric), N.
    /// Lowest gauge pressure the potential flow gives (before any floor), Pa, and its panel.
    Real minimumPressure = 0.0;
    int minimumPressurePanel = -1;
    /// Panels whose potential-flow pressure is below PanelOptions::vapourGaugePressure
    /// (modelled half), and the force on them (both halves, after any floor), N, inertial.
    int panelsBelowVapour = 0;
    Vec3 forceBelowVapourWithImage{};
    bool reassembled = false;  ///< The influence matrices were rebuilt (body deformed).
    bool refactored = false;   ///< A new LU factorisation was computed in this solve.
    int gmresIterations = 0;   ///< GMRES iterations (0 for a direct LU solve).
    Real assemblySeconds = 0.0;  ///< Wall time of influence-matrix assembly in this solve, s.
    Real factorSeconds = 0.0;    ///< Wall time of LU factorisation in this solve, s.
    Real totalSeconds = 0.0;     ///< Wall time of the whole solve, s.
};

/// Plain-array vortex particles for the particle module (SPEC §3.2).
struct WakeParticles {
    std::vector<Vec3> position;  ///< x_i, m, inertial frame.
    std::vector<Vec3> alpha;     ///< Vector strength α_i = Γ l, m³/s, inertial frame.
    std::vector<Real> coreSize;  ///< Gaussian core ε_i, m.
};

/// Velocity of the wake nodes: fills velocity[k] (m/s, inertial) for points[k] (m, inertial).
using WakeVelocityFunction =
    std::function<void(std::span<const Vec3> points, std::span<Vec3> velocity)>;

/// Unsteady source–doublet panel solver for one closed (or y = 0 symmetric) body.
///
/// Formulation (Morino, Dirichlet): the total potential inside the body equals the free-stream
/// potential, so the doublet strength μ equals the perturbation potential on the surface and
/// the collocation condition at each centroid (limit from inside) is
///   Σ_j D_ij μ_j + Σ_w D_iw μ_w = −Σ_j S_ij σ_j,   D_ii = −1/2,
/// with D, S the unit doublet/source potentials (see Influence.hpp) including mirror images.
/// The first wake row (the Kutta row) is fixed to the body, carries μ_w = μ_upper − μ_lower and
/// is folded into D; older free wake rows enter the right-hand side.
///
/// Matrices live in the body frame: while the nodes move rigidly (detected by a best-fit rigid
/// transform of the nodes of the last assembly), the LU factorisation is reused. When the body
/// deforms the matrices are re-assembled and solved by GMRES preconditioned with the previous
/// LU; the LU is recomputed when GMRES needs more than refactorAfterIterations iterations.
///
/// Time stepping: setNodePositions() → solve() (any number of times per step, e.g. in FSI
/// iterations; solve() does not change the history) → acceptStep(), which stores μ for ∂μ/∂t,
/// convects the free wake and sheds the Kutta row of this step as the newest free row.
/// Not thread-safe; one solver per body. Internally parallel with OpenMP.
class PanelSolver {
  public:
    /// Takes the mesh's topology and its node positions as the reference configuration.
    explicit PanelSolver(const geometry::SurfaceMesh& mesh, PanelOptions options = {});

    /// Number of modelled panels = unknowns (half the body when symmetric).
    int panelCount() const { return static_cast<int>(shapes_.size()); }
    /// Number of mesh nodes.
    int nodeCount() const { return static_cast<int>(nodes_.size()); }
    /// True when a mirror image about y = 0 is included.
    bool symmetric() const { return symmetric_; }
    /// Trailing-edge segments the Kutta condition uses.
    const std::vector<geometry::TrailingEdgeSegment>& trailingEdge() const { return te_; }
    /// Options in use.
    const PanelOptions& options() const { return opt_; }

    /// Moves the nodes (m, inertial frame; one per mesh node, same order as the mesh).
    void setNodePositions(std::span<const Vec3> nodes);
    /// Current node positions, m, inertial frame.
    const std::vector<Vec3>& nodePositions() const { return nodes_; }

    /// Kinematic velocity of each panel's collocation point (m/s, inertial) from node velocities
    /// (m/s, inertial, one per mesh node): the mean of the panel's distinct corner velocities,
    /// exact for rigid motion of planar quadrilaterals with the centroid at the corner mean and a
    /// second-order approximation otherwise.
    std::vector<Vec3> panelVelocityFromNodes(std::span<const Vec3> nodeVelocity) const;

    /// Collocation point (area centroid) of panel i, m, inertial frame.
    Vec3 centroid(int i) const { return {cx_[i], cy_[i], cz_[i]}; }
    /// Unit outward normal of panel i, inertial frame.
    Vec3 normal(int i) const { return {nx_[i], ny_[i], nz_[i]}; }
    /// Area of panel i, m².
    Real area(int i) const { return area_[i]; }
    /// Geometry of panel i (current configuration).
    const PanelShape& shape(int i) const { return shapes_[static_cast<std::size_t>(i)]; }

    /// Solves the panel problem at the current node positions and wake. Throws
    /// NumericalError on a failed factorisation, GMRES breakdown or non-finite results.
    StepResult solve(const StepInput& input);

    /// Accepts `result` (from the last solve()) as the state at t + dt: stores μ for ∂μ/∂t,
    /// moves every free wake node by wakeVelocity · dt (explicit Euler) and sheds this step's
    /// Kutta row as the newest free row. No-op for the wake in steady mode.
    void acceptStep(const StepResult& result, Real dt, const WakeVelocityFunction& wakeVelocity);

    /// Number of free (convected) wake rows currently kept as panels.
    int wakeRowCount() const { return static_cast<int>(rowMu_.size()); }
    /// Number of trailing-edge segments (wake panels per row).
    int wakeSegmentCount() const { return static_cast<int>(te_.size()); }
    /// Geometry (m, inertial) of free wake panel (row, segment); row 0 is the newest, its
    /// upstream edge is the end of the body-fixed Kutta row.
    PanelShape wakePanel(int row, int segment) const;
    /// Strength of free wake panel (row, segment), m²/s.
    Real wakeMu(int row, int segment) const { return rowMu_[row][segment]; }

    /// Converts the free wake rows older than the newest `rowsToKeep` into vortex particles
    /// and removes them from the panel wake.
    ///
    /// Hess's equivalence: a doublet panel μ is a vortex ring of circulation −μ on its edges
    /// (node order). Each edge becomes one particle at the edge midpoint with α = Γ l (l the
    /// edge vector), which keeps both the total vorticity and the position of the vortex lines
    /// (a particle at the panel centre would carry Σ Γ l = 0 for a closed ring and lose the
    /// shed vorticity). Edges shared by two converted panels (between neighbouring segments or
    /// between neighbouring converted rows) give a single particle with the net circulation;
    /// the edge shared with the oldest remaining panel row gives a particle carrying only the
    /// converted ring's part, so panels + particles represent the same vorticity as before.
    /// Zero-strength edges are skipped. `coreSize` (m) > 0 sets every ε; ≤ 0 uses the edge
    /// length. With `includeImage` the mirror image (x, −y, z), α → (−αx, αy, −αz) is appended
    /// for symmetric bodies.
    ///
    /// The accepted μ of the last steps (the history ∂μ/∂t is taken from) lose the converted
    /// rows' potential at the collocation points: μ is the total perturbation potential on the
    /// surface, and once the rows are particles their field reaches the panels as an external
    /// velocity instead, so the next solve's μ lacks that potential. Left in the history, the
    /// drop would read as ∂μ/∂t = −φ_row/Δt in the Bernoulli pressure, every step. Each past μ
    /// loses the rows' potential as they were when it was solved (at the last accepted step a
    /// row was one row younger, the newest row then the Kutta row), so the rows' own motion
    /// leaves ∂μ/∂t too: from then on the particles' external velocity in the pressure's
    /// reference velocity accounts for it (the first-order part of their potential's rate for a
    /// wake carried by the free stream).
    ///
    /// `maxSpacing` (m, 0 = none): an edge longer than this becomes n = ⌈length / maxSpacing⌉
    /// particles spread evenly along it, each with 1/n of its Γ l. A particle of core ε stands for
    /// a piece of filament about ε long; an edge much longer than that (a row shed while the
    /// trailing edge sweeps fast across the flow, or stretched in the panel wake) becomes a string
    /// of blobs that no longer overlap, and such a sheet is unstable under its own stretching.
    /// Σα and the linear impulse ½Σ x × α are the same as with one particle per edge.
    WakeParticles convertOldestWakeRows(int rowsToKeep, Real coreSize, bool includeImage, Real maxSpacing = 0.0);

    /// The body sources and doublets, the Kutta row and the free wake of the last solve() as a
    /// velocity field (mirror images included for a symmetric body), for evaluating it at many
    /// points; a snapshot: later solves do not change it.
    PanelField field() const;

    /// Velocity induced (m/s, inertial; V∞ and particles not included) at `points` (m,
    /// inertial) by the body sources and doublets, the Kutta row and the free wake of the last
    /// solve(), mirror images included. Exact near-field formulas: the doublet part is finite
    /// everywhere (edges regularised by edgeCoreRadius), the source part has a logarithmic
    /// singularity on panel edges and the normal component jumps by σ across a panel; inside
    /// the body the induced velocity is ≈ 0 (Dirichlet formulation). Points exactly on a panel
    /// get the average of the two sides in the normal direction.
    void inducedVelocity(std::span<const Vec3> points, std::span<Vec3> velocity) const;

    /// Gradient of inducedVelocity() at `points` (m, inertial): gradient[k][3a + b] = ∂u_a/∂x_b,
    /// 1/s, by central differences with step `step` (m; ≤ 0 means 1e-4 × the body size), so
    /// the error is O(step²) for points farther than a few steps from every panel and wake
    /// edge; closer points mix both sides of a sheet and should not be used.
    void inducedVelocityGradient(std::span<const Vec3> points,
                                 std::span<std::array<Real, 9>> gradient,
                                 Real step) const;

    /// Moment (N·m, inertial) about `point` (m) of the panel forces of `result`; with
    /// `includeImage` the mirrored half is added for symmetric bodies.
    Vec3 moment(const StepResult& result, const Vec3& point, bool includeImage) const;

    /// LU factorisations computed so far.
    int factorizationCount() const { return factorizations_; }
    /// Influence-matrix assemblies computed so far.
    int assemblyCount() const { return assemblies_; }

  private:
    void updateGeometry();
    bool movedRigidly() const;
    void assemble();
    void buildKuttaRow(const Eigen::Matrix3d& rotation,
                       Real length,
                       std::vector<PanelShape>& row) const;
    Real kuttaLength(const StepInput& input) const;
    std::vector<Vec3> kuttaEndLine(const Eigen::Matrix3d& rotation, Real length) const;
    void foldKutta(Eigen::MatrixXd& A, const Eigen::MatrixXd& C) const;
    /// Potential at x of a unit doublet on p and, for a symmetric body, on its mirror image.
    Real doubletPotentialWithImage(const PanelShape& p, const Vec3& x) const;
    /// Subtracts the potential of free wake rows [firstRow, endRow) from every accepted μ kept
    /// for ∂μ/∂t, each with the rows and collocation points it was solved with (see
    /// convertOldestWakeRows).
    void removeFromMuHistory(int firstRow, int endRow);
    void surfaceGradient(const std::vector<Real>& mu, std::vector<Vec3>& grad) const;

    PanelOptions opt_;
    bool symmetric_ = false;
    std::vector<std::array<int, 4>> panels_;
    std::vector<Vec3> nodes_;
    std::vector<Vec3> referenceNodes_;  // node positions at construction
    std::vector<Vec3> assembledNodes_;  // node positions of the last assembly (body frame)
    std::vector<PanelShape> shapes_;
    std::vector<Real> cx_, cy_, cz_, nx_, ny_, nz_, area_;  // SoA copies for the loops
    Real bodySize_ = 0.0;
    EdgeAdjacency adjacency_;
    std::vector<geometry::TrailingEdgeSegment> te_;
    std::vector<std::array<int, 2>> teStation_;  // per segment: wake stations (a, b)
    std::vector<int> stationNode_;               // per wake station: mesh node
    std::vector<char> teNeighbour_;              // per (panel, edge): 1 if the edge is a Kutta edge

    Eigen::MatrixXd Abody_;  // doublet influence of the body panels
    Eigen::MatrixXd B_;      // source influence
    Eigen::MatrixXd C_;      // Kutta row influence per segment
    Eigen::MatrixXd A_;      // Abody_ with the Kutta row folded in
    Real assembledKuttaLength_ = -1.0;
    LuFactorization lu_;
    bool luMatchesA_ = false;
    int factorizations_ = 0;
    int assemblies_ = 0;

    Eigen::Matrix3d rotation_ = Eigen::Matrix3d::Identity();  // current best-fit rotation
    Real lastKuttaLength_ = 0.0;
    std::vector<std::vector<Vec3>> freeLines_;  // downstream edge of free row k, per station
    std::vector<std::vector<Real>> rowMu_;      // strength of free row k, per segment
    std::vector<Real> kuttaMu_;                 // last solve's Kutta strengths
    std::vector<Real> mu_, sigma_;              // last solve's strengths
    std::vector<std::vector<Real>> muHistory_;  // accepted μ, newest first (≤ 2)
    std::vector<Real> dtHistory_;               // accepted Δt, newest first
    /// The wake and collocation points each muHistory_ entry was solved with: the Kutta row
    /// (entry 0) and the free rows, so a row's potential can later be taken out of that μ.
    struct WakeState {
        std::vector<Vec3> collocation;
        std::vector<std::vector<PanelShape>> rows;
    };
    std::vector<WakeState> wakeHistory_;  // newest first, alongside muHistory_
};

}  // namespace mantafsi::panel
