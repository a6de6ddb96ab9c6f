#include "mantafsi/runner/Runner.hpp"

#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include "mantafsi/caseio/Validation.hpp"
#include "mantafsi/core/Error.hpp"
#include "mantafsi/coupling/CoupledSimulation.hpp"
#include "mantafsi/coupling/Metrics.hpp"
#include "mantafsi/render/RenderError.hpp"
#include "mantafsi/render/Renderer.hpp"
#include "mantafsi/render/SnapshotFile.hpp"
#include "mantafsi/render/VtkWriter.hpp"
#include "mantafsi/runner/Provenance.hpp"

namespace mantafsi::runner {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

std::string rfc3339Now() {
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &utc);
    return buf;
}

/// Writes a file through a temporary name and a rename, so a reader never sees half of it.
void writeAtomically(const fs::path& path, const std::string& content) {
    const fs::path tmp = path.string() + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) throw std::runtime_error("cannot write " + path.filename().string());
        out << content;
        out.flush();
        if (!out) throw std::runtime_error("cannot write " + path.filename().string());
    }
    fs::rename(tmp, path);
}

/// Peak resident memory of this process so far, bytes (Linux reports ru_maxrss in KiB). For
/// `mantafsi run` that is the run's own peak; in the service it is the worker process's.
long long peakMemoryBytes() {
    rusage u{};
    return getrusage(RUSAGE_SELF, &u) == 0 ? static_cast<long long>(u.ru_maxrss) * 1024 : -1;
}

std::string timeTag(double t) {
    std::ostringstream os;
    os << "t" << std::fixed << std::setprecision(3) << t;
    return os.str();
}

json vec(const Vec3& v) { return json::array({v.x, v.y, v.z}); }

json averagesJson(const coupling::CycleAverages& a) {
    json j = {{"from", a.t0}, {"to", a.t1}, {"cycles", a.cycles}, {"meanForce", vec(a.meanForce)},
              {"thrustCoefficient", a.thrustCoefficient}, {"meanInputPower", a.meanInputPower},
              {"meanMotorPower", a.meanMotorPower}, {"meanForceBelowVapour", vec(a.meanForceBelowVapour)}};
    j["efficiency"] = a.efficiency ? json(*a.efficiency) : json(nullptr);
    return j;
}

