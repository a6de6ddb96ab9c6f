#include "SemanticChecks.hpp"

#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "AirfoilInput.hpp"
#include "SurfaceMeshInput.hpp"
#include "mantafsi/geometry/Airfoil.hpp"

namespace mantafsi::caseio::detail {

using nlohmann::json;

namespace {

/// Collects errors with their pointers; one instance per validated document.
class Checker {
public:
    Checker(const json& doc, const ValidationLimits& limits) : doc_(doc), limits_(limits) {}

    std::vector<ValidationError> runGeometry() {
        checkGeometry();
        return std::move(errors_);
    }

    std::vector<ValidationError> run() {
        checkGeometry();
        checkStructure();
        checkMotion();
        checkFlow();
        checkNumerics();
        checkOutputs();
        return std::move(errors_);
    }

private:
    template <typename... Parts>
    void fail(const std::string& pointer, Parts&&... parts) {
        std::ostringstream os;
        (os << ... << parts);
        errors_.push_back({pointer, os.str()});
    }

    static double norm3(const json& v) {
        return std::sqrt(v[0].get<double>() * v[0].get<double>() + v[1].get<double>() * v[1].get<double>() +
                         v[2].get<double>() * v[2].get<double>());
    }

    void checkGeometry() {
        const json& g = doc_["geometry"];
        if (g["tip"] == "open")
            fail("/geometry/tip", "found \"open\"; the panel method needs a closed body (its Dirichlet condition holds the "
                 "potential inside the surface, and a surface open at the tip has no inside: the opening would act as a "
                 "vortex ring that no wake carries away). Use \"closed\"; for a blunter tip end the table with a station "
                 "a short way outboard of the thick one, its region one strip (docs/cases.md, 'Closed tips and one chordwise count')");
        if (g["kind"] != "sections") {
            for (const char* key : {"stations", "regions", "airfoils"}) {
                if (!g[key].empty())
                    fail(std::string("/geometry/") + key, "is for geometry kind \"sections\"; this case's kind is ",
                         g["kind"].dump(), " (remove the field or set /geometry/kind to \"sections\")");
            }
        }
        if (g["kind"] != "mesh" && g.contains("surfaceMesh"))
            fail("/geometry/surfaceMesh", "is for geometry kind \"mesh\"; this case's kind is ", g["kind"].dump(),
                 " (remove the field or set /geometry/kind to \"mesh\")");
        if (g["kind"] == "sections") {
            checkSectionTable(g);
            return;
        }
        if (g["kind"] == "mesh") {
            checkSurfaceMesh(g);
            return;
        }
        const int nx = g["mesh"]["chordwise"];
        const int ny = g["mesh"]["spanwise"];
        if (ny % 2 != 0) {
            fail("/geometry/mesh/spanwise", "found ", ny, "; N_y (tip to tip) must be even, the mesh being symmetric about y = 0, e.g. ",
                 ny + 1);
        }
        const long panels = 2L * nx * ny;
        if (panels > limits_.maxPanels) {
            fail("/geometry/mesh", "2 N_x N_y = ", panels, " panels exceeds the limit of ", limits_.maxPanels,
                 "; reduce /geometry/mesh/chordwise or /geometry/mesh/spanwise");
        }
        const json& sections = g["sections"];
        double previous = -1.0;
        for (std::size_t i = 0; i < sections.size(); ++i) {
            const double station = sections[i]["station"];
            if (station <= previous) {
                fail("/geometry/sections/" + std::to_string(i) + "/station", "found ", station,
                     "; stations must increase strictly (previous is ", previous, ")");
            }
            if (sections[i]["naca"].get<std::string>() == "0000") {
                fail("/geometry/sections/" + std::to_string(i) + "/naca",
                     "found \"0000\"; a closed body needs a positive thickness, e.g. \"0012\"");
            }
            previous = station;
        }
        if (sections.size() > 1) {
            if (sections.front()["station"].get<double>() != 0.0) {
                fail("/geometry/sections/0/station", "found ", sections.front()["station"].get<double>(),
                     "; with several sections the first must be at station 0 (the root)");
            }
            if (sections.back()["station"].get<double>() != 1.0) {
                fail("/geometry/sections/" + std::to_string(sections.size() - 1) + "/station", "found ",
                     sections.back()["station"].get<double>(), "; with several sections the last must be at station 1 (the tip)");
            }
        }
    }

