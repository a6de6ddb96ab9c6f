#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "mantafsi/core/Real.hpp"
#include "mantafsi/snapshot/Vec3.hpp"

/// The engine's case model: plain structs filled from a validated case document by the one
/// parser in server/caseio. The engine never sees JSON. SI units, inertial frame of SPEC §2
/// (x downstream, y spanwise with the right fin at +y, z up) unless a field says otherwise.
namespace mantafsi::model {

/// A symmetric NACA 4-digit section at a spanwise station.
struct Section {
    Real station = 0.0;       ///< Spanwise station y/b (manta: b = semi-span) or y/semiSpan (wing), in [0, 1].
    Real thickness = 0.12;    ///< Maximum thickness over chord (NACA00tt → tt/100).
};

/// An airfoil of a section table: a NACA 4-digit code or coordinates (x/c, z/c) of its two
/// surfaces. Coordinates are taken as given in the section's own frame: x/c from the leading
/// edge (0) to the trailing edge (1), z/c up; the mesher resamples them at its chord fractions.
struct Airfoil {
    std::string name;                         ///< Name the stations refer to.
    std::string naca;                         ///< Four digits (e.g. "2412"); empty when coordinates are given.
    std::vector<std::array<Real, 2>> upper;   ///< Upper surface (x/c, z/c), x/c ascending from 0 to 1.
    std::vector<std::array<Real, 2>> lower;   ///< Lower surface (x/c, z/c), x/c ascending from 0 to 1.
};

/// A spanwise station of a section table (geometry kind Sections), right half (y ≥ 0).
struct SectionStation {
    Real y = 0.0;          ///< Spanwise position, m.
    Real x = 0.0;          ///< Leading-edge x, m.
    Real z = 0.0;          ///< Leading-edge z, m.
    Real chord = 1.0;      ///< Chord, m (along x before twist).
    Real twist = 0.0;      ///< Rotation about the spanwise axis through the twist axis, rad; positive raises the leading edge.
    int airfoil = -1;      ///< Index into Geometry::airfoils; −1 = blended linearly in y between the nearest stations that have one.
};

/// The part of the span between two consecutive stations and how it is meshed.
struct SpanRegion {
    enum class Spacing { Uniform, Cosine, CosineInboard, CosineOutboard };
    int panels = 1;                    ///< Spanwise panel strips in the region (one half).
    Spacing spacing = Spacing::Uniform;///< Strip spacing: cosine clusters at both ends, *Inboard / *Outboard at one.
    bool body = false;                 ///< Panels of this region move rigidly with the body (regions from the root only).
};

/// Surface geometry and its panel mesh.
struct Geometry {
    enum class Kind { MantaPlanform, RectangularWing, Sections, Mesh };
    Kind kind = Kind::MantaPlanform;
    Real span = 3.2;               ///< Tip-to-tip span S, m (manta). For the wing: 2 × semi-span.
    Real rootChord = 1.6;          ///< Root chord c, m (manta planform normalisation; wing chord).
    Real bodyStation = 0.176;      ///< Manta: y/b of the body–fin junction; panels inboard are rigid.
    std::vector<Section> sections; ///< Thickness stations, ascending in station; linear in between.
    int chordwisePanels = 15;      ///< N_x panels per surface (upper and lower) along the chord.
    int spanwisePanels = 40;       ///< N_y panels tip to tip (the half model meshes N_y / 2).
    bool symmetryPlane = true;     ///< Mesh the half y ≥ 0 and mirror it about y = 0.
    Real chordwiseClustering = 1.0;///< 1 = cosine spacing toward leading and trailing edge, 0 = uniform.
    /// Kind Sections: stations ascending in y from the root (y = 0) to the tip; the tip station's
    /// section is closed to zero thickness. span = 2 × the tip's y, rootChord = the root's chord,
    /// bodyStation = y/b of the outboard end of the body regions (0 when there are none), and
    /// spanwisePanels = 2 × the regions' panels.
    std::vector<SectionStation> stations;
    Real twistAxis = 0.25;             ///< Kind Sections: chord fraction of the axis the stations' twist turns about.
    std::vector<SpanRegion> regions;   ///< Kind Sections: one per pair of consecutive stations.
    std::vector<Airfoil> airfoils;     ///< Kind Sections: the airfoils the stations refer to.
    /// Kind Mesh: an imported structured surface of the right half, row by row from the root
    /// (y = 0) to the tip: gridPoints[k + ringPoints × j], m, k = 0 at the trailing edge, then
    /// along the lower surface to the leading edge (k = ringPoints / 2) and back over the upper
    /// one; the tip row is closed (point k on point ringPoints − k). Checked by
    /// geometry::checkWingGrid. chordwisePanels = ringPoints / 2, spanwisePanels = 2 × (rows − 1).
    std::vector<Vec3> gridPoints;
    int ringPoints = 0;                ///< Kind Mesh: points around each section (the closing point not repeated).
};

/// Linear-elastic isotropic material.
struct Material {
    std::string name;
    Real youngsModulus = 0.0; ///< E, Pa (before the case's stiffness factor K_e is applied).
    Real poissonRatio = 0.3;  ///< ν, dimensionless.
    Real density = 0.0;       ///< ρ, kg/m³ (ignored by a beam whose mass is given).
    /// Rayleigh damping of this material's elements, C_e = α M_e + β K_e: a mode of circular
    /// frequency ω whose energy lies in the material decays with ζ = α/(2ω) + β ω/2.
    Real rayleighAlpha = 0.0; ///< α, mass-proportional, 1/s.
    Real rayleighBeta = 0.0;  ///< β, stiffness-proportional (Kelvin–Voigt retardation time), s.
};

/// A structural node: position at t = 0, m, inertial frame (the right half when mirrored).
struct Node {
    int id = 0;
    Vec3 position;
};

/// A beam (or cable) running through a chain of nodes with one rectangular section.
struct Beam {
    enum class Element { CoRotationalBeam, AncfCable };
    int id = 0;
    std::vector<int> nodes;       ///< Node ids along the beam, ≥ 2; one element between consecutive nodes.
    Element element = Element::CoRotationalBeam;
    Real width = 0.0;             ///< Section width w, m (along the reference vector's normal in-plane axis).
    Real height = 0.0;            ///< Section height h, m (along the reference vector).
    std::string material;         ///< Material name.
    std::optional<Real> mass;     ///< Total mass, kg; when set, the density follows from mass / (w h L).
    Vec3 referenceVector{0.0, 0.0, 1.0}; ///< Direction of the section's height axis (orthogonalised to the axis).
};

/// A layer carried by a plate's nodes (the cast rubber of a wing around its stiffener plate): shells
/// of its own material on the plate's grid, symmetric about the plate's mid-plane, so that their
/// bending stiffness, mass and damping add to the plate's.
struct PlateLayer {
    std::string material;
    Real thickness = 0.0;              ///< Equivalent bending thickness h_b, m: E h_b³ / (12 (1 − ν²)) per width.
    std::optional<Real> massPerArea;   ///< kg/m² of planform; when set, the layer's density is massPerArea / h_b.
};

/// A rectangular ANCF-shell plate (the validation wing).
struct Plate {
    Vec3 origin;                  ///< Leading-edge root corner, m.
    Real chord = 0.1;             ///< Extent along x, m.
    Real span = 0.3;              ///< Extent along y, m.
    Real thickness = 0.001;       ///< m.
    std::string material;
    int chordwiseElements = 4;
    int spanwiseElements = 8;
    std::vector<PlateLayer> layers;    ///< Further layers on the same nodes (none by default).
};

/// Rigid body (the manta's central body).
struct RigidBody {
    std::string name = "body";
    Real mass = 1000.0;                 ///< kg.
    Vec3 centreOfMass;                  ///< m.
    Vec3 principalInertia{1.0, 1.0, 1.0};///< kg m², about the centre of mass, body axes = x, y, z at t = 0.
};

/// A joint between two structural parts. Part names: "ground", a rigid body name, or "node:<id>".
struct Joint {
    enum class Type { Clamp, Spherical, Revolute, Weld };
    Type type = Type::Weld;
    std::string partA;
    std::string partB;
    Vec3 axis{1.0, 0.0, 0.0};           ///< Revolute axis (unit), inertial frame at t = 0.
};

/// Motor imposing the flapping angle φ(t) of the fin about an axis through a node, relative to the body.
struct Motor {
    int node = 1;                       ///< Spar root node id.
    Vec3 axis{1.0, 0.0, 0.0};           ///< Rotation axis (unit).
    std::string body = "body";          ///< Rigid body the motor is mounted on.
};

/// Structural model.
struct Structure {
    std::vector<Material> materials;
    std::vector<Node> nodes;
    std::vector<Beam> beams;
    std::vector<Plate> plates;
    std::vector<RigidBody> rigidBodies;
    std::vector<Joint> joints;
    std::optional<Motor> motor;
    enum class BodyFreedom { Fixed, FreeZ };
    BodyFreedom bodyFreedom = BodyFreedom::Fixed; ///< Body clamped, or free to translate in z only.
    bool rigid = false;                 ///< Prescribed rigid motion of the fins (reference run), no structural solve.
    Real stiffnessFactor = 1.0;         ///< K_e: multiplies every Young's modulus.
    Real finMassScale = 1.0;            ///< Multiplies the density (mass) of every flexible element.
    Real bodyMassScale = 1.0;           ///< Multiplies the rigid bodies' mass and inertia.
    int interfacePoints = 80;           ///< Structural interface points for the RBF mapping.
    /// Where the part of the mapped fluid load in the fins' plane goes: on the skeleton's points
    /// (as mapped), or to the motor's node as by a skin stiff in its plane (statically equivalent).
    enum class InPlaneLoads { Skeleton, Root };
    InPlaneLoads inPlaneLoads = InPlaneLoads::Skeleton;
    /// RBF support radius as a fraction of the diagonal of the interface points' bounding box.
    Real mappingSupport = 0.75;
    Real rayleighAlpha = 0.0;           ///< Mass-proportional damping of the whole model (rigid bodies too), 1/s.
    Real rayleighBeta = 0.0;            ///< Stiffness-proportional damping of the whole model, s.
    Vec3 gravity{0.0, 0.0, 0.0};        ///< m/s²; off by default (neutral buoyancy).
};

/// Flapping and heave laws (SPEC §6).
struct Motion {
    enum class Startup { Reference, FromRest, None };
    Real amplitude = 0.5235987755982988;///< φ₀, rad.
    Real frequency = 0.5;               ///< f, Hz.
    Real waveform = 0.0;                ///< K_s: < 0 triangle-like, 0 sine, > 0 square-like.
    Startup startup = Startup::Reference;///< SPEC §6 logistic factor, or a variant from rest, or none.
    Real heaveAmplitude = 0.0;          ///< a_root, m (validation wing: s = a cos ωt).
    enum class Kind { Flap, Heave, Static };
    Kind kind = Kind::Flap;             ///< Flap: motor angle φ(t); Heave: root heave s(t); Static: no motion.
};

/// Free stream and fluid properties.
struct Flow {
    Vec3 freeStream{1.0, 0.0, 0.0};     ///< U∞, m/s.
    Real density = 1000.0;              ///< ρ, kg/m³.
    Real kinematicViscosity = 1.0e-6;   ///< ν, m²/s.
    Real ambientPressure = 101325.0;    ///< p∞, absolute static pressure far from the robot, Pa.
    Real vapourPressure = 2339.0;       ///< p_v, the water's vapour pressure, Pa.
    /// Hold the pressure at p_v where potential flow puts it lower (else only reported).
    bool floorAtVapourPressure = false;
};

/// Vortex-particle wake parameters.
struct Particles {
    enum class Stretching { Transposed, Classic };
    enum class Diffusion { Pse, CoreSpreading, None };
    enum class Formulation { Classic, Reformulated };
    Real coreSizeFactor = 1.5;          ///< Core ε as a multiple of the shed row's mean panel edge, dimensionless.
    /// Largest spacing of the particles born along one wake-panel edge, in mean trailing-edge
    /// spacings (0 = one particle per edge): longer edges are split (PanelSolver::convertOldestWakeRows).
    Real shedSpacing = 0.0;
    /// Particle sub-stepping limit: Δt_sub · max ‖∇u‖ ≤ this (0 = one particle step per time
    /// step); see vortex::VortexSolverOptions::maxGradientStep.
    Real maxGradientStep = 0.0;
    /// Coefficient C_d of the subfilter-scale stretching model (0 = off); see
    /// vortex::SubfilterScaleOptions.
    Real subfilterScale = 0.0;
    Stretching stretching = Stretching::Transposed;
    Diffusion diffusion = Diffusion::Pse;
    Formulation formulation = Formulation::Classic;  ///< Strength and core evolution (vortex::ParticleFormulation).
    Real divergenceRelaxation = 0.0;    ///< Pedrizzetti relaxation: fraction a step towards curl u (0 = off).
    int maxParticles = 200000;          ///< Hard cap: the run fails beyond it.
    Real strengthFloor = 1.0e-12;       ///< Particles with |α| below this (m³/s) are removed.
    Vec3 boxMin{-5.0, -10.0, -10.0};    ///< Removal box, m (relative to the body at t = 0).
    Vec3 boxMax{50.0, 10.0, 10.0};      ///< m.
    int wakePanelRows = 0;              ///< Doublet-panel rows kept behind the edge before conversion; 0 = auto.
    /// Redistribution onto a lattice away from the body (vortex/Remesh.hpp).
    struct Remesh {
        int interval = 5;       ///< Every this many steps; 0 = never.
        Real spacing = 1.0;     ///< Lattice spacing / median core size.
        Real threshold = 1e-4;  ///< Drop lattice particles below this fraction of the strongest.
        Real standoff = 8.0;    ///< Untouched band around body and fresh particles, median cores.
    } remesh;
};

/// Fast-summation accuracy controls.
struct FastSummation {
    enum class Method { Auto, Direct, Multipole };
    Method method = Method::Auto;
    int order = 9;                      ///< Expansion order p.
    Real openingAngle = 0.5;            ///< θ, multipole acceptance criterion, dimensionless.
    int leafSize = 64;                  ///< Maximum particles per leaf.
};

/// Partitioned-coupling controls (SPEC §5).
struct Coupling {
    enum class Scheme { Explicit, GaussSeidel, Aitken, IqnIls, IqnImvj };
    enum class OnNonConvergence { Warn, Fail };
    Scheme scheme = Scheme::Aitken;
    Real tolerance = 1.0e-4;            ///< ε_FSI on the relative residual ‖r‖ / max(‖d‖, reference length · 1e-3).
    int maxIterations = 30;
    Real omega0 = 0.1;                  ///< First-iteration relaxation (Aitken), or the constant factor.
    Real omegaMax = 1.0;                ///< Cap on |ω|.
    int iqnReuseSteps = 8;              ///< Past time steps reused by IQN-ILS.
    Real iqnFilter = 1.0e-8;            ///< QR filter threshold (relative).
    /// Interface added-mass preconditioner: factor on the strip-theory added mass the
    /// structure's trial steps carry (0 = off). Changes the iterations, not the solution.
    Real addedMass = 0.0;
    OnNonConvergence onNonConvergence = OnNonConvergence::Warn;
};

/// Numerical parameters.
struct Numerics {
    Real timeStep = 0.02;               ///< Δt, s.
    std::optional<Real> endTime;        ///< s; either this or `cycles`.
    std::optional<Real> cycles;         ///< Number of flapping cycles, end time = cycles / f.
    /// Run on, cycle by cycle, until two successive cycles' C_T and input power agree.
    struct UntilPeriodic {
        Real tolerance = 0.01;  ///< Largest relative change, –.
        int maxCycles = 20;     ///< Cycles after which the run ends regardless.
    };
    /// When set, `cycles` is the least the run does and maxCycles / f its end time.
    std::optional<UntilPeriodic> untilPeriodic;
    /// A static case runs on, chord of travel by chord of travel, until its force settles: the
    /// mean force over one chord of travel (root chord / |V∞|) differs from the one before by at
    /// most `tolerance` of its magnitude in `chords` successive comparisons.
    struct UntilSteady {
        Real tolerance = 0.005;  ///< Largest relative change per chord of travel, –.
        int chords = 3;          ///< Successive comparisons that must each pass.
        Real maxTime = 20.0;     ///< s; the run ends there, steady or not.
    };
    /// When set, `endTime` is the least the run does and maxTime its end time.
    std::optional<UntilSteady> untilSteady;
    Particles particles;
    FastSummation fastSummation;
    Coupling coupling;
    /// Backward-difference order of ∂μ/∂t in the unsteady Bernoulli pressure: 1 or 2.
    int pressureTimeDerivativeOrder = 2;
    Real hhtAlpha = -0.3;               ///< HHT α in [−1/3, 0].
    int newtonMaxIterations = 50;
    Real newtonTolerance = 1.0e-8;      ///< Weighted residual / increment tolerance, dimensionless.
    int threads = 0;                    ///< Solver threads, 0 = all cores.
};

/// A point whose displacement history is recorded.
struct TrackedPoint {
    std::string name;
    int node = 0;                       ///< Structural node id.
};

/// An image to render at every snapshot time.
struct ImageRequest {
    std::string name;
    std::string view = "iso";           ///< side, top, back or iso.
    std::vector<std::string> layers;    ///< body, particles, q, slice.
    std::optional<Real> q;              ///< Q-criterion iso-value, 1/s²; empty = from the field.
    int width = 1024;
    int height = 768;
};

/// What the run writes.
struct Outputs {
    std::vector<TrackedPoint> trackedPoints;
    std::vector<Real> snapshotTimes;    ///< s.
    bool snapshotAtEnd = false;         ///< Also a snapshot at the run's last step.
    std::vector<ImageRequest> images;
    bool vtk = true;                    ///< Write ParaView files at every snapshot.
    Real qGridSpacing = 0.0;            ///< m; 0 = chosen from the core size.
};

/// Number of time steps of size `timeStep` covering `endTime` (the last step may end slightly
/// past it; ratios within 1e-4 of an integer round to it).
long stepsFor(Real endTime, Real timeStep);

/// A complete case.
struct Case {
    std::string name;
    std::string description;
    Geometry geometry;
    Structure structure;
    Motion motion;
    Flow flow;
    Numerics numerics;
    Outputs outputs;

    /// Simulated end time, s (from endTime or cycles / f).
    Real endTime() const;
    /// Number of time steps, rounded up.
    long stepCount() const;
    /// Total panel count 2 N_x N_y (both halves).
    long panelCount() const { return 2L * geometry.chordwisePanels * geometry.spanwisePanels; }
};

}  // namespace mantafsi::model