json summaryJson(const coupling::RunSummary& s, const coupling::RunReference& ref, bool complete) {
    json j;
    j["complete"] = complete;
    j["steps"] = s.steps;
    j["endTime"] = s.endTime;
    j["reference"] = {{"speed", ref.speed}, {"density", ref.density}, {"span", ref.span}, {"meanChord", ref.meanChord},
                      {"rootChord", ref.rootChord}, {"frequency", ref.frequency}, {"panels", ref.panels},
                      {"interfacePoints", ref.interfacePoints}, {"mappingMaxWeight", ref.mappingMaxWeight},
                      {"wakePanelRows", ref.wakePanelRows}};
    j["lastCycle"] = s.lastCycle ? averagesJson(*s.lastCycle) : json(nullptr);
    j["allCycles"] = s.allCycles ? averagesJson(*s.allCycles) : json(nullptr);
    j["thrustCoefficient"] = s.lastCycle ? json(s.lastCycle->thrustCoefficient) : json(nullptr);
    j["efficiency"] = s.lastCycle && s.lastCycle->efficiency ? json(*s.lastCycle->efficiency) : json(nullptr);
    j["peakForce"] = vec(s.peakForce);
    j["heaveAmplitude"] = s.heaveAmplitude;
    j["tracked"] = json::array();
    for (const auto& t : s.tracked) j["tracked"].push_back({{"name", t.name}, {"amplitude", t.amplitude}, {"phaseLagDeg", t.phaseLagDeg}});
    j["ribPitch"] = json::array();
    for (const auto& t : s.ribPitch) j["ribPitch"].push_back({{"name", t.name}, {"amplitude", t.amplitude}, {"phaseLagDeg", t.phaseLagDeg}});
    if (s.tipRootAmplitudeRatio) j["tipRootAmplitudeRatio"] = *s.tipRootAmplitudeRatio;
    if (s.tipPhaseLagDeg) j["tipPhaseLagDeg"] = *s.tipPhaseLagDeg;
    j["fsi"] = {{"iterationsMean", s.fsiIterationsMean}, {"iterationsMax", s.fsiIterationsMax},
                {"iterationsTotal", s.fsiIterationsTotal}, {"unconvergedSteps", s.fsiUnconvergedSteps},
                {"mappingErrorMax", s.mappingErrorMax}};
    j["fsi"]["warnings"] = json::array();
    for (const auto& w : s.fsiWarnings) j["fsi"]["warnings"].push_back({{"step", w.step}, {"time", w.time}, {"message", w.message}});
    j["wallTime"] = {{"panels", s.wall.panels}, {"particles", s.wall.particles}, {"structure", s.wall.structure},
                     {"mapping", s.wall.mapping}, {"total", s.wall.total}};
    j["particlesAtEnd"] = s.particlesAtEnd;
    j["remesh"] = {{"steps", s.remeshes}, {"droppedStrength", s.remeshDroppedStrength}};
    // Where potential flow asks more suction of the water than it can give: the share of the
    // last cycle's thrust that comes from panels below the vapour pressure.
    const bool anyStep = s.lowestPressureStep > 0;
    json cav = {{"ambientPressure", ref.ambientPressure}, {"vapourPressure", ref.vapourPressure},
                {"floored", ref.floorAtVapourPressure},
                {"lowestPressure", anyStep ? json(s.lowestPressure) : json(nullptr)},
                {"lowestAbsolutePressure", anyStep ? json(ref.ambientPressure + s.lowestPressure) : json(nullptr)},
                {"lowestAt", anyStep ? json{{"step", s.lowestPressureStep}, {"time", s.lowestPressureTime}} : json(nullptr)},
                {"stepsBelowVapour", s.stepsBelowVapour}};
    cav["lastCycleThrustShare"] = nullptr;
    if (s.lastCycle && s.lastCycle->meanForce.x < 0.0) {
        // + 0.0: no panel below p_v gives 0 / −F = −0, which would print as "-0".
        cav["lastCycleThrustShare"] = s.lastCycle->meanForceBelowVapour.x / s.lastCycle->meanForce.x + 0.0;
    }
    j["cavitation"] = std::move(cav);
    return j;
}

/// timeseries.csv: one row per step, SI units in the header.
std::string timeseriesCsv(const std::vector<coupling::StepRecord>& steps, const coupling::RunReference& ref) {
    std::ostringstream os;
    os << std::setprecision(10);
    os << "step,t_s,Fx_N,Fy_N,Fz_N,Mx_Nm,My_Nm,Mz_Nm,CT,Pin_W,motor_angle_rad,motor_torque_Nm,motor_power_W,body_z_m";
    for (const auto& n : ref.trackedNames) os << ",dz_" << n << "_per_c";
    for (const auto& n : ref.ribNames) os << ",pitch_" << n << "_rad";
    os << ",fsi_iterations,fsi_residual_m,fsi_relative_residual,omega,fsi_converged,"
          "newton_iterations,mapping_error,particles,particle_substeps,particle_max_gradient_per_s,particles_remeshed,"
          "p_min_Pa,panels_below_vapour,Fx_below_vapour_N,wall_panels_s,wall_particles_s,wall_structure_s,wall_mapping_s,wall_total_s\n";
    for (const auto& r : steps) {
        os << r.step << ',' << r.time << ',' << r.force.x << ',' << r.force.y << ',' << r.force.z << ',' << r.moment.x << ','
           << r.moment.y << ',' << r.moment.z << ',' << r.thrustCoefficient << ',' << r.inputPower << ',' << r.motorAngle << ','
           << r.motorTorque << ',' << r.motorPower << ',' << r.bodyZ;
        for (double v : r.trackedZ) os << ',' << v;
        for (double v : r.ribPitch) os << ',' << v;
        os << ',' << r.fsiIterations << ',' << r.fsiResidual << ',' << r.fsiRelativeResidual << ','
           << r.omega << ',' << (r.fsiConverged ? 1 : 0) << ',' << r.newtonIterations << ',' << r.mappingError << ','
           << r.particles << ',' << r.particleSubsteps << ',' << r.particleMaxGradient << ',' << r.particlesRemeshed << ','
           << r.minimumPressure << ',' << r.panelsBelowVapour << ',' << r.forceBelowVapour.x << ',' << r.wall.panels << ','
           << r.wall.particles << ',' << r.wall.structure << ',' << r.wall.mapping << ','
           << r.wall.total << '\n';
    }
    return os.str();
}