    /// Kind "sections": stations from the root outwards, one region per pair, airfoils that
    /// exist and parse, body regions from the root, and the panel limit.
    void checkSectionTable(const json& g) {
        const json& stations = g["stations"];
        const json& regions = g["regions"];
        if (stations.size() < 2) {
            fail("/geometry/stations", "found ", stations.size(), " stations; kind \"sections\" needs at least two (root and tip)");
            return;
        }
        std::set<std::string> names;
        for (std::size_t i = 0; i < g["airfoils"].size(); ++i) {
            const json& a = g["airfoils"][i];
            const std::string base = "/geometry/airfoils/" + std::to_string(i);
            if (!names.insert(a["name"].get<std::string>()).second)
                fail(base + "/name", "airfoil \"", a["name"].get<std::string>(), "\" is defined twice");
            if (const auto e = airfoilEntryError(a, base)) errors_.push_back(*e);
        }
        double previous = -1.0;
        for (std::size_t i = 0; i < stations.size(); ++i) {
            const std::string base = "/geometry/stations/" + std::to_string(i);
            const double y = stations[i]["y"];
            if (i == 0 && y != 0.0)
                fail(base + "/y", "found ", y, "; the first station is the root, at y = 0 (the symmetry plane or the mirror line)");
            if (i > 0 && y <= previous)
                fail(base + "/y", "found ", y, "; stations must go outwards, y increasing strictly (the previous is ", previous, ")");
            previous = y;
            if (!stations[i].contains("airfoil")) {
                if (i == 0 || i + 1 == stations.size())
                    fail(base + "/airfoil", "the ", i == 0 ? "root" : "tip",
                         " station needs an airfoil (stations in between may leave it out to blend)");
                continue;
            }
            const std::string ref = stations[i]["airfoil"];
            if (names.count(ref)) continue;
            if (isNacaReference(ref)) {
                if (const auto why = geometry::nacaCodeError(nacaDigits(ref))) fail(base + "/airfoil", "found \"", ref, "\"; ", *why);
                continue;
            }
            std::string known;
            for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
            fail(base + "/airfoil", "airfoil \"", ref, "\" is neither in /geometry/airfoils (",
                 known.empty() ? "none defined" : known, ") nor a NACA code such as \"NACA0012\"");
        }
        if (regions.size() != stations.size() - 1) {
            fail("/geometry/regions", "found ", regions.size(), " regions for ", stations.size(), " stations; give one per pair of consecutive stations (",
                 stations.size() - 1, ")");
            return;
        }
        long strips = 0;
        for (std::size_t r = 0; r < regions.size(); ++r) {
            strips += regions[r]["panels"].get<long>();
            if (regions[r]["body"].get<bool>()) {
                if (r > 0 && !regions[r - 1]["body"].get<bool>())
                    fail("/geometry/regions/" + std::to_string(r) + "/body",
                         "body regions must start at the root and be contiguous; region ", r - 1, " is not in the body");
            }
        }
        const long panels = 2L * g["mesh"]["chordwise"].get<long>() * 2L * strips;
        if (panels > limits_.maxPanels)
            fail("/geometry/regions", "2 N_x N_y = ", panels, " panels (N_y = twice the regions' strips) exceeds the limit of ",
                 limits_.maxPanels, "; reduce the regions' panels or /geometry/mesh/chordwise");
    }

