#include "mantafsi/coupling/CoupledSimulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "mantafsi/core/Error.hpp"
#include "mantafsi/coupling/InterfaceSetup.hpp"
#include "mantafsi/coupling/MotionLaws.hpp"
#include "mantafsi/coupling/StructureBuilder.hpp"
#include "mantafsi/geometry/LiftingSurface.hpp"
#include "mantafsi/interface/BeamInterfacePoints.hpp"
#include "mantafsi/interface/FixedPointCoupling.hpp"
#include "mantafsi/interface/RbfMapping.hpp"
#include "mantafsi/panel/PanelSolver.hpp"
#include "mantafsi/snapshot/NarrowBandSampler.hpp"
#include "mantafsi/vortex/Remesh.hpp"
#include "mantafsi/vortex/VortexSolver.hpp"

namespace mantafsi::coupling {

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

CouplingSettings couplingSettings(const model::Case& c) {
    const auto& m = c.numerics.coupling;
    CouplingSettings s;
    switch (m.scheme) {
        case model::Coupling::Scheme::Explicit: s.scheme = CouplingScheme::Explicit; break;
        case model::Coupling::Scheme::GaussSeidel: s.scheme = CouplingScheme::ConstantRelaxation; break;
        case model::Coupling::Scheme::Aitken: s.scheme = CouplingScheme::Aitken; break;
        case model::Coupling::Scheme::IqnIls: s.scheme = CouplingScheme::IqnIls; break;
        case model::Coupling::Scheme::IqnImvj: s.scheme = CouplingScheme::IqnImvj; break;
    }
    s.omega0 = m.omega0;
    s.omegaMax = m.omegaMax;
    s.relativeTolerance = m.tolerance;
    // Converged also when the residual is below tolerance × 1e-3 root chords: at the start of
    // a run the displacements are near zero and a relative test alone could never be met.
    s.absoluteTolerance = m.tolerance * 1e-3 * c.geometry.rootChord;
    s.maxIterations = m.maxIterations;
    s.policy = m.onNonConvergence == model::Coupling::OnNonConvergence::Fail ? NonConvergencePolicy::Fail
                                                                              : NonConvergencePolicy::Warn;
    s.reuseSteps = m.iqnReuseSteps;
    s.qrFilter = m.iqnFilter;
    return s;
}

/// Redistributes the wake particles outside the box around the body's fluid nodes and the
/// particles just shed (grown by the standoff) onto a lattice of the case's spacing; both in
/// units of the particles' median core.
vortex::RemeshReport remeshFarWake(vortex::ParticleSet& particles,
                                   const std::vector<Vec3>& body,
                                   const vortex::ParticleSet& fresh,
                                   const model::Particles::Remesh& rm) {
    if (particles.size() == 0) return {};
    const Real core = particles.medianCore();
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    const auto grow = [&](const Vec3& p) {
        for (int d = 0; d < 3; ++d) {
            lo[d] = std::min(lo[d], p[d]);
            hi[d] = std::max(hi[d], p[d]);
        }
    };
    for (const Vec3& p : body)
        grow(p);
    for (std::size_t k = 0; k < fresh.size(); ++k)
        grow(fresh.position(k));
    const Real margin = rm.standoff * core;
    vortex::RemeshOptions o;
    o.spacing = rm.spacing * core;
    o.threshold = rm.threshold;
    o.keepMin = lo - Vec3{margin, margin, margin};
    o.keepMax = hi + Vec3{margin, margin, margin};
    return vortex::remesh(particles, o);
}

vortex::VortexSolverOptions vortexOptions(const model::Case& c) {
    const auto& p = c.numerics.particles;
    vortex::VortexSolverOptions o;
    o.stretching = p.stretching == model::Particles::Stretching::Classic ? vortex::StretchingScheme::Classic
                                                                          : vortex::StretchingScheme::Transposed;
    o.formulation = p.formulation == model::Particles::Formulation::Reformulated ? vortex::ParticleFormulation::Reformulated
                                                                                 : vortex::ParticleFormulation::Classic;
    o.viscosity = p.diffusion == model::Particles::Diffusion::Pse ? c.flow.kinematicViscosity : 0.0;
    o.maxGradientStep = p.maxGradientStep;
    o.subfilterScale.coefficient = p.subfilterScale;
    // Divergence relaxation: the case gives the factor per step (f Δt); the solver takes a rate.
    o.relaxationFactor = p.divergenceRelaxation / c.numerics.timeStep;
    o.removeOutsideBox = true;
    o.boxMin = p.boxMin;
    o.boxMax = p.boxMax;
    o.strengthFloor = p.strengthFloor;
    o.particleCap = static_cast<std::size_t>(p.maxParticles);
    const auto& f = c.numerics.fastSummation;
    o.fast.order = f.order;
    o.fast.theta = f.openingAngle;
    o.fast.leafSize = f.leafSize;
    if (f.method == model::FastSummation::Method::Direct) o.fast.directBelowPairs = 1e300;
    if (f.method == model::FastSummation::Method::Multipole) o.fast.directBelowPairs = 0.0;
    return o;
}

/// Fields the particles induce at `points` (structure-of-arrays copy for the vortex module).
vortex::FieldSamples particleField(vortex::VortexSolver& wake, std::span<const Vec3> points, const vortex::FieldRequest& request) {
    std::vector<Real> x, y, z;
    x.reserve(points.size());
    y.reserve(points.size());
    z.reserve(points.size());
    for (const auto& p : points) {
        x.push_back(p.x);
        y.push_back(p.y);
        z.push_back(p.z);
    }
    vortex::FieldSamples out;
    wake.evaluate({x.data(), y.data(), z.data(), x.size()}, request, out);
    return out;
}

}  // namespace

struct CoupledSimulation::Impl {
    model::Case kase;
    MotionLaws laws;
    geometry::LiftingSurface surface;
    std::optional<panel::PanelSolver> panels;
    mutable vortex::VortexSolver wake;  // evaluate() uses work buffers, also for const snapshots
    BuiltStructure structure;
    RunReference ref;

    // Fluid nodes: the flexible ones follow the RBF mapping, the others the rigid body.
    std::vector<int> finNodes, bodyNodes;
    std::vector<Vec3> nodes0;  // reference fluid node positions

    // Structural interface: beam points, then plate nodes, then body points.
    std::vector<InterfaceNode> beamNodes;
    int rootBeamNode = -1;  // structure.inPlaneLoads root: the motor's node in beamNodes, else -1
    std::vector<structure::NodeId> plateNodes;
    BeamInterfacePoints beamLayout;
    std::vector<Vec3> bodyPoints0;
    std::vector<Vec3> sources0;  // all interface points, reference
    std::optional<RbfMapping> mapping;
    std::optional<FixedPointCoupling> coupling;