/// timeseries.json: the same columns as arrays.
json timeseriesJson(const std::vector<coupling::StepRecord>& steps, const coupling::RunReference& ref) {
    json j;
    const auto column = [&](const char* name, auto get) {
        json a = json::array();
        for (const auto& r : steps) a.push_back(get(r));
        j[name] = std::move(a);
    };
    column("t", [](const auto& r) { return r.time; });
    column("Fx", [](const auto& r) { return r.force.x; });
    column("Fy", [](const auto& r) { return r.force.y; });
    column("Fz", [](const auto& r) { return r.force.z; });
    column("Mx", [](const auto& r) { return r.moment.x; });
    column("My", [](const auto& r) { return r.moment.y; });
    column("Mz", [](const auto& r) { return r.moment.z; });
    column("CT", [](const auto& r) { return r.thrustCoefficient; });
    column("Pin", [](const auto& r) { return r.inputPower; });
    column("motorAngle", [](const auto& r) { return r.motorAngle; });
    column("motorTorque", [](const auto& r) { return r.motorTorque; });
    column("motorPower", [](const auto& r) { return r.motorPower; });
    column("bodyZ", [](const auto& r) { return r.bodyZ; });
    column("fsiIterations", [](const auto& r) { return r.fsiIterations; });
    column("fsiResidual", [](const auto& r) { return r.fsiResidual; });
    column("fsiRelativeResidual", [](const auto& r) { return r.fsiRelativeResidual; });
    column("omega", [](const auto& r) { return r.omega; });
    column("fsiConverged", [](const auto& r) { return r.fsiConverged; });
    column("newtonIterations", [](const auto& r) { return r.newtonIterations; });
    column("mappingError", [](const auto& r) { return r.mappingError; });
    column("particles", [](const auto& r) { return r.particles; });
    column("particleSubsteps", [](const auto& r) { return r.particleSubsteps; });
    column("particleMaxGradient", [](const auto& r) { return r.particleMaxGradient; });
    column("particlesRemeshed", [](const auto& r) { return r.particlesRemeshed; });
    column("minimumPressure", [](const auto& r) { return r.minimumPressure; });
    column("panelsBelowVapour", [](const auto& r) { return r.panelsBelowVapour; });
    column("FxBelowVapour", [](const auto& r) { return r.forceBelowVapour.x; });
    column("wallPanels", [](const auto& r) { return r.wall.panels; });
    column("wallParticles", [](const auto& r) { return r.wall.particles; });
    column("wallStructure", [](const auto& r) { return r.wall.structure; });
    column("wallMapping", [](const auto& r) { return r.wall.mapping; });
    column("wallTotal", [](const auto& r) { return r.wall.total; });
    j["tracked"] = json::object();
    for (std::size_t k = 0; k < ref.trackedNames.size(); ++k) {
        json a = json::array();
        for (const auto& r : steps) a.push_back(k < r.trackedZ.size() ? r.trackedZ[k] : 0.0);
        j["tracked"][ref.trackedNames[k]] = std::move(a);
    }
    j["ribPitch"] = json::object();
    for (std::size_t k = 0; k < ref.ribNames.size(); ++k) {
        json a = json::array();
        for (const auto& r : steps) a.push_back(k < r.ribPitch.size() ? r.ribPitch[k] : 0.0);
        j["ribPitch"][ref.ribNames[k]] = std::move(a);
    }
    j["units"] = {{"t", "s"}, {"Fx", "N"}, {"Fy", "N"}, {"Fz", "N"}, {"Mx", "N m"}, {"My", "N m"}, {"Mz", "N m"},
                  {"CT", "1"}, {"Pin", "W"}, {"motorAngle", "rad"}, {"motorTorque", "N m"}, {"motorPower", "W"},
                  {"bodyZ", "m"}, {"tracked", "root chords"}, {"ribPitch", "rad"}, {"fsiResidual", "m"},
                  {"fsiRelativeResidual", "1"}, {"mappingError", "1"}, {"particleMaxGradient", "1/s"}, {"minimumPressure", "Pa"}, {"FxBelowVapour", "N"}, {"wallPanels", "s"}, {"wallParticles", "s"}, {"wallStructure", "s"},
                  {"wallMapping", "s"}, {"wallTotal", "s"}};
    return j;
}