    /// Kind "mesh": the inline grid reads and is a closed wing surface; the panel limit.
    void checkSurfaceMesh(const json& g) {
        if (!g.contains("surfaceMesh")) {
            fail("/geometry/surfaceMesh", "geometry kind \"mesh\" needs the mesh: {\"text\": \"<Plot3D file>\"} or {\"base64\": …}");
            return;
        }
        geometry::WingGrid grid;
        if (const auto e = readSurfaceMesh(g["surfaceMesh"], "/geometry/surfaceMesh", limits_.maxMeshBytes, grid)) {
            errors_.push_back(*e);
            return;
        }
        const long panels = 2L * grid.ringPoints * (grid.rows - 1);
        if (panels > limits_.maxPanels)
            fail("/geometry/surfaceMesh", "the grid gives 2 N_x N_y = ", panels, " panels (both halves), over the limit of ",
                 limits_.maxPanels, "; use a coarser grid");
    }

    void checkStructure() {
        const json& s = doc_["structure"];
        std::set<std::string> materials;
        for (std::size_t i = 0; i < s["materials"].size(); ++i) {
            const std::string name = s["materials"][i]["name"];
            if (!materials.insert(name).second) {
                fail("/structure/materials/" + std::to_string(i) + "/name", "material \"", name, "\" is defined twice");
            }
        }
        for (std::size_t i = 0; i < s["nodes"].size(); ++i) {
            const int id = s["nodes"][i]["id"];
            if (!nodes_.emplace(id, i).second) {
                fail("/structure/nodes/" + std::to_string(i) + "/id", "node id ", id, " is used twice");
            }
        }
        std::set<int> beamIds;
        for (std::size_t i = 0; i < s["beams"].size(); ++i) checkBeam(s["beams"][i], "/structure/beams/" + std::to_string(i), materials, beamIds);
        for (std::size_t i = 0; i < s["plates"].size(); ++i) {
            const std::string base = "/structure/plates/" + std::to_string(i);
            const std::string mat = s["plates"][i]["material"];
            if (!materials.count(mat)) fail(base + "/material", "material \"", mat, "\" is not defined in /structure/materials");
            const json& layers = s["plates"][i]["layers"];
            for (std::size_t k = 0; k < layers.size(); ++k) {
                const std::string lm = layers[k]["material"];
                if (!materials.count(lm))
                    fail(base + "/layers/" + std::to_string(k) + "/material", "material \"", lm, "\" is not defined in /structure/materials");
            }
        }
        std::set<std::string> bodies;
        for (std::size_t i = 0; i < s["rigidBodies"].size(); ++i) {
            const std::string name = s["rigidBodies"][i]["name"];
            if (name == "ground" || name.rfind("node:", 0) == 0) {
                fail("/structure/rigidBodies/" + std::to_string(i) + "/name", "found \"", name,
                     "\"; 'ground' and names starting with 'node:' are reserved");
            }
            if (!bodies.insert(name).second) {
                fail("/structure/rigidBodies/" + std::to_string(i) + "/name", "rigid body \"", name, "\" is defined twice");
            }
            const json& inertia = s["rigidBodies"][i]["principalInertia"];
            for (int k = 0; k < 3; ++k) {
                if (inertia[k].get<double>() <= 0.0) {
                    fail("/structure/rigidBodies/" + std::to_string(i) + "/principalInertia/" + std::to_string(k), "found ",
                         inertia[k].get<double>(), "; principal inertias must be > 0");
                }
            }
            const double a = inertia[0], b = inertia[1], c = inertia[2];
            if (a + b < c || b + c < a || a + c < b) {
                fail("/structure/rigidBodies/" + std::to_string(i) + "/principalInertia",
                     "found [", a, ", ", b, ", ", c, "]; principal inertias must satisfy the triangle inequality");
            }
        }
        for (std::size_t i = 0; i < s["joints"].size(); ++i) {
            const std::string base = "/structure/joints/" + std::to_string(i);
            checkPart(s["joints"][i]["a"], base + "/a", bodies);
            checkPart(s["joints"][i]["b"], base + "/b", bodies);
            if (s["joints"][i]["a"] == s["joints"][i]["b"]) fail(base + "/b", "a joint must connect two different parts");
            if (norm3(s["joints"][i]["axis"]) == 0.0) fail(base + "/axis", "found the zero vector; the axis needs a direction");
        }
        if (s.contains("motor")) {
            const json& m = s["motor"];
            const int node = m["node"];
            if (!nodes_.count(node)) fail("/structure/motor/node", "found node ", node, ", which is not in /structure/nodes");
            const std::string body = m["body"];
            if (!bodies.count(body)) fail("/structure/motor/body", "found \"", body, "\", which is not in /structure/rigidBodies");
            if (norm3(m["axis"]) == 0.0) fail("/structure/motor/axis", "found the zero vector; the axis needs a direction");
        }
        if (s["inPlaneLoads"] == "root" && !s.contains("motor")) {
            fail("/structure/inPlaneLoads", "found \"root\" but /structure/motor is missing; the fins' in-plane load goes to the motor's node (add the motor or use \"skeleton\")");
        }
        if (s["bodyFreedom"] == "free-z" && bodies.empty()) {
            fail("/structure/bodyFreedom", "found \"free-z\" but the case has no rigid body to free; add one to /structure/rigidBodies");
        }
        if (s["rigid"] == true && s["bodyFreedom"] == "free-z") {
            fail("/structure/rigid", "found true with /structure/bodyFreedom \"free-z\"; a prescribed rigid run needs a fixed body (set bodyFreedom to \"fixed\" or rigid to false)");
        }
        if (s["beams"].empty() && s["plates"].empty()) {
            fail("/structure", "the structure has no beam, cable or plate to carry the fluid loads");
        }
    }

