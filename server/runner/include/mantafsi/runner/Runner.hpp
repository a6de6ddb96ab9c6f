#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace mantafsi::runner {

/// Progress of a running case, reported once per time step (and at start and end).
struct Progress {
    double fraction = 0.0;       ///< Completed share of the run, 0–1.
    long step = 0;               ///< Time steps completed.
    long steps = 0;              ///< Time steps in the run.
    double simulatedTime = 0.0;  ///< s.
    long particles = 0;          ///< Vortex particles alive.
    int fsiIterations = 0;       ///< Coupling iterations of the last step.
    double etaSeconds = 0.0;     ///< Estimated wall time left, s.
    std::string stage;           ///< What is being done ("building", "time loop", "rendering", "writing").
    std::string warning;         ///< The last step's warning (accepted unconverged), else empty.
    long warnings = 0;           ///< Steps accepted with a warning so far.
};

/// A file the run wrote into its output directory.
struct Artifact {
    std::string name;            ///< File name relative to the output directory (no directories above it).
    std::string mediaType;       ///< e.g. "text/csv", "application/json", "image/png", "application/xml".
    std::string role;            ///< "summary", "timeseries", "snapshot", "image", "vtk", "provenance", "log".
};

/// How a run ended.
struct Outcome {
    enum class Status { Completed, Failed, Cancelled };
    Status status = Status::Completed;
    std::string failureKind;     ///< Typed reason when failed (mantafsi::failureKindName), else empty.
    std::string message;         ///< Human-readable detail (no internal paths).
    long failedStep = -1;        ///< Time step of the failure, or -1.
    nlohmann::json summary;      ///< Contents of summary.json (C_T, η, … ; also for partial runs).
    std::vector<Artifact> artifacts;  ///< Everything written, including partial results.
};

/// Options of one run.
struct Options {
    int threads = 0;                   ///< Solver threads for this job (0 = case value or all cores).
    double wallTimeLimitSeconds = 0.0; ///< Stop with WallTimeExceeded past this (0 = none).
};

/// Called with progress; must be cheap and must not throw.
using ProgressCallback = std::function<void(const Progress&)>;

/// Runs a validated, default-filled case document (caseio::validateCase's `normalized`)
/// end to end: builds the models, runs the coupled time loop, writes summary.json,
/// timeseries.csv/.json, snapshots, images and VTK files into `outDir` (created if needed).
/// Never throws for numerical failures or cancellation: they are reported in the Outcome,
/// with the partial results written and marked incomplete. `cancel` is polled once per
/// time step.
Outcome runCase(const nlohmann::json& normalizedCase, const std::filesystem::path& outDir, const Options& options,
                const ProgressCallback& progress, const std::atomic<bool>& cancel);

}  // namespace mantafsi::runner