/// Renders and exports the snapshots requested at the current step.
class SnapshotWriter {
public:
    SnapshotWriter(const model::Case& c, const fs::path& dir, std::vector<Artifact>& artifacts)
        : case_(c), dir_(dir), artifacts_(artifacts) {
        const long steps = c.stepCount();
        for (double t : c.outputs.snapshotTimes) {
            const long n = std::clamp<long>(std::lround(t / c.numerics.timeStep), 1, steps);
            steps_.insert(n);
        }
        for (const auto& img : c.outputs.images) {
            for (const auto& l : img.layers) needQ_ |= l == "q" || l == "slice";
        }
        needQ_ |= c.outputs.vtk;
    }

    /// Whether step `step` gets a snapshot; `last`: the run ends with it.
    bool wants(long step, bool last) const { return steps_.count(step) > 0 || (last && case_.outputs.snapshotAtEnd); }

    void write(const coupling::CoupledSimulation& sim, const ProgressCallback& progress, Progress p) {
        p.stage = "snapshot";
        if (progress) progress(p);
        const snapshot::Snapshot s = sim.snapshot(needQ_, case_.outputs.qGridSpacing);
        const std::string tag = timeTag(s.time);
        const std::string snapName = "snapshot-" + tag + ".mfsnap";
        render::writeSnapshotFile(dir_ / snapName, s);
        artifacts_.push_back({snapName, "application/octet-stream", "snapshot"});
        if (case_.outputs.vtk) {
            for (const auto& e : render::writeVtkFiles(s, dir_, "vtk-" + tag)) {
                pvd_.push_back(e);
                artifacts_.push_back({e.file, "application/xml", "vtk"});
            }
            std::ostringstream os;
            render::writePvd(os, pvd_);
            writeAtomically(dir_ / "result.pvd", os.str());
            if (!pvdListed_) {
                artifacts_.push_back({"result.pvd", "application/xml", "vtk"});
                pvdListed_ = true;
            }
        }
        for (const auto& img : case_.outputs.images) {
            render::RenderOptions o;
            o.width = img.width;
            o.height = img.height;
            o.qIso = img.q;
            o.view = render::parseViewPreset(img.view).value_or(render::ViewPreset::Iso);
            o.layers = 0;
            for (const auto& l : img.layers) o.layers |= l == "body" ? render::kLayerSurface : render::parseLayers(l);
            if ((o.layers & (render::kLayerQ | render::kLayerSlice)) && !s.grid) {
                // No particles yet, so no vortex structures to show: draw what exists.
                o.layers &= ~(render::kLayerQ | render::kLayerSlice);
                if (o.layers == 0) o.layers = render::kLayerSurface;
            }
            if ((o.layers & render::kLayerParticles) && s.particles.position.empty()) {
                o.layers &= ~render::kLayerParticles;
                if (o.layers == 0) o.layers = render::kLayerSurface;
            }
            const std::string name = "image-" + img.name + "-" + tag + ".png";
            render::writePng(render::renderSnapshot(s, o), dir_ / name);
            artifacts_.push_back({name, "image/png", "image"});
        }
    }

private:
    const model::Case& case_;
    fs::path dir_;
    std::vector<Artifact>& artifacts_;
    std::set<long> steps_;
    bool needQ_ = false;
    std::vector<render::PvdEntry> pvd_;
    bool pvdListed_ = false;
};