    void checkBeam(const json& b, const std::string& base, const std::set<std::string>& materials, std::set<int>& ids) {
        const int id = b["id"];
        if (!ids.insert(id).second) fail(base + "/id", "beam id ", id, " is used twice");
        const std::string mat = b["material"];
        if (!materials.count(mat)) fail(base + "/material", "material \"", mat, "\" is not defined in /structure/materials");
        const json& list = b["nodes"];
        bool allKnown = true;
        std::set<int> seen;
        for (std::size_t k = 0; k < list.size(); ++k) {
            const int n = list[k];
            if (!nodes_.count(n)) {
                fail(base + "/nodes/" + std::to_string(k), "found node ", n, ", which is not in /structure/nodes");
                allKnown = false;
            } else if (!seen.insert(n).second) {
                fail(base + "/nodes/" + std::to_string(k), "node ", n, " appears twice in the same beam");
                allKnown = false;
            }
        }
        if (!allKnown) return;

        const json& ref = b["referenceVector"];
        const double rn = norm3(ref);
        for (std::size_t k = 0; k + 1 < list.size(); ++k) {
            const json& p = doc_["structure"]["nodes"][nodes_[list[k]]]["position"];
            const json& q = doc_["structure"]["nodes"][nodes_[list[k + 1]]]["position"];
            double d[3];
            for (int c = 0; c < 3; ++c) d[c] = q[c].get<double>() - p[c].get<double>();
            const double l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            if (l < 1e-9) {
                fail(base + "/nodes/" + std::to_string(k + 1), "nodes ", list[k].get<int>(), " and ", list[k + 1].get<int>(),
                     " coincide; an element needs a positive length");
                continue;
            }

            if (rn > 0.0) {
                const double cosAngle = std::abs(d[0] * ref[0].get<double>() + d[1] * ref[1].get<double>() +
                                                 d[2] * ref[2].get<double>()) / (l * rn);
                if (cosAngle > 0.999) {
                    fail(base + "/referenceVector", "is parallel to the element between nodes ", list[k].get<int>(), " and ",
                         list[k + 1].get<int>(), "; give a direction across the beam");
                }
            }
        }
        if (rn == 0.0) fail(base + "/referenceVector", "found the zero vector; give a direction across the beam");
    }

