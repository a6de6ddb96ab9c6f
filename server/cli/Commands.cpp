#include "Commands.hpp"
#include "ServiceCommands.hpp"
#include "SlurmSweep.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <mutex>
#include <thread>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "mantafsi/caseio/FileReferences.hpp"
#include "mantafsi/caseio/Presets.hpp"
#include "mantafsi/caseio/Sweep.hpp"
#include "mantafsi/caseio/Validation.hpp"
#include "mantafsi/geometry/LiftingSurface.hpp"
#include "mantafsi/render/RenderError.hpp"
#include "mantafsi/render/Renderer.hpp"
#include "mantafsi/runner/Runner.hpp"
#include "mantafsi/store/FileOps.hpp"

namespace mantafsi::cli {

namespace {

constexpr const char* kExitCodesHelp =
    "Exit codes: 0 success, 1 invalid case, 2 usage error, 3 run failed (numerical), "
    "4 file error, 130 interrupted (partial result kept, marked incomplete).";

/// Reads a case argument: a file path, "-" for standard input, or "preset:NAME".
bool readCaseText(const std::string& arg, std::string& text, std::string& error) {
    if (arg.rfind("preset:", 0) == 0) {
        const auto preset = caseio::findPreset(arg.substr(7));
        if (!preset) {
            error = "no preset named '" + arg.substr(7) + "'; see `mantafsi presets`";
            return false;
        }
        text = std::string(preset->text);
        return true;
    }
    std::ostringstream os;
    if (arg == "-") {
        os << std::cin.rdbuf();
    } else {
        std::ifstream in(arg, std::ios::binary);
        if (!in) {
            error = "cannot read '" + arg + "'";
            return false;
        }
        os << in.rdbuf();
    }
    text = os.str();
    return true;
}

/// Validates the text of case argument `arg`, reading the files it names (/geometry/surfaceMesh/file,
/// /geometry/airfoils/N/file) relative to the case file's directory (the working directory for
/// standard input and presets). Files are read only once the text has passed the size, nesting
/// and syntax checks and its references were found unsent.
caseio::ValidationReport validateCaseArg(const std::string& arg, const std::string& text, nlohmann::json* normalized) {
    const caseio::ValidationLimits limits;
    auto report = caseio::validateCaseText(text, limits, normalized);
    const bool unsent = std::any_of(report.errors.begin(), report.errors.end(), [](const caseio::ValidationError& e) {
        return e.pointer.size() > 5 && e.pointer.compare(e.pointer.size() - 5, 5, "/file") == 0;
    });
    if (!unsent) return report;
    const bool onDisk = arg != "-" && arg.rfind("preset:", 0) != 0;
    const std::filesystem::path base = onDisk ? std::filesystem::path(arg).parent_path() : std::filesystem::path();
    const auto lookup = [&](const std::string& name, std::string& why) -> std::optional<std::string> {
        const std::filesystem::path path = base / name;
        std::ifstream in(path, std::ios::binary);
        if (!in) {
            why = "cannot be read at '" + path.string() + "'";
            return std::nullopt;
        }
        std::string content(limits.maxDocumentBytes + 1, '\0');
        in.read(content.data(), static_cast<std::streamsize>(content.size()));
        content.resize(static_cast<std::size_t>(in.gcount()));
        if (content.size() > limits.maxDocumentBytes) {
            why = "at '" + path.string() + "' is larger than the case limit of " + std::to_string(limits.maxDocumentBytes) + " bytes";
            return std::nullopt;
        }
        return content;
    };
    nlohmann::json document = nlohmann::json::parse(text);
    auto resolution = caseio::resolveFileReferences(document, lookup);
    if (!resolution.errors.empty()) {
        report.errors = std::move(resolution.errors);
        return report;
    }
    report = caseio::validateCase(document, limits, normalized);
    caseio::pointErrorsAtFiles(report.errors, resolution.resolved);
    return report;
}

void printErrors(const caseio::ValidationReport& report, std::ostream& out) {
    for (const auto& e : report.errors) {
        out << (e.pointer.empty() ? std::string("(document)") : e.pointer) << ": " << e.message << '\n';
    }
}

/// Reads and validates a case for a command that needs a valid one: kExitOk with `normalized`
/// filled, or the exit code after printing why (`notDone` says what the command skipped).
int loadValidCase(const std::string& caseArg, nlohmann::json& normalized, const char* notDone) {
    std::string text, error;
    if (!readCaseText(caseArg, text, error)) {
        std::cerr << "mantafsi: " << error << '\n';
        return kExitIo;
    }
    const auto report = validateCaseArg(caseArg, text, &normalized);
    if (!report.valid()) {
        printErrors(report, std::cerr);
        std::cerr << "mantafsi: the case is not valid; " << notDone << '\n';
        return kExitInvalidCase;
    }
    return kExitOk;
}

int commandValidate(const std::string& caseArg, bool asJson) {
    std::string text, error;
    if (!readCaseText(caseArg, text, error)) {
        std::cerr << "mantafsi: " << error << '\n';
        return kExitIo;
    }
    const auto report = validateCaseArg(caseArg, text, nullptr);
    if (asJson) {
        nlohmann::json out = {{"valid", report.valid()}, {"errors", nlohmann::json::array()}};
        for (const auto& e : report.errors) out["errors"].push_back({{"pointer", e.pointer}, {"message", e.message}});
        if (report.valid()) {
            out["estimate"] = {{"coreSeconds", report.cost.coreSeconds}, {"steps", report.cost.steps},
                               {"panels", report.cost.panels}, {"particlesAtEnd", report.cost.particlesAtEnd},
                               {"memoryBytes", report.cost.memoryBytes}};
        }
        std::cout << out.dump(2) << '\n';
    } else if (report.valid()) {
        std::cout << "valid (" << report.cost.steps << " steps, " << report.cost.panels << " panels, estimated "
                  << report.cost.coreSeconds / 60.0 << " core-minutes)\n";
    } else {
        printErrors(report, std::cout);
        std::cout << report.errors.size() << (report.errors.size() == 1 ? " error\n" : " errors\n");
    }
    return report.valid() ? kExitOk : kExitInvalidCase;
}

/// Prints the panel surface of a case's geometry, its half y >= 0, as a Plot3D grid: what
/// geometry kind "mesh" reads, to edit a generated fin in a meshing tool and bring it back.
int commandMesh(const std::string& caseArg) {
    nlohmann::json normalized;
    if (const int rc = loadValidCase(caseArg, normalized, "no mesh was written"); rc != kExitOk) return rc;
    const auto kase = caseio::toCaseModel(normalized);
    geometry::writePlot3d(std::cout, geometry::halfModelGrid(geometry::buildLiftingSurface(kase.geometry)));
    return kExitOk;
}

int commandPresets(const std::string& name) {
    if (name.empty()) {
        for (const auto& p : caseio::presets()) std::cout << p.name << "\t" << p.description << '\n';
        return kExitOk;
    }
    const auto preset = caseio::findPreset(name);
    if (!preset) {
        std::cerr << "mantafsi: no preset named '" << name << "'; available:";
        for (const auto& p : caseio::presets()) std::cerr << ' ' << p.name;
        std::cerr << '\n';
        return kExitUsage;
    }
    std::cout << preset->text;
    return kExitOk;
}

std::atomic<bool> gStopRequested{false};

extern "C" void onStopSignal(int) { gStopRequested.store(true); }

std::string formatDuration(double seconds) {
    const long s = std::lround(std::max(0.0, seconds));
    char buf[32];
    if (s >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
    else if (s >= 60) std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
    else std::snprintf(buf, sizeof buf, "%lds", s);
    return buf;
}

/// Prints one progress line per step on a terminal (rewritten in place), about fifty lines per
/// run otherwise (logs stay readable).
class ProgressPrinter {
public:
    explicit ProgressPrinter(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}

    void operator()(const runner::Progress& p) {
        if (quiet_) return;
        if (p.stage == "building" || p.stage == "snapshot") {
            std::fprintf(stderr, "%s%s...\n", tty_ && open_ ? "\n" : "", p.stage == "building" ? "building the models" : "writing a snapshot");
            open_ = false;
            return;
        }
        if (p.stage == "done") {
            if (open_) std::fputc('\n', stderr);
            open_ = false;
            return;
        }
        if (p.steps <= 0 || p.step == 0) return;
        if (!p.warning.empty()) {
            // Every warning gets its own line, on a terminal too: a user should see each step
            // the coupling accepted unconverged, not only the count in summary.json.
            std::fprintf(stderr, "%swarning: %s\n", tty_ && open_ ? "\n" : "", p.warning.c_str());
            open_ = false;
        }
        const long every = std::max<long>(1, p.steps / 50);
        if (!tty_ && p.step % every != 0 && p.step != p.steps) return;
        std::fprintf(stderr, "%sstep %ld/%ld (%5.1f%%)  t = %.4g s  particles %ld  FSI iterations %d  ETA %s%s",
                     tty_ ? "\r" : "", p.step, p.steps, 100.0 * p.fraction, p.simulatedTime, p.particles, p.fsiIterations,
                     formatDuration(p.etaSeconds).c_str(), tty_ ? "   " : "\n");
        std::fflush(stderr);
        open_ = tty_;
    }

private:
    bool quiet_;
    bool tty_;
    bool open_ = false;
};

/// Appends one JSON line per progress report (at most two a second, plus every stage change
/// and the end) to a file, flushed each time: a Slurm job's progress, followed by the service.
class ProgressFile {
public:
    explicit ProgressFile(const std::string& path) {
        if (!path.empty()) file_ = std::fopen(path.c_str(), "a");
    }
    ~ProgressFile() {
        if (file_) std::fclose(file_);
    }
    ProgressFile(const ProgressFile&) = delete;
    ProgressFile& operator=(const ProgressFile&) = delete;

    void operator()(const runner::Progress& p) {
        if (!file_) return;
        const auto now = std::chrono::steady_clock::now();
        const bool stageChanged = p.stage != lastStage_;
        if (!stageChanged && p.step != p.steps && now - last_ < std::chrono::milliseconds(500)) return;
        last_ = now;
        lastStage_ = p.stage;
        std::string m = p.stage.empty() ? std::string("running") : p.stage;
        if (p.steps > 0) m += ": step " + std::to_string(p.step) + " of " + std::to_string(p.steps);
        if (p.warnings > 0) {
            m += " (" + std::to_string(p.warnings) + (p.warnings == 1 ? " step" : " steps") +
                 " accepted unconverged, see summary.json fsi.warnings)";
        }
        const nlohmann::json line = {{"percent", 100.0 * std::clamp(p.fraction, 0.0, 1.0)}, {"message", m},
                                     {"step", p.step}, {"steps", p.steps}};
        std::fprintf(file_, "%s\n", line.dump().c_str());
        std::fflush(file_);
    }

private:
    std::FILE* file_ = nullptr;
    std::chrono::steady_clock::time_point last_{};
    std::string lastStage_;
};

/// outcome.json for a Slurm job: how the run ended and every file it wrote (the service
/// registers these, as it registers a local run's Outcome).
void writeOutcomeFile(const std::string& path, const runner::Outcome& o) {
    if (path.empty()) return;
    nlohmann::json j = {{"status", o.status == runner::Outcome::Status::Completed   ? "completed"
                                   : o.status == runner::Outcome::Status::Cancelled ? "cancelled"
                                                                                    : "failed"},
                        {"failureKind", o.failureKind},
                        {"message", o.message},
                        {"failedStep", o.failedStep},
                        {"artifacts", nlohmann::json::array()}};
    for (const auto& a : o.artifacts) j["artifacts"].push_back({{"name", a.name}, {"mediaType", a.mediaType}, {"role", a.role}});
    try {
        store::writeFileAtomically(path, j.dump(2) + "\n");
    } catch (const std::exception& e) {
        std::cerr << "mantafsi: cannot write " << path << ": " << e.what() << '\n';
    }
}

/// A run whose potential flow asked for more suction than water gives: say how much of its
/// thrust rests on that (summary.json cavitation).
void warnIfBelowVapourPressure(const nlohmann::json& s) {
    if (!s.contains("cavitation")) return;
    const auto& c = s["cavitation"];
    const long below = c.value("stepsBelowVapour", 0L);
    if (below <= 0) return;
    std::cerr << "mantafsi: warning: on " << below << " of " << s.value("steps", 0L)
              << " steps potential flow put a panel's pressure below the water's vapour pressure ("
              << c.value("vapourPressure", 0.0) << " Pa; lowest " << c.value("lowestAbsolutePressure", 0.0)
              << " Pa absolute at t = " << c["lowestAt"].value("time", 0.0) << " s)";
    if (c.contains("lastCycleThrustShare") && c["lastCycleThrustShare"].is_number())
        std::cerr << "; those panels carry " << 100.0 * c["lastCycleThrustShare"].get<double>()
                  << " % of the last cycle's thrust";
    std::cerr << (c.value("floored", false) ? " (held at the vapour pressure: flow.floorAtVapourPressure)"
                                            : "; real water cavitates or separates there (docs/physics.md, Known limits)")
              << '\n';
}

int commandRun(const std::string& caseArg, const std::string& outDir, int threads, bool quiet,
               const std::string& progressFile, const std::string& outcomeFile) {
    nlohmann::json normalized;
    if (const int rc = loadValidCase(caseArg, normalized, "nothing was run"); rc != kExitOk) return rc;
    std::signal(SIGINT, onStopSignal);
    std::signal(SIGTERM, onStopSignal);
    ProgressPrinter printer(quiet);
    ProgressFile progressLines(progressFile);
    runner::Options options;
    options.threads = threads;
    const auto onProgress = [&](const runner::Progress& p) {
        printer(p);
        progressLines(p);
    };
    const auto outcome = runner::runCase(normalized, outDir, options, onProgress, gStopRequested);
    writeOutcomeFile(outcomeFile, outcome);
    const auto& s = outcome.summary;
    const auto number = [&](const char* key) -> std::string {
        if (!s.contains(key) || s[key].is_null()) return "n/a";
        std::ostringstream os;
        os << s[key].get<double>();
        return os.str();
    };
    switch (outcome.status) {
        case runner::Outcome::Status::Completed:
            std::cout << "successful: " << s.value("steps", 0L) << " steps; C_T = " << number("thrustCoefficient")
                      << ", efficiency = " << number("efficiency") << " (last cycle); results in " << outDir << '\n';
            if (s.contains("periodicity")) {
                const auto& p = s["periodicity"];
                if (p.value("reached", false)) {
                    std::cout << "periodic after " << p.value("cycles", 0) << " cycles (C_T and input power within "
                              << 100.0 * p.value("tolerance", 0.0) << " % of the cycle before)\n";
                } else {
                    std::cerr << "mantafsi: warning: not periodic after " << p.value("cycles", 0)
                              << " cycles (numerics.untilPeriodic.maxCycles); summary.json periodicity has the last changes\n";
                }
            }
            warnIfBelowVapourPressure(s);
            if (s.contains("steadiness")) {
                const auto& st = s["steadiness"];
                if (st.value("reached", false)) {
                    const auto& f = st["meanForce"];
                    const double size = std::hypot(f[0].get<double>(), f[1].get<double>(), f[2].get<double>());
                    std::cout << "steady after " << st.value("chords", 0) << " chords of travel (the last "
                              << st.value("requiredChords", 0) << " changes of the mean force from one chord to the next within "
                              << 100.0 * st.value("tolerance", 0.0) << " %): |mean force| " << size << " N over the last chord\n";
                } else {
                    std::cerr << "mantafsi: warning: the force has not settled after " << st.value("chords", 0)
                              << " chords of travel (numerics.untilSteady.maxTime); summary.json steadiness has the last changes\n";
                }
            }
            return kExitOk;
        case runner::Outcome::Status::Cancelled:
            std::cerr << "mantafsi: stopped after step " << s.value("steps", 0L) << "; partial results (marked incomplete) in "
                      << outDir << '\n';
            return kExitInterrupted;
        case runner::Outcome::Status::Failed:
            break;
    }
    std::cerr << "mantafsi: the run failed (" << outcome.failureKind << "): " << outcome.message
              << "; partial results in " << outDir << '\n';
    return kExitRunFailed;
}

/// A --vary value list "P=v1,v2,…": each value is JSON if it parses (numbers, true, "x"), else a string.
bool parseVary(const std::string& spec, std::string& pointer, nlohmann::json& values, std::string& error) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || spec[0] != '/') {
        error = "--vary needs POINTER=v1,v2,… with a JSON pointer such as /structure/stiffnessFactor, got '" + spec + "'";
        return false;
    }
    pointer = spec.substr(0, eq);
    values = nlohmann::json::array();
    std::stringstream list(spec.substr(eq + 1));
    for (std::string item; std::getline(list, item, ',');) {
        const auto parsed = nlohmann::json::parse(item, nullptr, false);
        values.push_back(parsed.is_discarded() ? nlohmann::json(item) : parsed);
    }
    if (values.empty()) {
        error = "--vary " + pointer + " has no values";
        return false;
    }
    return true;
}

std::string csvCell(const nlohmann::json& v) {
    if (v.is_null()) return "";
    if (v.is_string()) return v.get<std::string>();
    return v.dump();
}

/// |mean force| of a summary's cycle block (N; null when absent), the quantity of SPEC §9's
/// mesh-independence study.
nlohmann::json meanForceMagnitude(const nlohmann::json& cycle) {
    if (!cycle.is_object() || !cycle.contains("meanForce") || !cycle["meanForce"].is_array()) return nullptr;
    double sum = 0.0;
    for (const auto& c : cycle["meanForce"]) sum += c.get<double>() * c.get<double>();
    return std::sqrt(sum);
}

int commandSweep(const std::string& baseArg, const std::vector<std::string>& varySpecs, const std::string& sweepFile,
                 const std::string& outDir, int parallel, bool quiet, const std::string& executor,
                 const SlurmSweepSettings& slurmSettings) {
    nlohmann::json sweep;
    std::string text, error;
    if (!sweepFile.empty()) {
        if (!readCaseText(sweepFile, text, error)) {
            std::cerr << "mantafsi: " << error << '\n';
            return kExitIo;
        }
        sweep = nlohmann::json::parse(text, nullptr, false);
        if (sweep.is_discarded()) {
            std::cerr << "mantafsi: " << sweepFile << " is not valid JSON\n";
            return kExitInvalidCase;
        }
        // The base may name a preset instead of spelling the case out.
        if (sweep.contains("base") && sweep["base"].is_string()) {
            if (!readCaseText(sweep["base"].get<std::string>(), text, error)) {
                std::cerr << "mantafsi: /base: " << error << '\n';
                return kExitInvalidCase;
            }
            sweep["base"] = nlohmann::json::parse(text, nullptr, false);
        }
    } else {
        if (baseArg.empty() || varySpecs.empty()) {
            std::cerr << "mantafsi: give BASE and at least one --vary POINTER=v1,v2,… (or --file SWEEP.json)\n";
            return kExitUsage;
        }
        if (!readCaseText(baseArg, text, error)) {
            std::cerr << "mantafsi: " << error << '\n';
            return kExitIo;
        }
        sweep["base"] = nlohmann::json::parse(text, nullptr, false);
        sweep["vary"] = nlohmann::json::object();
        for (const auto& spec : varySpecs) {
            std::string pointer;
            nlohmann::json values;
            if (!parseVary(spec, pointer, values, error)) {
                std::cerr << "mantafsi: " << error << '\n';
                return kExitUsage;
            }
            sweep["vary"][pointer] = values;
        }
    }
    constexpr std::size_t kMaxCases = 10000;
    const auto expansion = caseio::expandSweep(sweep, kMaxCases);
    if (!expansion.errors.empty()) {
        for (const auto& e : expansion.errors) std::cerr << (e.pointer.empty() ? "(sweep)" : e.pointer) << ": " << e.message << '\n';
        return kExitInvalidCase;
    }
    // Every case is validated before any runs: a sweep is all valid or not started.
    std::vector<nlohmann::json> normalized(expansion.cases.size());
    std::vector<double> cost(expansion.cases.size(), 0.0);
    bool allValid = true;
    for (std::size_t i = 0; i < expansion.cases.size(); ++i) {
        const auto report = caseio::validateCase(expansion.cases[i].document, caseio::ValidationLimits{}, &normalized[i]);
        cost[i] = report.cost.coreSeconds;
        for (const auto& e : report.errors) {
            std::cerr << "case " << i << ": " << (e.pointer.empty() ? "(document)" : e.pointer) << ": " << e.message << '\n';
            allValid = false;
        }
    }
    if (!allValid) return kExitInvalidCase;

    std::signal(SIGINT, onStopSignal);
    std::signal(SIGTERM, onStopSignal);
    const std::size_t n = expansion.cases.size();
    const int workers = std::max(1, std::min<int>(parallel, static_cast<int>(n)));
    const int hw = std::max(1u, std::thread::hardware_concurrency());
    // Cores are shared: each of the parallel cases gets an equal part of them.
    const int threadsPerCase = std::max(1, hw / workers);
    std::vector<runner::Outcome> outcomes(n);
    std::mutex lock;
    std::size_t next = 0, done = 0;
    const auto caseDir = [&](std::size_t i) {
        std::ostringstream os;
        os << "case-" << std::setw(3) << std::setfill('0') << i;
        return os.str();
    };
    const auto report = [&](std::size_t i, const runner::Outcome& outcome) {
        if (quiet) return;
        std::string params;
        for (const auto& [p, v] : expansion.cases[i].parameters) params += " " + p + "=" + csvCell(v);
        const char* status = outcome.status == runner::Outcome::Status::Completed ? "successful"
                             : outcome.status == runner::Outcome::Status::Cancelled ? "dismissed" : "failed";
        std::fprintf(stderr, "[%zu/%zu] %s%s: %s%s%s\n", done, n, caseDir(i).c_str(), params.c_str(), status,
                     outcome.failureKind.empty() || outcome.status != runner::Outcome::Status::Failed ? "" : " ",
                     outcome.status == runner::Outcome::Status::Failed ? outcome.failureKind.c_str() : "");
    };
    if (executor == "slurm") {
        std::vector<std::string> dirs(n);
        for (std::size_t i = 0; i < n; ++i) dirs[i] = caseDir(i);
        if (!quiet)
            std::fprintf(stderr, "sweep: %zu cases as Slurm jobs, at most %d in the queue, %d CPU(s) each\n", n,
                         workers, slurmSettings.cpusPerJob);
        outcomes = runSweepOnSlurm(normalized, cost, outDir, dirs, workers, slurmSettings, gStopRequested,
                                   [&](std::size_t i, const runner::Outcome& o) {
                                       ++done;
                                       report(i, o);
                                   });
    } else if (!quiet) {
        std::fprintf(stderr, "sweep: %zu cases, %d at a time, %d threads each\n", n, workers, threadsPerCase);
    }
    const auto work = [&] {
        for (;;) {
            std::size_t i;
            {
                std::lock_guard<std::mutex> g(lock);
                if (next >= n || gStopRequested.load()) return;
                i = next++;
            }
            runner::Options o;
            o.threads = threadsPerCase;
            auto outcome = runner::runCase(normalized[i], std::filesystem::path(outDir) / caseDir(i), o, {}, gStopRequested);
            std::lock_guard<std::mutex> g(lock);
            ++done;
            report(i, outcome);
            outcomes[i] = std::move(outcome);
        }
    };
    if (executor != "slurm") {
        std::vector<std::thread> pool;
        for (int w = 0; w < workers; ++w) pool.emplace_back(work);
        for (auto& t : pool) t.join();
    }

    std::ostringstream csv;
    csv << std::setprecision(10) << "case";
    for (const auto& a : expansion.axes) csv << ',' << a;
    csv << ",status,CT,efficiency,CT_all_cycles,efficiency_all_cycles,heave_amplitude_m,mean_force_N,fsi_iterations_mean,fsi_iterations_max,"
           "fsi_unconverged_steps,wall_s,failure\n";
    bool allOk = true;
    for (std::size_t i = 0; i < n; ++i) {
        const auto& o = outcomes[i];
        const auto& s = o.summary;
        csv << caseDir(i);
        for (const auto& [p, v] : expansion.cases[i].parameters) csv << ',' << csvCell(v);
        const auto get = [&](const nlohmann::json& j, const char* k) { return j.is_object() && j.contains(k) ? j[k] : nlohmann::json(); };
        const nlohmann::json all = get(s, "allCycles");
        const nlohmann::json fsi = get(s, "fsi");
        csv << ',' << csvCell(get(s, "status")) << ',' << csvCell(get(s, "thrustCoefficient")) << ',' << csvCell(get(s, "efficiency")) << ','
            << csvCell(get(all, "thrustCoefficient")) << ',' << csvCell(get(all, "efficiency")) << ',' << csvCell(get(s, "heaveAmplitude"))
            // A static case run until steady reports its settled force (its last chord of travel).
            << ',' << csvCell(meanForceMagnitude(s.contains("steadiness") ? get(s, "steadiness") : get(s, "lastCycle"))) << ',' << csvCell(get(fsi, "iterationsMean")) << ',' << csvCell(get(fsi, "iterationsMax")) << ','
            << csvCell(get(fsi, "unconvergedSteps")) << ',' << csvCell(get(get(s, "wallTime"), "total")) << ',' << o.failureKind << '\n';
        allOk &= o.status == runner::Outcome::Status::Completed;
    }
    std::filesystem::create_directories(outDir);
    std::ofstream(std::filesystem::path(outDir) / "sweep.csv") << csv.str();
    std::cout << "sweep: " << n << " cases; table in " << (std::filesystem::path(outDir) / "sweep.csv").string() << '\n';
    if (gStopRequested.load()) return kExitInterrupted;
    return allOk ? kExitOk : kExitRunFailed;
}

int commandRender(const std::string& snapshotPath, const std::string& out, const std::string& view, const std::string& layers,
                  int width, int height, std::optional<double> q, bool half) {
    render::RenderOptions o;
    o.width = width;
    o.height = height;
    o.qIso = q;
    o.mirror = !half;
    const auto preset = render::parseViewPreset(view);
    if (!preset) {
        std::cerr << "mantafsi: unknown view '" << view << "'; use side, top, back or iso\n";
        return kExitUsage;
    }
    o.view = *preset;
    try {
        o.layers = render::parseLayers(layers);
        render::renderSnapshotFile(snapshotPath, out, o);
    } catch (const render::RenderError& e) {
        std::cerr << "mantafsi: " << e.what() << '\n';
        return kExitIo;
    }
    std::cout << "wrote " << out << '\n';
    return kExitOk;
}

}  // namespace