    // State.
    long step = 0;
    double time = 0.0;
    std::vector<Vec3> nodesNow;                 // fluid nodes of the accepted step
    std::vector<Vec3> centroidsNow, centroidsPrev;
    panel::StepResult lastResult;
    bool haveResult = false;
    StepRecord record;
    std::vector<NodeFrame> stepFrames;  // beam-node frames of the last accepted state (load reduction)
    std::vector<Vec3> trackedZ0;
    std::vector<structure::NodeId> trackedNodes;
    std::vector<double> ribPitch0;
    double heaveNow = 0.0;
    // Prescribed rigid run (structure.rigid): the fins turn by the motor angle about its axis.
    bool rigid = false;
    structure::Quaternion rigidTurn;  // fin rotation at the current step
    Vec3 motorPivot, motorAxis{1.0, 0.0, 0.0};

    explicit Impl(const model::Case& c)
        : kase(c), laws(c.motion), surface(geometry::buildLiftingSurface(c.geometry)), wake(vortexOptions(c)),
          structure(buildStructure(c, [this](double t) { return laws.flapping(t).value; })) {
        panel::PanelOptions po;
        po.density = c.flow.density;
        po.timeDerivativeOrder = c.numerics.pressureTimeDerivativeOrder;
        po.wakeDirection = normalized(c.flow.freeStream);
        po.vapourGaugePressure = c.flow.vapourPressure - c.flow.ambientPressure;
        po.floorAtVapourPressure = c.flow.floorAtVapourPressure;
        // The panel wake's edges act on the particles, which are Gaussian blobs of core ε: the
        // same smoothing length on the doublet edges keeps a particle passing close to an edge
        // from being flung away by the edge's 1/r singularity.
        po.edgeCoreRadius = std::max(po.edgeCoreRadius, 0.5 * c.numerics.particles.coreSizeFactor * meanTrailingEdgeSpacing(surface.mesh.nodes));
        panels.emplace(surface.mesh, po);

        nodes0 = surface.mesh.nodes;
        nodesNow = nodes0;
        buildInterface();
        buildNodeCheck();
        buildSectionThickness();
        rigid = c.structure.rigid;
        if (rigid && c.structure.motor) {
            motorAxis = c.structure.motor->axis;
            motorPivot = structure.system.motion(structure.nodeOf.at(c.structure.motor->node)).position;
        }
        if (!rigid && c.numerics.coupling.addedMass > 0.0) buildAddedInertia(c.numerics.coupling.addedMass);
        buildReference();
        for (int p = 0; p < panels->panelCount(); ++p) centroidsNow.push_back(panels->centroid(p));
        centroidsPrev = centroidsNow;
        for (const auto& tp : c.outputs.trackedPoints) {
            trackedNodes.push_back(structure.nodeOf.at(tp.node));
            trackedZ0.push_back(structure.system.motion(trackedNodes.back()).position);
        }
        if (c.outputs.trackedPoints.empty()) {
            // A plate's leading edge, root to tip, is tracked by default (SPEC §8.2 output).
            const double span = structure.plateLeadingEdge.empty() ? 1.0 : 1.0 / std::max<std::size_t>(1, structure.plateLeadingEdge.size() - 1);
            for (std::size_t k = 0; k < structure.plateLeadingEdge.size(); ++k) {
                trackedNodes.push_back(structure.plateLeadingEdge[k]);
                trackedZ0.push_back(structure.system.motion(trackedNodes.back()).position);
                char name[32];
                std::snprintf(name, sizeof name, "LE%.2f", static_cast<double>(k) * span);
                ref.trackedNames.push_back(name);
            }
        }
        for (const auto& rib : structure.ribs) ribPitch0.push_back(ribPitchNow(rib));
    }

    void buildInterface() {
        InterfaceSetup setup = buildInterfaceSetup(kase, surface, structure);
        finNodes = std::move(setup.finNodes);
        bodyNodes = std::move(setup.bodyNodes);
        beamNodes = std::move(setup.beamNodes);
        plateNodes = std::move(setup.plateNodes);
        beamLayout = std::move(setup.beamLayout);
        bodyPoints0 = std::move(setup.bodyPoints);
        sources0 = std::move(setup.sources);
        mapping = std::move(setup.mapping);
        if (kase.structure.inPlaneLoads == model::Structure::InPlaneLoads::Root && kase.structure.motor) {
            for (std::size_t k = 0; k < beamNodes.size(); ++k)
                if (beamNodes[k].caseNodeId == kase.structure.motor->node) rootBeamNode = static_cast<int>(k);
            MANTAFSI_ASSERT(rootBeamNode >= 0, "inPlaneLoads root: the motor's node " << kase.structure.motor->node << " is not a beam node");
        }
        coupling.emplace(static_cast<int>(3 * sources0.size()), couplingSettings(kase));
    }

    // The mapping evaluated at every structural node that carries fluid loads (beam and plate
    // nodes, also those without interface points), to check each step that the surface follows
    // the structure (checkMappedMotion).
    std::vector<structure::NodeId> checkNodes;
    std::vector<Vec3> checkNodes0;
    std::optional<RbfMapping> nodeMapping;
    double largestNodalDisplacement = 0.0;  // m, over the steps so far (checkMappedMotion's scale)

    void buildNodeCheck() {
        for (const auto& in : structure.interfaceNodes) {
            checkNodes.push_back(in.node);
            checkNodes0.push_back(structure.system.motion(in.node).position);
        }
        if (checkNodes.empty()) return;
        RbfMappingOptions mo;
        mo.supportRadius = mapping->supportRadius();
        nodeMapping.emplace(sources0, checkNodes0, mo);
    }