    void checkPart(const json& part, const std::string& pointer, const std::set<std::string>& bodies) {
        const std::string p = part;
        if (p == "ground" || bodies.count(p)) return;
        if (p.rfind("node:", 0) == 0) {
            try {
                std::size_t used = 0;
                const int id = std::stoi(p.substr(5), &used);
                if (used == p.size() - 5 && nodes_.count(id)) return;
            } catch (const std::exception&) {
            }
            fail(pointer, "found \"", p, "\", which names no node in /structure/nodes");
            return;
        }
        fail(pointer, "found \"", p, "\"; expected \"ground\", a rigid-body name or \"node:<id>\"");
    }

    void checkMotion() {
        const json& m = doc_["motion"];
        const std::string kind = m["kind"];
        if (kind == "flap" && !doc_["structure"].contains("motor")) {
            fail("/motion/kind", "found \"flap\" but /structure/motor is missing; add the motor that imposes phi(t)");
        }
        if (kind == "heave" && m["heaveAmplitude"].get<double>() <= 0.0) {
            fail("/motion/heaveAmplitude", "found ", m["heaveAmplitude"].get<double>(), "; a heave motion needs an amplitude > 0 m");
        }
        if (kind == "heave" && doc_["structure"]["plates"].empty() && doc_["structure"]["beams"].empty()) {
            fail("/motion/kind", "found \"heave\" but there is no plate or beam whose root can be driven");
        }
    }

    void checkFlow() {
        if (norm3(doc_["flow"]["freeStream"]) <= 0.0) {
            fail("/flow/freeStream", "found the zero vector; thrust and efficiency need a free-stream speed > 0 m/s");
        }
        const double ambient = doc_["flow"]["ambientPressure"];
        const double vapour = doc_["flow"]["vapourPressure"];
        if (vapour >= ambient) {
            fail("/flow/vapourPressure", "found ", vapour, " Pa, not below /flow/ambientPressure ", ambient,
                 " Pa; water at its vapour pressure or above boils before any flow (water's is 2339 Pa at 20 degC, "
                 "one atmosphere 101325 Pa)");
        }
    }

    void checkNumerics() {
        const json& n = doc_["numerics"];
        const bool hasEnd = n.contains("endTime");
        const bool hasCycles = n.contains("cycles");
        if (hasEnd == hasCycles) {
            fail("/numerics", hasEnd ? "give either endTime or cycles, not both" : "give endTime (s) or cycles: the run needs an end");
            return;
        }
        if (hasCycles && doc_["motion"]["kind"] == "static") {
            fail("/numerics/cycles", "a static case has no cycles; give /numerics/endTime in seconds");
            return;
        }
        const bool untilPeriodic = n.contains("untilPeriodic");
        if (untilPeriodic && !hasCycles) {
            fail("/numerics/untilPeriodic", "runs whole cycles: give /numerics/cycles (the least the run does) instead of endTime");
            return;
        }
        if (untilPeriodic && n["untilPeriodic"]["maxCycles"].get<double>() < n["cycles"].get<double>()) {
            fail("/numerics/untilPeriodic/maxCycles", "found ", n["untilPeriodic"]["maxCycles"].get<int>(), ", fewer than /numerics/cycles (",
                 n["cycles"].get<double>(), "); give at least as many");
            return;
        }
        const bool untilSteady = n.contains("untilSteady");
        if (untilSteady && doc_["motion"]["kind"] != "static") {
            fail("/numerics/untilSteady", "settles the force of a static case; a flapping case (motion.kind ", doc_["motion"]["kind"],
                 ") never has a steady force: use /numerics/untilPeriodic");
            return;
        }
        if (untilSteady && n["untilSteady"]["maxTime"].get<double>() < n["endTime"].get<double>()) {
            fail("/numerics/untilSteady/maxTime", "found ", n["untilSteady"]["maxTime"].get<double>(), " s, shorter than /numerics/endTime (",
                 n["endTime"].get<double>(), " s, the least the run does); give at least as long");
            return;
        }
        const double dt = n["timeStep"];
        const double cycles = untilPeriodic ? n["untilPeriodic"]["maxCycles"].get<double>() : (hasCycles ? n["cycles"].get<double>() : 0.0);
        const double end = untilSteady ? n["untilSteady"]["maxTime"].get<double>()
                                       : (hasEnd ? n["endTime"].get<double>() : cycles / doc_["motion"]["frequency"].get<double>());
        if (dt > end) fail("/numerics/timeStep", "found ", dt, " s, longer than the run (", end, " s)");
        const double steps = static_cast<double>(model::stepsFor(end, dt));
        if (steps > static_cast<double>(limits_.maxSteps)) {
            fail("/numerics/timeStep", "found ", dt, " s, giving ", static_cast<long>(steps), " steps; the limit is ",
                 limits_.maxSteps, " steps: use a time step of at least ", end / static_cast<double>(limits_.maxSteps), " s");
        }
        if (doc_["motion"]["kind"] != "static") {
            const double perCycle = 1.0 / (doc_["motion"]["frequency"].get<double>() * dt);
            if (perCycle < 8.0) {
                fail("/numerics/timeStep", "found ", dt, " s, only ", perCycle,
                     " steps per flapping cycle; at least 8 are needed to resolve the motion");
            }
        }
        const json& p = n["particles"];
        if (p["maxParticles"].get<long>() > limits_.maxParticles) {
            fail("/numerics/particles/maxParticles", "found ", p["maxParticles"].get<long>(), "; the limit is ", limits_.maxParticles);
        }
        for (int k = 0; k < 3; ++k) {
            if (p["boxMin"][k].get<double>() >= p["boxMax"][k].get<double>()) {
                fail("/numerics/particles/boxMax/" + std::to_string(k), "found ", p["boxMax"][k].get<double>(),
                     "; each upper box bound must exceed the lower one (", p["boxMin"][k].get<double>(), ")");
            }
        }
        const json& c = n["coupling"];
        if (c["omega0"].get<double>() > c["omegaMax"].get<double>()) {
            fail("/numerics/coupling/omega0", "found ", c["omega0"].get<double>(), ", above omegaMax = ", c["omegaMax"].get<double>());
        }
        endTime_ = end;
        dt_ = dt;
    }

