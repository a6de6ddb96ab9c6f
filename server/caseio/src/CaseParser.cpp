#include <algorithm>
#include <cmath>
#include <map>

#include <nlohmann/json.hpp>

#include "AirfoilInput.hpp"
#include "SemanticChecks.hpp"
#include "SurfaceMeshInput.hpp"
#include "mantafsi/caseio/Validation.hpp"

namespace mantafsi::caseio {

using nlohmann::json;

namespace {

Vec3 vec3(const json& v) { return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()}; }

model::Section section(const json& s) {
    model::Section out;
    out.station = s["station"];
    // NACA 00tt: the last two digits are the thickness in percent of chord.
    out.thickness = std::stoi(s["naca"].get<std::string>().substr(2)) / 100.0;
    return out;
}

model::SpanRegion::Spacing spacing(const std::string& s) {
    if (s == "cosine") return model::SpanRegion::Spacing::Cosine;
    if (s == "cosine-inboard") return model::SpanRegion::Spacing::CosineInboard;
    if (s == "cosine-outboard") return model::SpanRegion::Spacing::CosineOutboard;
    return model::SpanRegion::Spacing::Uniform;
}

/// The section table of kind "sections": airfoils resolved to surfaces, stations to indices,
/// and the derived span, root chord, body station and strip count.
void sectionTable(const json& g, model::Geometry& out) {
    std::map<std::string, int> byName;
    for (const auto& a : g["airfoils"]) {
        const std::string name = a["name"];
        byName[name] = static_cast<int>(out.airfoils.size());
        out.airfoils.push_back(airfoilSurfaces(a));
    }
    for (const auto& st : g["stations"]) {
        model::SectionStation station{st["y"], st["x"], st["z"], st["chord"], st["twist"].get<double>() * M_PI / 180.0, -1};
        if (st.contains("airfoil")) {
            const std::string ref = st["airfoil"];
            auto it = byName.find(ref);
            if (it == byName.end()) {
                // "NACA0012": a NACA section named by its code (validation checked it).
                it = byName.emplace(ref, static_cast<int>(out.airfoils.size())).first;
                out.airfoils.push_back({ref, nacaDigits(ref), {}, {}});
            }
            station.airfoil = it->second;
        }
        out.stations.push_back(station);
    }
    int strips = 0;
    double bodyY = 0.0;
    for (std::size_t r = 0; r < g["regions"].size(); ++r) {
        const json& region = g["regions"][r];
        out.regions.push_back({region["panels"], spacing(region["spacing"]), region["body"]});
        strips += out.regions.back().panels;
        if (out.regions.back().body) bodyY = out.stations[r + 1].y;
    }
    out.twistAxis = g["twistAxis"];
    out.span = 2.0 * out.stations.back().y;
    out.rootChord = out.stations.front().chord;
    out.bodyStation = bodyY / out.stations.back().y;
    out.spanwisePanels = 2 * strips;
}

}  // namespace

/// Kind "mesh": the checked grid and what follows from it (panel counts, span, root chord).
void surfaceMesh(const json& m, model::Geometry& out) {
    geometry::WingGrid grid;
    // No limit here: validation enforced the configured one on this document.
    readSurfaceMesh(m, "/geometry/surfaceMesh", static_cast<std::size_t>(-1), grid);
    out.gridPoints = std::move(grid.points);
    out.ringPoints = grid.ringPoints;
    out.chordwisePanels = grid.ringPoints / 2;
    out.spanwisePanels = 2 * (grid.rows - 1);
    double tip = 0.0;
    for (const auto& p : out.gridPoints) tip = std::max(tip, p.y);
    out.span = 2.0 * tip;
    out.rootChord = norm(out.gridPoints[static_cast<std::size_t>(grid.ringPoints / 2)] - out.gridPoints[0]);
    out.bodyStation = 0.0;
}