/// numerics.untilPeriodic after step records.back(): when that step ends a whole cycle past the
/// case's `cycles` (and the second), compares it with the cycle before; records the comparison in
/// `report` and says whether the run is periodic.
bool periodicNow(const model::Case& c, const std::vector<coupling::StepRecord>& records, const coupling::RunReference& ref,
                 json& report) {
    const auto& until = *c.numerics.untilPeriodic;
    const double f = c.motion.frequency;
    const double dt = c.numerics.timeStep;
    const double t = records.back().time;
    const int whole = static_cast<int>(std::floor((t + 0.5 * dt) * f));
    // Only the step nearest the end of cycle `whole` ends it.
    if (whole < 1 || std::abs(t - whole / f) > 0.5 * dt) return false;
    if (report.is_null()) {
        report = {{"reached", false}, {"cycles", whole}, {"tolerance", until.tolerance}, {"maxCycles", until.maxCycles},
                  {"thrustChange", nullptr}, {"powerChange", nullptr}};
    }
    report["cycles"] = whole;
    const int least = std::max(2, static_cast<int>(std::ceil(c.numerics.cycles.value_or(2.0) - 1e-9)));
    if (whole < least) return false;
    const auto p = coupling::periodicity(records, ref, whole);
    if (!p) return false;
    report["thrustChange"] = p->thrustChange;
    report["powerChange"] = p->powerChange;
    report["reached"] = p->reached(until.tolerance);
    return p->reached(until.tolerance);
}

/// numerics.untilSteady after step records.back(): when that step ends a chord of travel at or
/// past the case's endTime, compares the mean force of the chords of travel so far; records the
/// comparison in `report` and says whether the force has settled.
bool steadyNow(const model::Case& c, const std::vector<coupling::StepRecord>& records, const coupling::RunReference& ref,
               json& report) {
    const auto& until = *c.numerics.untilSteady;
    const double window = ref.rootChord / ref.speed;
    const double dt = c.numerics.timeStep;
    const double t = records.back().time;
    const int whole = static_cast<int>(std::floor((t + 0.5 * dt) / window));
    // Only the step nearest the end of chord `whole` ends it.
    if (whole < 1 || std::abs(t - whole * window) > 0.5 * dt) return false;
    if (report.is_null()) {
        report = {{"reached", false}, {"window", window}, {"chords", whole}, {"tolerance", until.tolerance},
                  {"requiredChords", until.chords}, {"maxTime", until.maxTime}, {"changes", json::array()},
                  {"meanForce", nullptr}};
    }
    report["chords"] = whole;
    const auto st = coupling::steadiness(records, ref, window);
    if (!st) return false;
    report["meanForce"] = {st->meanForce.x, st->meanForce.y, st->meanForce.z};
    report["from"] = (whole - 1) * window;
    report["to"] = whole * window;
    // The last few comparisons, newest last: enough to see the trend without the start-up's.
    json changes = json::array();
    const std::size_t shown = std::min<std::size_t>(st->changes.size(), static_cast<std::size_t>(until.chords) + 2);
    for (std::size_t k = st->changes.size() - shown; k < st->changes.size(); ++k) changes.push_back(st->changes[k]);
    report["changes"] = changes;
    const bool least = t >= c.numerics.endTime.value_or(0.0) - 0.5 * dt;
    const bool reached = st->reached(until.tolerance, until.chords);
    report["reached"] = reached;
    return reached && least;
}