    /// Fails step n with mapping-inconsistent when the mapping of the accepted interface
    /// displacement misses the structure's own motion at its nodes by more than
    /// kMaxMappedMotionError of the largest nodal displacement so far: the surface would then
    /// not follow the skeleton (an interface that cannot carry the motion, found at run time).
    /// The scale is the run's, not the step's: at a stroke reversal the skeleton is nearly back
    /// at rest and only its bending is left, which an interface sized for the stroke may carry
    /// coarsely without the surface being wrong at the scale of the motion.
    double checkMappedMotion(long n) {
        if (!nodeMapping) return 0.0;
        const std::vector<Vec3> h = nodeMapping->mapConsistent(unflatten(rigid ? rigidDisplacement() : structureDisplacement()));
        std::vector<Vec3> u(checkNodes.size());
        for (std::size_t k = 0; k < checkNodes.size(); ++k) {
            const Vec3 x0 = checkNodes0[k];
            u[k] = (rigid ? turnedAboutMotor(x0) : structure.system.motion(checkNodes[k]).position) - x0;
        }
        double error = 0.0, scale = 0.0;
        std::size_t worst = 0;
        for (std::size_t k = 0; k < u.size(); ++k) {
            scale = std::max(scale, norm(u[k]));
            if (norm(h[k] - u[k]) > error) {
                error = norm(h[k] - u[k]);
                worst = k;
            }
        }
        largestNodalDisplacement = std::max(largestNodalDisplacement, scale);
        scale = largestNodalDisplacement;
        // Below a micrometre per metre of chord nothing has moved yet worth comparing.
        if (scale <= 1e-6 * kase.geometry.rootChord) return 0.0;
        const double relative = error / scale;
        if (relative > kMaxMappedMotionError) {
            const Vec3& x0 = checkNodes0[worst];
            std::ostringstream os;
            os << "the surface does not follow the structure: at the structural node resting at (" << x0.x << ", " << x0.y << ", "
               << x0.z << ") m the mapping moves the fluid surface by " << norm(h[worst]) << " m where the node moved "
               << norm(u[worst]) << " m (error " << error << " m, " << 100.0 * relative
               << " % of the largest nodal displacement so far, " << scale << " m; at most " << 100.0 * kMaxMappedMotionError
               << " % is allowed); give more /structure/interfacePoints or a skeleton whose nodes span the surface";
            throw NumericalError(FailureKind::MappingInconsistent, os.str(), n);
        }
        return relative;
    }

    // Nodes carrying the coupling's added inertia, and per node the interface point that sits
    // on it (its position is the node's position).
    std::vector<structure::NodeId> addedNodes;
    std::vector<std::size_t> addedPoint;
    std::vector<Vec3> addedBase;  // node position = base + displacement of that point
    std::vector<double> addedMass;     // kg, along the local normal
    std::vector<Vec3> addedNormalBody; // frame nodes: the rest normal in the node's frame; else zero
    std::vector<char> addedSlopeNormal; // ANCF shell nodes: the transverse slope is the normal

    /// Strip-theory added mass of the fin (a flat plate of local chord c heaving normal to
    /// itself carries ρπc²/4 per unit span, i.e. ρπc/4 per unit planform area), lumped on the
    /// fluid nodes, carried to the structural interface nodes by the mapping's own weights and
    /// put there as a mass m n nᵀ normal to the fin at rest. Translations only: the reference
    /// acceleration of each node is then the Newmark acceleration of its interface point, a
    /// function of the iterated displacement d alone, so the fixed-point map keeps no memory of
    /// earlier iterations and the added term vanishes exactly at convergence.
    void buildAddedInertia(double factor) {
        // The structural points that coincide with nodes: beam node points, plate nodes.
        std::vector<std::size_t> candidates;
        std::vector<structure::NodeId> candidateNode;
        for (std::size_t j = 0; j < beamLayout.points.size(); ++j) {
            if (beamLayout.localY[j] != 0.0 || beamLayout.localZ[j] != 0.0) continue;
            candidates.push_back(j);
            candidateNode.push_back(beamNodes[static_cast<std::size_t>(beamLayout.node[j])].node);
        }
        for (std::size_t k = 0; k < plateNodes.size(); ++k) {
            candidates.push_back(beamLayout.points.size() + k);
            candidateNode.push_back(plateNodes[k]);
        }
        if (candidates.empty()) return;
        // Wetted area per fluid node (a quarter of each adjacent panel) and local chord.
        std::vector<double> area(nodes0.size(), 0.0);
        for (const auto& q : surface.mesh.panels) {
            const Vec3 d1 = nodes0[static_cast<std::size_t>(q[2])] - nodes0[static_cast<std::size_t>(q[0])];
            const Vec3 d2 = nodes0[static_cast<std::size_t>(q[3])] - nodes0[static_cast<std::size_t>(q[1])];
            const double a = 0.5 * norm(cross(d1, d2));
            for (int k = 0; k < 4; ++k) area[static_cast<std::size_t>(q[static_cast<std::size_t>(k)])] += 0.25 * a;
        }
        std::map<long, std::pair<double, double>> chordAt;  // station (1e-6 units) -> min, max x
        const auto stationKey = [this](int i) { return std::lround(surface.nodeStation[static_cast<std::size_t>(i)] * 1e6); };
        std::vector<int> wetted = finNodes;
        const bool freeBody = structure.hasBody && kase.structure.bodyFreedom != model::Structure::BodyFreedom::Fixed;
        if (freeBody) wetted.insert(wetted.end(), bodyNodes.begin(), bodyNodes.end());
        for (int i : wetted) {
            auto it = chordAt.try_emplace(stationKey(i), 1e300, -1e300).first;
            it->second.first = std::min(it->second.first, nodes0[static_cast<std::size_t>(i)].x);
            it->second.second = std::max(it->second.second, nodes0[static_cast<std::size_t>(i)].x);
        }
        const auto nodeMass = [&](int i) {
            const auto& c = chordAt.at(stationKey(i));
            // Both surfaces are meshed: the planform area is half the wetted area.
            return factor * kase.flow.density * std::numbers::pi / 4.0 * std::max(0.0, c.second - c.first) * 0.5 *
                   area[static_cast<std::size_t>(i)];
        };
        double bodyMass = 0.0;  // body panels move with the (rigid, heaving) body
        if (freeBody)
            for (int i : bodyNodes) bodyMass += nodeMass(i);
        // A node whose interface points all move by δ moves fluid node i by w δ through the
        // mapping, w = Σ_p Φ_ip over its points: it carries Σ_i m_i w², the node's diagonal block of
        // the consistent added mass Φᵀ M Φ. Lumping each fluid node on its nearest interface node
        // instead ignored where the wide-support weights actually send a node's motion, and left
        // the manta's outer spar with a fraction of the mass it moves.
        std::vector<std::vector<std::size_t>> pointsOf(candidates.size());
        for (std::size_t k = 0; k < candidates.size(); ++k) {
            if (candidates[k] >= beamLayout.points.size()) {
                pointsOf[k].push_back(candidates[k]);
                continue;
            }
            const int node = beamLayout.node[candidates[k]];
            for (std::size_t p = 0; p < beamLayout.points.size(); ++p)
                if (beamLayout.node[p] == node) pointsOf[k].push_back(p);
        }
        std::vector<double> mass(candidates.size(), 0.0);
        for (std::size_t t = 0; t < finNodes.size(); ++t) {
            const double m = nodeMass(finNodes[t]);
            if (m <= 0.0) continue;
            for (std::size_t k = 0; k < candidates.size(); ++k) {
                double w = 0.0;
                for (std::size_t p : pointsOf[k]) w += mapping->weight(static_cast<int>(t), static_cast<int>(p));
                mass[k] += m * w * w;
            }
        }
        const Vec3 ez{0.0, 0.0, 1.0};  // the fins and the plate lie in z = const at rest
        for (std::size_t k = 0; k < candidates.size(); ++k) {
            if (mass[k] <= 0.0) continue;
            const structure::NodeMotion mo = structure.system.motion(candidateNode[k]);
            const structure::Quaternion& q = mo.orientation;
            addedNodes.push_back(candidateNode[k]);
            addedPoint.push_back(candidates[k]);
            addedBase.push_back(sources0[candidates[k]]);
            addedMass.push_back(mass[k]);
            addedNormalBody.push_back(norm(mo.slope) > 0.0 ? Vec3{} : structure::rotate({q.w, -q.x, -q.y, -q.z}, ez));
            // A shell node's slope is r_z, along the rest normal; a cable node's is its tangent,
            // which says nothing of the normal: its mass stays along e_z.
            addedSlopeNormal.push_back(std::abs(mo.slope.z) > 0.99 * norm(mo.slope) && norm(mo.slope) > 0.0 ? 1 : 0);
        }
        if (freeBody && bodyMass > 0.0 && !bodyPoints0.empty()) {
            // A body free in z: its heave carries the body panels' added mass. Every body point
            // has the body's displacement; the first stands for it. Only its z motion is free,
            // so the body's added mass stays along e_z (a zero normal in the frame marks it).
            addedNodes.push_back(structure.body);
            addedPoint.push_back(beamLayout.points.size() + plateNodes.size());
            addedBase.push_back(structure.bodyPosition0);
            addedMass.push_back(bodyMass);
            addedNormalBody.push_back(Vec3{});
            addedSlopeNormal.push_back(0);
        }
        orientAddedInertia();
    }