model::Geometry detail::geometryModel(const json& g) {
    model::Geometry out;
    const std::string kind = g["kind"];
    out.kind = kind == "manta"      ? model::Geometry::Kind::MantaPlanform
               : kind == "sections" ? model::Geometry::Kind::Sections
               : kind == "mesh"     ? model::Geometry::Kind::Mesh
                                    : model::Geometry::Kind::RectangularWing;
    out.span = g["span"];
    out.rootChord = g["rootChord"];
    out.bodyStation = g["bodyStation"];
    for (const auto& s : g["sections"]) out.sections.push_back(section(s));
    out.chordwisePanels = g["mesh"]["chordwise"];
    out.spanwisePanels = g["mesh"]["spanwise"];
    out.chordwiseClustering = g["mesh"]["clustering"];
    out.symmetryPlane = g["symmetryPlane"];
    if (out.kind == model::Geometry::Kind::Sections) sectionTable(g, out);
    if (out.kind == model::Geometry::Kind::Mesh) surfaceMesh(g["surfaceMesh"], out);
    return out;
}

namespace {

model::Joint::Type jointType(const std::string& t) {
    if (t == "clamp") return model::Joint::Type::Clamp;
    if (t == "spherical") return model::Joint::Type::Spherical;
    if (t == "revolute") return model::Joint::Type::Revolute;
    return model::Joint::Type::Weld;
}

model::Structure structure(const json& s) {
    model::Structure out;
    for (const auto& m : s["materials"])
        out.materials.push_back({m["name"], m["youngsModulus"], m["poissonRatio"], m["density"], m["rayleighAlpha"], m["rayleighBeta"]});
    for (const auto& n : s["nodes"]) out.nodes.push_back({n["id"], vec3(n["position"])});
    for (const auto& b : s["beams"]) {
        model::Beam beam;
        beam.id = b["id"];
        beam.nodes = b["nodes"].get<std::vector<int>>();
        beam.element = b["element"] == "cable" ? model::Beam::Element::AncfCable : model::Beam::Element::CoRotationalBeam;
        beam.width = b["width"];
        beam.height = b["height"];
        beam.material = b["material"];
        if (b.contains("mass")) beam.mass = b["mass"].get<double>();
        beam.referenceVector = vec3(b["referenceVector"]);
        out.beams.push_back(std::move(beam));
    }
    for (const auto& p : s["plates"]) {
        model::Plate plate{vec3(p["origin"]), p["chord"], p["span"], p["thickness"], p["material"],
                           p["chordwiseElements"], p["spanwiseElements"], {}};
        for (const auto& l : p.contains("layers") ? p["layers"] : json::array()) {
            model::PlateLayer layer{l["material"], l["thickness"], std::nullopt};
            if (l.contains("massPerArea")) layer.massPerArea = l["massPerArea"].get<double>();
            plate.layers.push_back(std::move(layer));
        }
        out.plates.push_back(std::move(plate));
    }
    for (const auto& r : s["rigidBodies"]) {
        out.rigidBodies.push_back({r["name"], r["mass"], vec3(r["centreOfMass"]), vec3(r["principalInertia"])});
    }
    for (const auto& j : s["joints"]) out.joints.push_back({jointType(j["type"]), j["a"], j["b"], normalized(vec3(j["axis"]))});
    if (s.contains("motor")) {
        const json& m = s["motor"];
        out.motor = model::Motor{m["node"], normalized(vec3(m["axis"])), m["body"]};
    }
    out.bodyFreedom = s["bodyFreedom"] == "free-z" ? model::Structure::BodyFreedom::FreeZ : model::Structure::BodyFreedom::Fixed;
    out.rigid = s["rigid"];
    out.stiffnessFactor = s["stiffnessFactor"];
    out.finMassScale = s["finMassScale"];
    out.bodyMassScale = s["bodyMassScale"];
    out.interfacePoints = s["interfacePoints"];
    out.inPlaneLoads = s["inPlaneLoads"] == "root" ? model::Structure::InPlaneLoads::Root : model::Structure::InPlaneLoads::Skeleton;
    out.mappingSupport = s["mappingSupport"];
    out.rayleighAlpha = s["rayleighAlpha"];
    out.rayleighBeta = s["rayleighBeta"];
    out.gravity = vec3(s["gravity"]);
    return out;
}

model::Motion motion(const json& m) {
    model::Motion out;
    const std::string kind = m["kind"];
    out.kind = kind == "flap" ? model::Motion::Kind::Flap : (kind == "heave" ? model::Motion::Kind::Heave : model::Motion::Kind::Static);
    out.amplitude = m["amplitude"];
    out.frequency = m["frequency"];
    out.waveform = m["waveform"];
    const std::string startup = m["startup"];
    out.startup = startup == "reference" ? model::Motion::Startup::Reference
                                         : (startup == "from-rest" ? model::Motion::Startup::FromRest : model::Motion::Startup::None);
    out.heaveAmplitude = m["heaveAmplitude"];
    return out;
}

model::Numerics numerics(const json& n) {
    model::Numerics out;
    out.timeStep = n["timeStep"];
    if (n.contains("endTime")) out.endTime = n["endTime"].get<double>();
    if (n.contains("cycles")) out.cycles = n["cycles"].get<double>();
    if (n.contains("untilPeriodic")) {
        const json& u = n["untilPeriodic"];
        model::Numerics::UntilPeriodic up;
        up.tolerance = u["tolerance"].get<double>();
        up.maxCycles = u["maxCycles"].get<int>();
        out.untilPeriodic = up;
    }
    if (n.contains("untilSteady")) {
        const json& u = n["untilSteady"];
        model::Numerics::UntilSteady us;
        us.tolerance = u["tolerance"].get<double>();
        us.chords = u["chords"].get<int>();
        us.maxTime = u["maxTime"].get<double>();
        out.untilSteady = us;
    }
    const json& p = n["particles"];
    out.particles.coreSizeFactor = p["coreSizeFactor"];
    out.particles.stretching = p["stretching"] == "classic" ? model::Particles::Stretching::Classic : model::Particles::Stretching::Transposed;
    out.particles.shedSpacing = p["shedSpacing"];
    out.particles.maxGradientStep = p["maxGradientStep"];
    out.particles.subfilterScale = p["subfilterScale"];
    out.particles.formulation =
        p["formulation"] == "reformulated" ? model::Particles::Formulation::Reformulated : model::Particles::Formulation::Classic;
    const std::string diffusion = p["diffusion"];
    out.particles.diffusion = diffusion == "pse" ? model::Particles::Diffusion::Pse
                                                 : (diffusion == "core-spreading" ? model::Particles::Diffusion::CoreSpreading
                                                                                 : model::Particles::Diffusion::None);
    out.particles.divergenceRelaxation = p["divergenceRelaxation"];
    out.particles.maxParticles = p["maxParticles"];
    out.particles.strengthFloor = p["strengthFloor"];
    out.particles.boxMin = vec3(p["boxMin"]);
    out.particles.boxMax = vec3(p["boxMax"]);
    out.particles.wakePanelRows = p["wakePanelRows"];
    const json& r = p["remesh"];
    out.particles.remesh.interval = r["interval"];
    out.particles.remesh.spacing = r["spacing"];
    out.particles.remesh.threshold = r["threshold"];
    out.particles.remesh.standoff = r["standoff"];
    const json& f = n["fastSummation"];
    const std::string method = f["method"];
    out.fastSummation.method = method == "direct" ? model::FastSummation::Method::Direct
                                                  : (method == "multipole" ? model::FastSummation::Method::Multipole
                                                                           : model::FastSummation::Method::Auto);
    out.fastSummation.order = f["order"];
    out.fastSummation.openingAngle = f["openingAngle"];
    out.fastSummation.leafSize = f["leafSize"];
    const json& c = n["coupling"];
    const std::string scheme = c["scheme"];
    out.coupling.scheme = scheme == "explicit" ? model::Coupling::Scheme::Explicit
                          : scheme == "gauss-seidel" ? model::Coupling::Scheme::GaussSeidel
                          : scheme == "iqn-ils" ? model::Coupling::Scheme::IqnIls
                          : scheme == "iqn-imvj" ? model::Coupling::Scheme::IqnImvj
                                                : model::Coupling::Scheme::Aitken;
    out.coupling.tolerance = c["tolerance"];
    out.coupling.maxIterations = c["maxIterations"];
    out.coupling.omega0 = c["omega0"];
    out.coupling.omegaMax = c["omegaMax"];
    out.coupling.iqnReuseSteps = c["iqnReuseSteps"];
    out.coupling.iqnFilter = c["iqnFilter"];
    out.coupling.addedMass = c["addedMass"];
    out.coupling.onNonConvergence = c["onNonConvergence"] == "fail" ? model::Coupling::OnNonConvergence::Fail
                                                                     : model::Coupling::OnNonConvergence::Warn;
    out.pressureTimeDerivativeOrder = n["pressureTimeDerivative"] == "bdf1" ? 1 : 2;
    out.hhtAlpha = n["hhtAlpha"];
    out.newtonMaxIterations = n["newtonMaxIterations"];
    out.newtonTolerance = n["newtonTolerance"];
    out.threads = n["threads"];
    return out;
}

model::Outputs outputs(const json& o) {
    model::Outputs out;
    for (const auto& t : o["trackedPoints"]) out.trackedPoints.push_back({t["name"], t["node"]});
    out.snapshotTimes = o["snapshotTimes"].get<std::vector<double>>();
    out.snapshotAtEnd = o["snapshotAtEnd"].get<bool>();
    for (const auto& i : o["images"]) {
        const std::optional<double> q = i.contains("q") ? std::optional<double>(i["q"].get<double>()) : std::nullopt;
        out.images.push_back({i["name"], i["view"], i["layers"].get<std::vector<std::string>>(), q, i["width"], i["height"]});
    }
    out.vtk = o["vtk"];
    out.qGridSpacing = o["qGridSpacing"];
    return out;
}

}  // namespace