/// Fails the run with energy-balance-violated at the step that ends a whole cycle whose averages
/// break the energy balance (coupling::energyBalanceViolation), from the second cycle on: the
/// first holds the start-up, in which the water near the body gains kinetic energy.
void checkEnergyBalance(const model::Case& c, const std::vector<coupling::StepRecord>& records, const coupling::RunReference& ref) {
    if (!ref.driven || ref.frequency <= 0.0 || records.empty()) return;
    const double dt = c.numerics.timeStep;
    const double t = records.back().time;
    const int whole = static_cast<int>(std::floor((t + 0.5 * dt) * ref.frequency));
    if (whole < 2 || std::abs(t - whole / ref.frequency) > 0.5 * dt) return;
    const auto cycle = coupling::wholeCycle(records, ref, whole);
    if (!cycle) return;
    if (const auto why = coupling::energyBalanceViolation(*cycle, ref)) {
        throw NumericalError(FailureKind::EnergyBalanceViolated, *why, records.back().step);
    }
}

}  // namespace

Outcome runCase(const json& normalizedCase, const fs::path& outDir, const Options& options, const ProgressCallback& progress,
                const std::atomic<bool>& cancel) {
    Outcome out;
    const auto started = Clock::now();
    const std::string startedAt = rfc3339Now();
    std::vector<coupling::StepRecord> records;
    std::optional<coupling::CoupledSimulation> sim;
    bool complete = false;
    // numerics.untilPeriodic: the last comparison of two whole cycles, for summary.json.
    json periodicity;
    // numerics.untilSteady: the last comparison of chords of travel, for summary.json.
    json steadiness;

    const int threads = options.threads > 0 ? options.threads : normalizedCase["numerics"].value("threads", 0);
    if (threads > 0) omp_set_num_threads(threads);

    const auto finish = [&](const std::string& statusName) {
        // Partial or complete: write what exists, and say which.
        try {
            json prov = provenance(normalizedCase);
            prov["threads"] = threads > 0 ? threads : omp_get_max_threads();
            prov["started"] = startedAt;
            prov["finished"] = rfc3339Now();
            prov["wallSeconds"] = std::chrono::duration<double>(Clock::now() - started).count();
            prov["peakMemoryBytes"] = peakMemoryBytes();
            prov["status"] = statusName;
            writeAtomically(outDir / "provenance.json", prov.dump(2) + "\n");
            out.artifacts.push_back({"provenance.json", "application/json", "provenance"});
            if (sim) {
                writeAtomically(outDir / "timeseries.csv", timeseriesCsv(records, sim->reference()));
                out.artifacts.push_back({"timeseries.csv", "text/csv", "timeseries"});
                writeAtomically(outDir / "timeseries.json", timeseriesJson(records, sim->reference()).dump() + "\n");
                out.artifacts.push_back({"timeseries.json", "application/json", "timeseries"});
                const bool heaving = normalizedCase["motion"]["kind"] == "heave";
                out.summary = summaryJson(coupling::summarize(records, sim->reference(), heaving), sim->reference(), complete);
            } else {
                out.summary = {{"complete", false}, {"steps", 0}};
            }
            out.summary["status"] = statusName;
            out.summary["peakMemoryBytes"] = peakMemoryBytes();
            out.summary["caseName"] = normalizedCase["name"];
            if (!periodicity.is_null()) out.summary["periodicity"] = periodicity;
            if (!steadiness.is_null()) out.summary["steadiness"] = steadiness;
            if (!out.failureKind.empty()) out.summary["failure"] = {{"kind", out.failureKind}, {"message", out.message}, {"step", out.failedStep}};
            writeAtomically(outDir / "summary.json", out.summary.dump(2) + "\n");
            out.artifacts.push_back({"summary.json", "application/json", "summary"});
        } catch (const std::exception& e) {
            out.status = Outcome::Status::Failed;
            out.failureKind = "io-error";
            out.message = std::string("could not write the results: ") + e.what();
        }
    };

    try {
        fs::create_directories(outDir);
        writeAtomically(outDir / "case.json", normalizedCase.dump(2) + "\n");
        out.artifacts.push_back({"case.json", "application/json", "provenance"});

        Progress p;
        p.stage = "building";
        if (progress) progress(p);
        const model::Case c = caseio::toCaseModel(normalizedCase);
        sim.emplace(c);
        SnapshotWriter snapshots(c, outDir, out.artifacts);
        p.steps = sim->stepCount();
        p.stage = "time loop";
        if (progress) progress(p);
        const auto loopStart = Clock::now();
        while (sim->step() < sim->stepCount()) {
            if (cancel.load()) {
                out.status = Outcome::Status::Cancelled;
                out.failureKind = failureKindName(FailureKind::Cancelled);
                out.message = "stopped on request after step " + std::to_string(sim->step());
                break;
            }
            const double elapsed = std::chrono::duration<double>(Clock::now() - started).count();
            if (options.wallTimeLimitSeconds > 0.0 && elapsed > options.wallTimeLimitSeconds) {
                throw NumericalError(FailureKind::WallTimeExceeded,
                                     "the run exceeded its wall-time limit of " + std::to_string(options.wallTimeLimitSeconds) + " s",
                                     sim->step());
            }
            const coupling::StepRecord& r = sim->advance();
            records.push_back(r);
            checkEnergyBalance(c, records, sim->reference());
            // numerics.untilPeriodic / untilSteady: the run ends at this step.
            const bool settled = (c.numerics.untilPeriodic && periodicNow(c, records, sim->reference(), periodicity)) ||
                                  (c.numerics.untilSteady && steadyNow(c, records, sim->reference(), steadiness));
            const double loopElapsed = std::chrono::duration<double>(Clock::now() - loopStart).count();
            p.step = sim->step();
            p.fraction = static_cast<double>(p.step) / static_cast<double>(p.steps);
            p.simulatedTime = r.time;
            p.particles = r.particles;
            p.fsiIterations = r.fsiIterations;
            p.warning = r.fsiWarning;
            p.warnings += r.fsiWarning.empty() ? 0 : 1;
            p.etaSeconds = loopElapsed / static_cast<double>(p.step) * static_cast<double>(p.steps - p.step);
            if (snapshots.wants(p.step, settled || p.step == p.steps)) snapshots.write(*sim, progress, p);
            p.stage = "time loop";
            if (progress) progress(p);
            if (settled) break;
        }
        complete = out.status == Outcome::Status::Completed;
    } catch (const NumericalError& e) {
        out.status = e.kind() == FailureKind::Cancelled ? Outcome::Status::Cancelled : Outcome::Status::Failed;
        out.failureKind = failureKindName(e.kind());
        out.message = e.what();
        out.failedStep = e.step() >= 0 ? e.step() : (sim ? sim->step() + 1 : -1);
    } catch (const render::RenderError& e) {
        out.status = Outcome::Status::Failed;
        out.failureKind = "render-failed";
        out.message = e.what();
    } catch (const std::exception& e) {
        // Anything else is a bug or a resource problem; the message stays generic for users
        // (no internal paths), the detail goes to the run's log.
        out.status = Outcome::Status::Failed;
        out.failureKind = "internal-error";
        out.message = std::string("internal error: ") + e.what();
    }
    const char* statusName = out.status == Outcome::Status::Completed ? "successful"
                             : out.status == Outcome::Status::Cancelled ? "dismissed"
                                                                         : "failed";
    finish(statusName);
    if (progress) {
        Progress p;
        p.stage = "done";
        p.fraction = complete ? 1.0 : (sim && sim->stepCount() ? static_cast<double>(sim->step()) / sim->stepCount() : 0.0);
        p.step = sim ? sim->step() : 0;
        p.steps = sim ? sim->stepCount() : 0;
        progress(p);
    }
    return out;
}

}  // namespace mantafsi::runner