    /// Points each node's added mass along the fin's normal in the accepted state: a flapping
    /// fin turns by tens of degrees, and a mass left along the rest normal would leave a
    /// component of the fluid's inertia (m sin θ, hundreds of times the structure's) for the
    /// fixed point to find. Fixed within a step, so the map stays memory-free.
    void orientAddedInertia() {
        for (std::size_t k = 0; k < addedNodes.size(); ++k) {
            const structure::NodeMotion mo = structure.system.motion(addedNodes[k]);
            Vec3 n{0.0, 0.0, 1.0};
            if (addedSlopeNormal[k] != 0) n = mo.slope / norm(mo.slope);
            else if (norm(addedNormalBody[k]) > 0.0) n = structure::rotate(mo.orientation, addedNormalBody[k]);
            structure::Mat6 b{};
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c) b[static_cast<std::size_t>(6 * r + c)] = addedMass[k] * n[r] * n[c];
            structure.system.setAddedInertia(addedNodes[k], b);
        }
    }

    /// Sets the added inertia's reference accelerations for interface displacement d at t.
    void setAddedInertiaReferences(const std::vector<double>& d, double t) {
        for (std::size_t k = 0; k < addedNodes.size(); ++k) {
            const std::size_t j = addedPoint[k];
            const Vec3 x = addedBase[k] + Vec3{d[3 * j], d[3 * j + 1], d[3 * j + 2]};
            const Vec3 a = structure.system.newmarkAcceleration(addedNodes[k], x, t);
            structure.system.setAddedInertiaReference(addedNodes[k], {a.x, a.y, a.z, 0.0, 0.0, 0.0});
        }
    }

    void buildReference() {
        ref.speed = norm(kase.flow.freeStream);
        ref.density = kase.flow.density;
        ref.ambientPressure = kase.flow.ambientPressure;
        ref.vapourPressure = kase.flow.vapourPressure;
        ref.floorAtVapourPressure = kase.flow.floorAtVapourPressure;
        ref.span = surface.span;
        ref.meanChord = surface.meanChord;
        ref.rootChord = kase.geometry.rootChord;
        ref.frequency = kase.motion.frequency;
        ref.driven = kase.motion.kind != model::Motion::Kind::Static;
        for (const auto& tp : kase.outputs.trackedPoints) ref.trackedNames.push_back(tp.name);
        for (const auto& rib : structure.ribs) ref.ribNames.push_back("rib" + std::to_string(rib.beamId));
        ref.panels = static_cast<int>(kase.panelCount());
        ref.wakePanelRows = wakePanelRows();
        ref.interfacePoints = static_cast<int>(sources0.size());
        for (int t = 0; mapping && t < mapping->targetCount(); ++t)
            for (int q = 0; q < mapping->sourceCount(); ++q) ref.mappingMaxWeight = std::max(ref.mappingMaxWeight, std::abs(mapping->weight(t, q)));
    }

    std::vector<NodeFrame> currentFrames() const {
        std::vector<NodeFrame> out;
        out.reserve(beamNodes.size());
        for (const auto& in : beamNodes) {
            const auto m = structure.system.motion(in.node);
            out.push_back({m.position, structure::rotate(m.orientation, in.widthAxis), structure::rotate(m.orientation, in.heightAxis)});
        }
        return out;
    }

    Vec3 bodyDisplacement() const {
        if (!structure.hasBody) return {};
        return structure.system.motion(structure.body).position - structure.bodyPosition0;
    }

    /// The structure's interface displacement d̃ (latest trial, or accepted state).
    std::vector<double> structureDisplacement() const {
        std::vector<Vec3> d;
        if (!beamNodes.empty()) d = interfacePointDisplacements(beamLayout, currentFrames());
        const std::size_t plateStart = d.size();
        for (std::size_t k = 0; k < plateNodes.size(); ++k) {
            d.push_back(structure.system.motion(plateNodes[k]).position - sources0[plateStart + k]);
        }
        const Vec3 body = bodyDisplacement();
        for (std::size_t k = 0; k < bodyPoints0.size(); ++k) d.push_back(body);
        return flatten(d);
    }

    /// Fluid node positions for interface displacement d (and the prescribed heave).
    std::vector<Vec3> fluidNodes(const std::vector<double>& d) const {
        const std::vector<Vec3> dv = unflatten(d);
        const std::vector<Vec3> h = mapping->mapConsistent(dv);
        std::vector<Vec3> x = nodes0;
        const Vec3 lift{0.0, 0.0, heaveNow};
        for (std::size_t k = 0; k < finNodes.size(); ++k) x[static_cast<std::size_t>(finNodes[k])] += h[k] + lift;
        const Vec3 body = bodyPoints0.empty() ? Vec3{} : dv.back();
        for (int i : bodyNodes) x[static_cast<std::size_t>(i)] += body + lift;
        geometry::keepSectionThickness(surface, sectionOffsets, stationMapped, x);
        return x;
    }

    // Per station: whether the mapping moves it (a fin station); the sections' rest offsets
    // from the camber surface, which fluidNodes restores after the mapping (see
    // geometry::keepSectionThickness).
    std::vector<char> stationMapped;
    geometry::SectionOffsets sectionOffsets;

    void buildSectionThickness() {
        std::vector<char> fin(nodes0.size(), 0);
        for (int i : finNodes) fin[static_cast<std::size_t>(i)] = 1;
        for (const auto& section : surface.sectionNodes) stationMapped.push_back(fin[static_cast<std::size_t>(section[0][0])]);
        sectionOffsets = geometry::sectionOffsets(surface, nodes0);
    }

    /// Applies the fluid loads of `r` to the structure (fin nodes through Φᵀ, body nodes directly).
    void applyLoads(const panel::StepResult& r) {
        auto& sys = structure.system;
        sys.clearNodalLoads();
        std::vector<Vec3> nodal(nodes0.size());
        for (int p = 0; p < panels->panelCount(); ++p) {
            const auto& q = surface.mesh.panels[static_cast<std::size_t>(p)];
            const Vec3 f = 0.25 * r.panelForce[static_cast<std::size_t>(p)];
            for (int k = 0; k < 4; ++k) nodal[static_cast<std::size_t>(q[static_cast<std::size_t>(k)])] += f;
        }
        std::vector<Vec3> finForces;
        finForces.reserve(finNodes.size());
        for (int i : finNodes) finForces.push_back(nodal[static_cast<std::size_t>(i)]);
        const std::vector<Vec3> fs = mapping->mapConservative(finForces);

        std::size_t offset = 0;
        if (!beamNodes.empty()) {
            std::vector<Vec3> beamForces(fs.begin(), fs.begin() + static_cast<long>(beamLayout.points.size()));
            // structure.inPlaneLoads root: a skin stiff in its plane takes that part to the root.
            const NodalLoad toRoot = rootBeamNode >= 0 ? takeInPlaneLoads(beamLayout, stepFrames, beamForces, rootBeamNode) : NodalLoad{};
            auto loads = reduceToNodalLoads(beamLayout, stepFrames, beamForces);
            if (rootBeamNode >= 0) {
                loads[static_cast<std::size_t>(rootBeamNode)].force += toRoot.force;
                loads[static_cast<std::size_t>(rootBeamNode)].moment += toRoot.moment;
            }
            for (std::size_t n = 0; n < beamNodes.size(); ++n) {
                sys.setNodalForce(beamNodes[n].node, loads[n].force);
                sys.setNodalMoment(beamNodes[n].node, loads[n].moment);
            }
            offset = beamLayout.points.size();
        }
        for (std::size_t k = 0; k < plateNodes.size(); ++k) sys.setNodalForce(plateNodes[k], fs[offset + k]);
        offset += plateNodes.size();
        if (structure.hasBody) {
            Vec3 body;
            for (std::size_t k = offset; k < fs.size(); ++k) body += fs[k];
            for (int i : bodyNodes) body += nodal[static_cast<std::size_t>(i)];
            sys.setNodalForce(structure.body, body);
        }
    }

    /// Particle-induced velocity at the panel collocation points (particles frozen).
    std::vector<Vec3> particleVelocityAtPanels() {
        std::vector<Vec3> v(static_cast<std::size_t>(panels->panelCount()));
        if (wake.particles().empty()) return v;
        std::vector<Vec3> centroids(v.size());
        for (int p = 0; p < panels->panelCount(); ++p) centroids[static_cast<std::size_t>(p)] = panels->centroid(p);
        const vortex::FieldSamples out = particleField(wake, centroids, vortex::FieldRequest{});
        for (std::size_t p = 0; p < v.size(); ++p) v[p] = {out.velocity[0][p], out.velocity[1][p], out.velocity[2][p]};
        return v;
    }

    /// The wake's speed limit for panel velocities `panelVelocity`: kWakeSpeedFactor × (|V∞| + the
    /// fastest panel), m/s; 0 (no limit) when nothing moves.
    double wakeSpeedLimit(const std::vector<Vec3>& panelVelocity) const {
        double fastest = 0.0;
        for (const Vec3& v : panelVelocity) fastest = std::max(fastest, norm(v));
        return kWakeSpeedFactor * (norm(kase.flow.freeStream) + fastest);
    }

    /// Fails the run with wake-diverged when the particles induce more than the wake's speed limit
    /// at a collocation point: a run-away wake would otherwise load the body with its garbage
    /// (a rigid square stroke ran to the end that way, C_T −2e12, reported successful).
    void checkWakeSpeedAtPanels(const std::vector<Vec3>& external, const std::vector<Vec3>& panelVelocity, long n) const {
        const double limit = wakeSpeedLimit(panelVelocity);
        if (limit <= 0.0) return;
        double fastest = 0.0;
        std::size_t at = 0;
        for (std::size_t p = 0; p < external.size(); ++p) {
            const double v = norm(external[p]);
            if (v > fastest) {
                fastest = v;
                at = p;
            }
        }
        if (!(fastest > limit)) return;
        std::ostringstream os;
        os << "the vortex-particle wake ran away: the particles induce " << fastest << " m/s at panel " << at
           << " (limit " << limit << " m/s = " << kWakeSpeedFactor << " x (|V_inf| + the fastest panel's speed))";
        throw NumericalError(FailureKind::WakeDiverged, os.str(), n);
    }

    /// Velocity of the free stream, the panels and the particles at arbitrary points.
    void totalVelocity(std::span<const Vec3> points, std::span<Vec3> velocity) {
        panels->inducedVelocity(points, velocity);
        if (!wake.particles().empty()) {
            const vortex::FieldSamples out = particleField(wake, points, vortex::FieldRequest{});
            for (std::size_t k = 0; k < points.size(); ++k) velocity[k] += Vec3{out.velocity[0][k], out.velocity[1][k], out.velocity[2][k]};
        }
        for (auto& v : velocity) v += kase.flow.freeStream;
    }

    double ribPitchNow(const RibInfo& rib) const {
        const Vec3 d = nodePosition(rib.tip) - nodePosition(rib.root);
        return std::atan2(-d.z, d.x);
    }

    /// The case's wake panel rows, or (auto) the fewest whose length |V∞| Δt each reaches
    /// kAutoWakePanelCores particle cores behind the edge: particles born closer than a few
    /// cores to the edge misrepresent the shed vorticity's pull on the body (their Gaussian
    /// cores reach over the trailing-edge panels). Measured on heathcote-wing held rigid at
    /// 0.5 Hz, Δt 0.0144 s: η 1.10 / 0.74 / 0.56 / 0.527 / 0.515 with the particles born
    /// 0.11 / 0.34 / 1.0 / 1.5 / 2.1 cores behind the edge; at Δt 0.05 s 0.5115 at 4 cores
    /// against 0.5117 with a wake of panels only.
    int wakePanelRows() const {
        const int rows = kase.numerics.particles.wakePanelRows;
        const double rowLength = norm(kase.flow.freeStream) * kase.numerics.timeStep;
        if (rows > 0 || rowLength <= 0.0) return std::max(rows, 1);
        const double core = kase.numerics.particles.coreSizeFactor * meanTrailingEdgeSpacing(nodes0);
        return std::max(1, static_cast<int>(std::ceil(kAutoWakePanelCores * core / rowLength - 1e-9)));
    }

    /// Mean length of the trailing-edge segments for node positions `x`, m (the spanwise size of
    /// the shed wake panels; 5 % of the root chord for a body without a sharp edge).
    double meanTrailingEdgeSpacing(const std::vector<Vec3>& x) const {
        double sum = 0.0;
        for (const auto& te : surface.mesh.trailingEdge) {
            sum += norm(x[static_cast<std::size_t>(te.nodeB)] - x[static_cast<std::size_t>(te.nodeA)]);
        }
        return surface.mesh.trailingEdge.empty() ? 0.05 * kase.geometry.rootChord : sum / static_cast<double>(surface.mesh.trailingEdge.size());
    }

    /// A rest position turned about the motor axis by this step's angle (rigid run).
    Vec3 turnedAboutMotor(const Vec3& x0) const { return motorPivot + structure::rotate(rigidTurn, x0 - motorPivot); }

    /// Position now of a fin point at rest position x0 in a rigid run.
    Vec3 rigidPosition(const Vec3& x0) const { return turnedAboutMotor(x0) + Vec3{0.0, 0.0, heaveNow}; }

    /// A structural node's position now: its motion, or in a rigid run its rest position carried
    /// by the prescribed motion (the structural model is never stepped).
    Vec3 nodePosition(structure::NodeId node) const {
        const Vec3 x = structure.system.motion(node).position;
        return rigid ? rigidPosition(x) : x;
    }

    /// Interface displacement of a rigid run: the skeleton's points turned about the motor axis,
    /// the body's at rest. It reaches the fluid nodes through the same mapping as a coupled
    /// run's, so the fin stays joined to the body exactly as a very stiff skeleton keeps it.
    std::vector<double> rigidDisplacement() const {
        std::vector<Vec3> d(sources0.size());
        const std::size_t skeleton = sources0.size() - bodyPoints0.size();
        for (std::size_t j = 0; j < skeleton; ++j) {
            d[j] = turnedAboutMotor(sources0[j]) - sources0[j];
        }
        return flatten(d);
    }

    /// The torque a motor must apply to turn rigid fins against the fluid: the fluid's moment
    /// about the axis, reversed (the fins' own inertia does no net work over a cycle).
    double rigidMotorTorque(const panel::StepResult& r) const {
        double m = 0.0;
        for (int p = 0; p < panels->panelCount(); ++p) {
            m += dot(motorAxis, cross(panels->centroid(p) - motorPivot, r.panelForce[static_cast<std::size_t>(p)]));
        }
        return -m;
    }

    /// Moves the panels to `nodes` and solves the fluid at step n (particles frozen).
    void solveFluid(const std::vector<Vec3>& nodes, double dt, long n, StageTimes& wall, panel::StepResult& result) {
        panels->setNodePositions(nodes);
        const std::vector<Vec3> panelVelocity = collocationVelocities(dt, n);
        auto a = Clock::now();
        const std::vector<Vec3> external = particleVelocityAtPanels();
        checkWakeSpeedAtPanels(external, panelVelocity, n);
        auto b = Clock::now();
        wall.particles += seconds(a, b);
        panel::StepInput in;
        in.dt = dt;
        in.freeStream = kase.flow.freeStream;
        in.panelVelocity = panelVelocity;
        in.externalVelocity = external;
        result = panels->solve(in);
        wall.panels += seconds(b, Clock::now());
    }

    /// The coupling iterations of step n to time t (SPEC section 11, 2.-3.): the fluid at the
    /// iterate d, its loads on the structure, an HHT trial, the update of d, until it converges.
    void iterateCoupling(long n, double t, double dt, StageTimes& wall, std::vector<Vec3>& nodes, panel::StepResult& result,
                         structure::SolveReport& report) {
        auto& sys = structure.system;
        // One evaluation of S(F(d)): the fluid at d, its loads, an HHT trial; returns d~.
        const auto evaluate = [&](const std::vector<double>& d) {
            auto a = Clock::now();
            nodes = fluidNodes(d);
            wall.mapping += seconds(a, Clock::now());
            solveFluid(nodes, dt, n, wall, result);
            const auto c = Clock::now();
            applyLoads(result);
            const auto e = Clock::now();
            wall.mapping += seconds(c, e);
            setAddedInertiaReferences(d, t);
            report = sys.trialStep(t);
            const auto f = Clock::now();
            wall.structure += seconds(e, f);
            std::vector<double> dTilde = structureDisplacement();
            wall.mapping += seconds(f, Clock::now());
            return dTilde;
        };
        std::vector<double> d = coupling->beginStep(n);
        try {
            do {
                const std::vector<double> dTilde = evaluate(d);
                const auto a = Clock::now();
                d = coupling->iterate(d, dTilde);
                wall.mapping += seconds(a, Clock::now());
            } while (!coupling->stepFinished());
        } catch (const NumericalError& e) {
            if (e.kind() != FailureKind::CouplingDiverged) throw;
            throw NumericalError(e.kind(), std::string(e.what()) + "; " + largestPanelLoad(result), e.step(), e.iteration());
        }
        // A step that ran out of iterations keeps its best iterate, not its last: IQN-ILS can
        // wander off late in a hard step, and accepting a far-off last iterate started the
        // cascade that failed the manta baseline a step later.
        if (coupling->needsReevaluation()) coupling->acceptReevaluation(evaluate(coupling->bestIterate()));
    }

    /// Where the fluid solve `r` puts its largest panel load, for a failure message: a
    /// diverging coupling usually starts on a few panels (so far the thin trailing-edge pairs of
    /// the outer fin), and the panel says where to look.
    std::string largestPanelLoad(const panel::StepResult& r) const {
        if (r.panelForce.empty()) return "no fluid solve yet";
        std::size_t worst = 0;
        for (std::size_t p = 0; p < r.panelForce.size(); ++p)
            if (norm(r.panelForce[p]) > norm(r.panelForce[worst])) worst = p;
        const int nx = surface.chordwisePanels;
        const auto [k, strip] = surface.panelPosition(static_cast<int>(worst));
        const bool lower = k < nx;
        std::ostringstream os;
        os << "the last fluid solve's largest panel load is " << norm(r.panelForce[worst]) << " N (pressure "
           << r.pressure[worst] << " Pa) on panel " << worst << ": " << (lower ? "lower" : "upper") << " surface, chordwise panel "
           << (lower ? nx - k : k - nx + 1) << " of " << nx << " from the leading edge, strip " << strip + 1 << " of "
           << surface.stationY.size() - 1 << " (y = " << surface.stationY[static_cast<std::size_t>(strip)] << " to "
           << surface.stationY[static_cast<std::size_t>(strip) + 1] << " m)";
        return os.str();
    }

    const StepRecord& advance() {
        const auto t0 = Clock::now();
        StageTimes wall;
        const double dt = kase.numerics.timeStep;
        const long n = step + 1;
        const double t = static_cast<double>(n) * dt;
        auto& sys = structure.system;

        // 1. Prescribed motions at t: the motor reads φ(t) itself; the heaving root moves the frame.
        const MotionSample heave = laws.heave(t);
        heaveNow = heave.value;
        if (structure.heaveFrame) sys.setGravity(kase.structure.gravity + Vec3{0.0, 0.0, -heave.acceleration});

        // 2.–3. Predictor and coupling iterations. Point forces are reduced to nodal loads with
        // the moment arms of the accepted state, so the fixed-point map S(F(d)) depends on d alone
        // (arms from the latest trial would make it depend on the iteration history).
        panel::StepResult result;
        structure::SolveReport report;
        std::vector<Vec3> nodes;
        CouplingStepRecord rigidRecord;
        if (rigid) {
            // A prescribed rigid run: one fluid solve, nothing to iterate.
            if (kase.motion.kind == model::Motion::Kind::Flap) rigidTurn = structure::axisAngle(motorAxis, laws.flapping(t).value);
            nodes = fluidNodes(rigidDisplacement());
            solveFluid(nodes, dt, n, wall, result);
            rigidRecord.iterations = 1;
            rigidRecord.converged = true;
        } else {
            stepFrames = currentFrames();
            orientAddedInertia();
            iterateCoupling(n, t, dt, wall, nodes, result, report);
        }
        const CouplingStepRecord& crec = rigid ? rigidRecord : coupling->endStep();

        // 4. Accept.
        auto a = Clock::now();
        if (!rigid) sys.acceptStep();
        wall.structure += seconds(a, Clock::now());
        const double mappingError = checkMappedMotion(n);

        StepRecord rec;
        rec.step = n;
        rec.time = t;
        const std::vector<Vec3> panelVelocity = collocationVelocities(dt, n);
        fillLoads(rec, result, panelVelocity);
        rec.fsiIterations = crec.iterations;
        rec.fsiResidual = crec.residualNorms.empty() ? 0.0 : crec.residualNorms.back();
        rec.fsiRelativeResidual = crec.relativeResidualNorms.empty() ? 0.0 : crec.relativeResidualNorms.back();
        rec.omega = crec.omegas.empty() ? 0.0 : crec.omegas.back();
        rec.fsiConverged = crec.converged;
        rec.fsiWarning = crec.warning;
        rec.fsiResiduals = crec.residualNorms;
        rec.fsiOmegas = crec.omegas;
        rec.newtonIterations = report.iterations;
        rec.mappingError = mappingError;

        centroidsPrev = centroidsNow;
        for (int p = 0; p < panels->panelCount(); ++p) centroidsNow[static_cast<std::size_t>(p)] = panels->centroid(p);
        nodesNow = nodes;
        lastResult = result;
        haveResult = true;

        // 5. Wake: convect the panel wake, advance the particles, convert the oldest rows.
        a = Clock::now();
        const auto velocityAt = [this](std::span<const Vec3> pts, std::span<Vec3> vel) { totalVelocity(pts, vel); };
        panels->acceptStep(result, dt, velocityAt);
        // The panels are frozen during the particles' step: one field serves all RK stages.
        const panel::PanelField panelField = panels->field();
        // SPEC 3.2: the particles move with and are stretched by the whole velocity, free stream
        // + panels + particles, so the panels give their velocity gradient too.
        const auto external = [this, &panelField](Real, const vortex::PointsView& pts, vortex::FieldSamples& out) {
            std::vector<Vec3> p(pts.count), v(pts.count);
            std::vector<std::array<Real, 9>> g(pts.count);
            for (std::size_t k = 0; k < pts.count; ++k) p[k] = {pts.x[k], pts.y[k], pts.z[k]};
            panelField.velocityGradient(p, v, g);
            for (std::size_t k = 0; k < pts.count; ++k) {
                out.velocity[0][k] += v[k].x + kase.flow.freeStream.x;
                out.velocity[1][k] += v[k].y + kase.flow.freeStream.y;
                out.velocity[2][k] += v[k].z + kase.flow.freeStream.z;
                for (std::size_t c = 0; c < 9; ++c) out.gradient[c][k] += g[k][c];
            }
        };
        wake.setSpeedLimit(wakeSpeedLimit(panelVelocity));
        try {
            if (!wake.particles().empty()) wake.step(time, dt, external);
        } catch (const NumericalError& e) {
            // The wake counts its own steps (from the first particle on): report the run's step.
            std::string what = e.what();
            if (e.kind() == FailureKind::WakeDiverged && !crec.converged) {
                // The soft fins' wakes ran away right after the coupling had accepted a far-off
                // iterate at its cap: say so, the wake is where it shows, not its cause.
                std::ostringstream os;
                os << "; this step's coupling was accepted unconverged at its cap (residual " << rec.fsiResidual << " m, "
                   << rec.fsiRelativeResidual << " of the displacement), and the wake ran away under its loads";
                what += os.str();
            }
            throw NumericalError(e.kind(), what, n, e.iteration());
        }
        if (kase.numerics.particles.diffusion == model::Particles::Diffusion::CoreSpreading) {
            // Core spreading (Leonard 1980): ε² grows by 2νΔt, the Gaussian's exact viscous decay.
            for (auto& e : wake.particles().eps()) e = std::sqrt(e * e + 2.0 * kase.flow.kinematicViscosity * dt);
        }
        const double teSpacing = meanTrailingEdgeSpacing(nodesNow);
        const panel::WakeParticles shed = panels->convertOldestWakeRows(ref.wakePanelRows,
                                                                        kase.numerics.particles.coreSizeFactor * teSpacing,
                                                                        surface.mesh.symmetricAboutY0,
                                                                        kase.numerics.particles.shedSpacing * teSpacing);
        vortex::ParticleSet fresh;
        for (std::size_t k = 0; k < shed.position.size(); ++k) fresh.add(shed.position[k], shed.alpha[k], shed.coreSize[k]);
        wake.addParticles(fresh);
        if (const auto& rm = kase.numerics.particles.remesh;
            rm.interval > 0 && n % rm.interval == 0) {
            const vortex::RemeshReport r = remeshFarWake(wake.particles(), nodesNow, fresh, rm);
            rec.particlesRemeshed = static_cast<long>(r.moved);
            rec.remeshDroppedStrength = norm(r.droppedStrength);
        }
        wall.particles += seconds(a, Clock::now());
        const auto diag = wake.diagnostics();
        rec.particleSubsteps = wake.lastSubsteps();
        rec.particleMaxGradient = wake.lastMaxGradient();
        rec.particles = static_cast<long>(wake.particles().size());
        rec.particlesRemoved = static_cast<long>(diag.removedOutsideBoxLastStep + diag.removedWeakLastStep);

        // 6. Record.
        rec.motorAngle = laws.flapping(t).value;
        if (structure.hasMotor) {
            rec.motorTorque = rigid ? rigidMotorTorque(result) : sys.motorTorque(structure.motor);
            const double halves = surface.mesh.symmetricAboutY0 ? 2.0 : 1.0;
            rec.motorPower = halves * rec.motorTorque * laws.flapping(t).rate;
        }
        rec.bodyZ = structure.heaveFrame ? heave.value : bodyDisplacement().z;
        for (std::size_t k = 0; k < trackedNodes.size(); ++k) {
            const double dz = nodePosition(trackedNodes[k]).z - trackedZ0[k].z + (structure.heaveFrame && !rigid ? heave.value : 0.0);
            rec.trackedZ.push_back(dz / kase.geometry.rootChord);
        }
        for (std::size_t k = 0; k < structure.ribs.size(); ++k) rec.ribPitch.push_back(ribPitchNow(structure.ribs[k]) - ribPitch0[k]);

        step = n;
        time = t;
        wall.total = seconds(t0, Clock::now());
        rec.wall = wall;
        record = std::move(rec);
        return record;
    }

    /// Kinematic velocity of each collocation point at the panels' current positions: BDF2
    /// from the two accepted steps before (BDF1 in the first step), m/s.
    std::vector<Vec3> collocationVelocities(double dt, long n) const {
        std::vector<Vec3> v(static_cast<std::size_t>(panels->panelCount()));
        for (int p = 0; p < panels->panelCount(); ++p) {
            const auto ip = static_cast<std::size_t>(p);
            const Vec3 c = panels->centroid(p);
            v[ip] = n >= 2 ? (3.0 * c - 4.0 * centroidsNow[ip] + centroidsPrev[ip]) / (2.0 * dt) : (c - centroidsNow[ip]) / dt;
        }
        return v;
    }

    void fillLoads(StepRecord& rec, const panel::StepResult& r, const std::vector<Vec3>& velocity) const {
        const bool mirrored = surface.mesh.symmetricAboutY0;
        rec.force = r.forceWithImage;
        const Vec3 about = structure.hasBody ? structure.bodyPosition0 : Vec3{};
        rec.moment = panels->moment(r, about, true);
        double power = 0.0;
        for (std::size_t p = 0; p < velocity.size(); ++p) power -= dot(r.panelForce[p], velocity[p]);
        // The mirror image does the same work as the modelled half.
        rec.inputPower = (mirrored ? 2.0 : 1.0) * power;
        const double q = 0.5 * ref.density * ref.speed * ref.speed;
        rec.thrustCoefficient = -rec.force.x / (q * ref.meanChord * ref.span);
        rec.minimumPressure = r.minimumPressure;
        rec.panelsBelowVapour = (mirrored ? 2 : 1) * r.panelsBelowVapour;
        rec.forceBelowVapour = r.forceBelowVapourWithImage;
    }

    snapshot::Snapshot makeSnapshot(bool sampleQ, double qSpacing) const {
        snapshot::Snapshot s;
        s.time = time;
        s.step = step;
        s.caseName = kase.name;
        s.symmetricAboutY0 = surface.mesh.symmetricAboutY0;
        s.surface.nodes = nodesNow;
        s.surface.panels = surface.mesh.panels;
        if (haveResult) s.surface.cp = lastResult.cp;
        for (std::size_t i = 0; i < nodesNow.size(); ++i) s.surface.displacement.push_back(nodesNow[i] - nodes0[i]);
        const auto& ps = wake.particles();
        for (std::size_t k = 0; k < ps.size(); ++k) {
            const Vec3 x = ps.position(k);
            if (s.symmetricAboutY0 && x.y < 0.0) continue;
            s.particles.position.push_back(x);
            s.particles.alpha.push_back(ps.strength(k));
            s.particles.coreRadius.push_back(ps.eps()[k]);
        }
        if (sampleQ && !s.particles.position.empty()) {
            snapshot::NarrowBandOptions o;
            o.spacing = qSpacing;
            const auto band = snapshot::planNarrowBand(s.particles, o);
            auto& solver = wake;
            const snapshot::VelocityGradientFn gradient = [&solver](std::span<const Vec3> pts, std::span<double> g) {
                vortex::FieldRequest req;
                req.velocity = false;
                req.gradient = true;
                const vortex::FieldSamples out = particleField(solver, pts, req);
                for (std::size_t k = 0; k < pts.size(); ++k) {
                    for (int c = 0; c < 9; ++c) g[9 * k + static_cast<std::size_t>(c)] = out.gradient[static_cast<std::size_t>(c)][k];
                }
            };
            s.grid = snapshot::sampleNarrowBand(band, gradient);
        }
        return s;
    }
};

CoupledSimulation::CoupledSimulation(const model::Case& c) : impl_(std::make_unique<Impl>(c)) {}
CoupledSimulation::~CoupledSimulation() = default;
long CoupledSimulation::stepCount() const { return impl_->kase.stepCount(); }
long CoupledSimulation::step() const { return impl_->step; }
double CoupledSimulation::time() const { return impl_->time; }
const RunReference& CoupledSimulation::reference() const { return impl_->ref; }
const StepRecord& CoupledSimulation::advance() { return impl_->advance(); }
snapshot::Snapshot CoupledSimulation::snapshot(bool sampleQ, double qSpacing) const {
    return impl_->makeSnapshot(sampleQ, qSpacing);
}

}  // namespace mantafsi::coupling