model::Case toCaseModel(const json& d) {
    model::Case c;
    c.name = d["name"];
    c.description = d["description"];
    c.geometry = detail::geometryModel(d["geometry"]);
    c.structure = structure(d["structure"]);
    c.motion = motion(d["motion"]);
    const json& flow = d["flow"];
    c.flow.freeStream = vec3(flow["freeStream"]);
    c.flow.density = flow["density"];
    c.flow.kinematicViscosity = flow["kinematicViscosity"];
    c.flow.ambientPressure = flow["ambientPressure"];
    c.flow.vapourPressure = flow["vapourPressure"];
    c.flow.floorAtVapourPressure = flow["floorAtVapourPressure"];
    c.numerics = numerics(d["numerics"]);
    c.outputs = outputs(d["outputs"]);
    return c;
}

CostEstimate estimateCost(const model::Case& c) {
    // Order-of-magnitude model of one run on one core: panel assembly ~1e-7 s per exact
    // quadrilateral influence pair per coupling iteration when the body deforms (the LU is
    // reused while it only moves rigidly), an LU of n panels ~n³/3 flops at ~5e9 flop/s, and
    // fast summation of velocity + gradient ~2e-5 s per particle per evaluation (the issue's
    // target of 1e5 particles in 2 s), three evaluations per step (RK3). Four coupling
    // iterations per step are assumed.
    CostEstimate e;
    e.steps = c.stepCount();
    const double n = c.geometry.symmetryPlane ? c.panelCount() / 2.0 : static_cast<double>(c.panelCount());
    e.panels = c.panelCount();
    const double shedPerStep = c.geometry.symmetryPlane ? c.geometry.spanwisePanels / 2.0 : c.geometry.spanwisePanels;
    e.particlesAtEnd = static_cast<long>(std::min<double>(shedPerStep * static_cast<double>(e.steps), c.numerics.particles.maxParticles));
    const bool deforming = c.motion.kind != model::Motion::Kind::Static;
    constexpr double kIterations = 4.0;
    const double panelsPerStep = (deforming ? kIterations * 1e-7 * n * n + (n * n * n / 3.0) / 5e9 : 1e-7 * n * n);
    // Particles grow linearly, so the mean count is half the final one.
    const double particlesPerStep = 3.0 * 2e-5 * 0.5 * static_cast<double>(e.particlesAtEnd);
    const double structurePerStep = kIterations * 1e-3;
    e.coreSeconds = static_cast<double>(e.steps) * (panelsPerStep + particlesPerStep + structurePerStep);
    e.memoryBytes = 8.0 * 3.0 * n * n + 200.0 * static_cast<double>(e.particlesAtEnd) + 64e6;
    return e;
}

}  // namespace mantafsi::caseio
