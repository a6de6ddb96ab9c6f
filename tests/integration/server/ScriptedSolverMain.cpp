// mantafsi_test_server: the real service (HTTP, queue, SQLite, files) with a scripted solver in
// place of runner::runCase, so queue, cancellation, crash recovery and artifact handling are
// tested in seconds and independently of the numerics. The scripted solver takes one time step
// per MANTAFSI_TEST_STEP_SECONDS (default 0.02 s) for numerics.endTime / numerics.timeStep steps,
// reports progress, honours the cancel flag once per step, and writes the files a real run
// writes (summary.json, timeseries.csv, an image, a VTK file). A case named "fail-…" fails
// numerically at its second step.

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "mantafsi/runner/RenderImage.hpp"
#include "mantafsi/service/ServiceCli.hpp"

namespace {

using mantafsi::runner::Artifact;
using mantafsi::runner::Outcome;

double stepSeconds() {
    const char* s = std::getenv("MANTAFSI_TEST_STEP_SECONDS");
    return s ? std::atof(s) : 0.02;
}

Outcome scriptedRun(const nlohmann::json& c,
                    const std::filesystem::path& out,
                    const mantafsi::runner::Options&,
                    const mantafsi::runner::ProgressCallback& progress,
                    const std::atomic<bool>& cancel) {
    const double dt = c["numerics"]["timeStep"].get<double>();
    const long steps = std::lround(c["numerics"]["endTime"].get<double>() / dt);
    const std::string name = c.value("name", "");
    const double frequency = c["motion"].value("frequency", 1.0);
    std::filesystem::create_directories(out / "images");
    Outcome o;
    std::ofstream csv(out / "timeseries.csv");
    csv << "t,CT,Fz\n";
    long step = 0;
    for (; step < steps; ++step) {
        if (cancel.load()) break;
        std::this_thread::sleep_for(std::chrono::duration<double>(stepSeconds()));
        const double t = (step + 1) * dt;
        csv << t << ',' << 0.1 * std::sin(2 * M_PI * frequency * t) << ',' << std::cos(t) << '\n';
        mantafsi::runner::Progress p;
        p.step = step + 1;
        p.steps = steps;
        p.fraction = static_cast<double>(step + 1) / static_cast<double>(steps);
        p.simulatedTime = t;
        p.stage = "time loop";
        progress(p);
        if (name.rfind("fail-", 0) == 0 && step == 1) {
            o.status = Outcome::Status::Failed;
            o.failureKind = "Divergence";
            o.message = "the coupling iterations diverged (scripted)";
            o.failedStep = 2;
            break;
        }
    }
    csv.close();
    if (o.status != Outcome::Status::Failed && step < steps) o.status = Outcome::Status::Cancelled;
    o.summary = {{"CT", 0.05 * frequency},
                 {"eta", 0.2 + 0.1 * frequency},
                 {"steps", step},
                 {"complete", step == steps}};
    std::ofstream(out / "summary.json") << o.summary.dump(2);
    o.artifacts.push_back({"summary.json", "application/json", "summary"});
    o.artifacts.push_back({"timeseries.csv", "text/csv", "timeseries"});
    if (o.status == Outcome::Status::Completed) {
        std::string png = "\x89PNG\r\n\x1a\n";
        for (int i = 0; i < 5000; ++i)
            png.push_back(static_cast<char>((i * 31 + static_cast<int>(steps)) & 0xFF));
        std::ofstream(out / "images" / "wake-iso.png", std::ios::binary) << png;
        o.artifacts.push_back({"images/wake-iso.png", "image/png", "image"});
        std::ofstream(out / "surface.vtu")
            << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\"/>\n";
        o.artifacts.push_back({"surface.vtu", "application/xml", "vtk"});
    }
    return o;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"mantafsi service with a scripted solver (integration tests only)"};
    app.require_subcommand(1);
    int rc = 2;
    mantafsi::service::addServiceCommands(app, scriptedRun, &mantafsi::runner::renderSnapshotImage, rc);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    return rc;
}