int runCommandLine(int argc, char** argv) {
    CLI::App app{"mantafsi: strongly coupled fluid-structure simulation of manta-ray-inspired robots"};
    app.footer(kExitCodesHelp);
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string("mantafsi ") + MANTAFSI_VERSION);

    std::string caseArg;
    bool asJson = false;
    auto* validate = app.add_subcommand("validate", "Check a case (schema + physics sanity); prints errors or 'valid'");
    validate->add_option("CASE", caseArg, "Case file, '-' for standard input, or preset:NAME")->required();
    validate->add_flag("--json", asJson, "Print the report as JSON");

    std::string presetName;
    auto* presetsCmd = app.add_subcommand("presets", "List the bundled example cases, or print one");
    presetsCmd->add_option("NAME", presetName, "Preset to print");

    auto* schemaCmd = app.add_subcommand("schema", "Print the case JSON Schema");

    std::string meshCase;
    auto* meshCmd = app.add_subcommand("mesh", "Print a case's panel surface (half y >= 0) as a Plot3D grid for geometry kind 'mesh'");
    meshCmd->add_option("CASE", meshCase, "Case file, '-' for standard input, or preset:NAME")->required();

    std::string runCase, outDir;
    int threads = 0;
    bool quiet = false;
    auto* run = app.add_subcommand("run", "Run a case and write its results into a directory");
    run->add_option("CASE", runCase, "Case file, '-' for standard input, or preset:NAME")->required();
    run->add_option("--out", outDir, "Output directory (created if needed)")->required();
    run->add_option("--threads", threads, "Solver threads (default: the case's value, else all cores)")->check(CLI::Range(0, 256));
    run->add_flag("--quiet", quiet, "No progress lines");
    std::string progressFile, outcomeFile;
    run->add_option("--progress-file", progressFile, "Append progress as JSON lines to this file (Slurm jobs)");
    run->add_option("--outcome-file", outcomeFile, "Write how the run ended and its files as JSON here (Slurm jobs)");
    run->footer("Writes summary.json, timeseries.csv/.json, case.json, provenance.json, snapshot-*.mfsnap, image-*.png, "
                "vtk-*.vtu/.vtp/.vti and result.pvd. Ctrl-C stops after the current step and keeps a consistent result "
                "marked incomplete.");

    std::string sweepBase, sweepFile, sweepOut;
    std::vector<std::string> varySpecs;
    int parallel = 1;
    auto* sweepCmd = app.add_subcommand("sweep", "Run the product of parameter values (a study) and tabulate the results");
    sweepCmd->add_option("BASE", sweepBase, "Base case file or preset:NAME");
    sweepCmd->add_option("--vary", varySpecs, "POINTER=v1,v2,… (repeatable; the product of all lists is run)");
    sweepCmd->add_option("--file", sweepFile, "Sweep file {\"base\": CASE or \"preset:NAME\", \"vary\": {…} or \"cases\": […]}");
    sweepCmd->add_option("--out", sweepOut, "Output directory: case-NNN/ per case and sweep.csv")->required();
    sweepCmd->add_option("--parallel", parallel, "Cases run at once (the cores are split among them); with --executor slurm, jobs in the queue at once")->check(CLI::Range(1, 64));
    sweepCmd->add_flag("--quiet", quiet, "No progress lines");
    std::string sweepExecutor = "local";
    SlurmSweepSettings slurmSettings;
    sweepCmd->add_option("--executor", sweepExecutor,
                         "local (threads here) or slurm (one Slurm job per case; --parallel caps the jobs in the queue; "
                         "--out must be on a directory every node sees at the same path)")
        ->check(CLI::IsMember({"local", "slurm"}));
    sweepCmd->add_option("--slurm-partition", slurmSettings.partition, "sbatch --partition");
    sweepCmd->add_option("--slurm-cpus-per-job", slurmSettings.cpusPerJob, "sbatch --cpus-per-task and the run's threads")
        ->check(CLI::Range(1, 1024));
    sweepCmd->add_option("--slurm-time-margin", slurmSettings.timeMargin, "Time limit = estimate (core-s) x margin / CPUs")
        ->check(CLI::NonNegativeNumber);
    sweepCmd->add_option("--slurm-min-time", slurmSettings.minMinutes, "Shortest time limit, minutes")->check(CLI::Range(1L, 525600L));
    sweepCmd->add_option("--slurm-max-time", slurmSettings.maxMinutes, "Longest time limit, minutes (0 = none)")
        ->check(CLI::NonNegativeNumber);
    sweepCmd->add_option("--slurm-sbatch-arg", slurmSettings.sbatchArgs, "Extra sbatch argument, e.g. --slurm-sbatch-arg=--account=fsi");
    sweepCmd->add_option("--slurm-poll-interval", slurmSettings.pollSeconds, "Seconds between squeue polls")
        ->check(CLI::Range(0.05, 3600.0));

    std::string snapshotPath, pngPath, view = "iso", layers = "surface,particles";
    int width = 1024, height = 768;
    std::optional<double> qIso;  // none: the level comes from the sampled field
    auto* renderCmd = app.add_subcommand("render", "Render a stored snapshot (.mfsnap) to a PNG");
    renderCmd->add_option("SNAPSHOT", snapshotPath, "Snapshot file written by a run")->required();
    renderCmd->add_option("--out", pngPath, "PNG file to write")->required();
    renderCmd->add_option("--view", view, "side, top, back or iso");
    renderCmd->add_option("--layers", layers, "Comma-separated: surface, particles, q, slice");
    renderCmd->add_option("--width", width, "Width, px")->check(CLI::Range(16, 2048));
    renderCmd->add_option("--height", height, "Height, px")->check(CLI::Range(16, 2048));
    renderCmd->add_option("--q", qIso, "Q-criterion iso-value, 1/s^2 (default: the 90th percentile of the positive sampled Q)");
    bool half = false;
    renderCmd->add_flag("--half", half, "With a symmetry plane: draw the computed half only, not its mirror image");

    int serviceExit = -1;
    registerServiceCommands(app, serviceExit);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int rc = app.exit(e);
        return rc == 0 ? kExitOk : kExitUsage;
    }
    if (serviceExit >= 0) return serviceExit;
    try {
        if (*validate) return commandValidate(caseArg, asJson);
        if (*presetsCmd) return commandPresets(presetName);
        if (*meshCmd) return commandMesh(meshCase);
        if (*run) return commandRun(runCase, outDir, threads, quiet, progressFile, outcomeFile);
        if (*sweepCmd) return commandSweep(sweepBase, varySpecs, sweepFile, sweepOut, parallel, quiet, sweepExecutor, slurmSettings);
        if (*renderCmd) return commandRender(snapshotPath, pngPath, view, layers, width, height, qIso, half);
        if (*schemaCmd) {
            std::cout << caseio::caseSchemaText();
            return kExitOk;
        }
    } catch (const std::exception& e) {
        std::cerr << "mantafsi: " << e.what() << '\n';
        return kExitIo;
    }
    return kExitUsage;
}

}  // namespace mantafsi::cli