    void checkOutputs() {
        const json& o = doc_["outputs"];
        for (std::size_t i = 0; i < o["trackedPoints"].size(); ++i) {
            const int node = o["trackedPoints"][i]["node"];
            if (!nodes_.count(node)) {
                fail("/outputs/trackedPoints/" + std::to_string(i) + "/node", "found node ", node, ", which is not in /structure/nodes");
            }
        }
        for (std::size_t i = 0; i < o["snapshotTimes"].size(); ++i) {
            const double t = o["snapshotTimes"][i];
            // A snapshot is taken at the step nearest its time, so half a step past the end is still the last step.
            if (endTime_ > 0.0 && t > endTime_ + 0.5 * dt_) {
                fail("/outputs/snapshotTimes/" + std::to_string(i), "found ", t, " s, after the end of the run (", endTime_, " s)");
            }
        }
        std::set<std::string> names;
        for (std::size_t i = 0; i < o["images"].size(); ++i) {
            const std::string name = o["images"][i]["name"];
            if (!names.insert(name).second) fail("/outputs/images/" + std::to_string(i) + "/name", "image name \"", name, "\" is used twice");
        }
        if (!o["images"].empty() && o["snapshotTimes"].empty() && !o["snapshotAtEnd"].get<bool>()) {
            fail("/outputs/snapshotTimes", "images are requested but no snapshot time is given; add e.g. the end time, or set /outputs/snapshotAtEnd");
        }
    }

    const json& doc_;
    const ValidationLimits& limits_;
    std::vector<ValidationError> errors_;
    std::map<int, std::size_t> nodes_;  // node id → index in /structure/nodes
    double endTime_ = 0.0;
    double dt_ = 0.0;
};

}  // namespace

std::vector<ValidationError> semanticErrors(const json& normalized, const ValidationLimits& limits) {
    return Checker(normalized, limits).run();
}

std::vector<ValidationError> geometryErrors(const json& normalized, const ValidationLimits& limits) {
    return Checker(normalized, limits).runGeometry();
}

}  // namespace mantafsi::caseio::detail
