// The service as shipped: `mantafsi serve` with the real solver (runner::runCase). These tests
// run the bundled smoke case end to end (seconds per run).

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <thread>

#include "TestKit.hpp"

using namespace mantafsi::testkit;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

class RealSolver : public ::testing::Test {
  protected:
    void SetUp() override {
        server_ = std::make_unique<ServerProcess>(
            MANTAFSI_BINARY, dir_.path() / "data",
            std::vector<std::string>{"--workers", "2", "--solver-threads", "1"});
        client_ = std::make_unique<Client>(server_->port(), server_->adminToken());
        smoke_ = presetText(*client_, "smoke");
    }
    TempDir dir_;
    std::unique_ptr<ServerProcess> server_;
    std::unique_ptr<Client> client_;
    std::string smoke_;
};

}  // namespace

TEST_F(RealSolver, SmokeCaseRunsToSuccessfulWithEveryArtifactDownloadable) {
    const auto r = client_->postJson("/jobs", smoke_);
    ASSERT_EQ(r.status, 201) << r.body;
    const std::string id = r.json()["jobID"];
    std::string last;
    readEvents(
        server_->port(), "/jobs/" + id + "/events", server_->adminToken(), "",
        [&](const SseEvent& e) {
            last = json::parse(e.data)["status"];
            return true;
        },
        120s);
    EXPECT_EQ(last, "successful");
    const auto s = waitForFinal(*client_, id, 120s);
    ASSERT_EQ(s["status"], "successful") << s.dump();
    const auto results = client_->get("/jobs/" + id + "/results").json();
    EXPECT_TRUE(results["summary"]["value"].is_object());
    EXPECT_FALSE(results["summary"]["value"].empty());
    std::set<std::string> roles;
    for (const auto& a : results["artifacts"]) {
        roles.insert(a["role"].get<std::string>());
        const auto file = client_->get(a["href"]);
        ASSERT_EQ(file.status, 200) << a.dump();
        EXPECT_EQ(file.body.size(), a["size"].get<std::size_t>());
        EXPECT_EQ(client_->get(a["href"], {{"If-None-Match", file.header("etag")}}).status, 304);
        if (file.body.size() > 2) {
            const auto part = client_->get(a["href"], {{"Range", "bytes=1-"}});
            EXPECT_EQ(part.status, 206);
            EXPECT_EQ(part.body, file.body.substr(1));
        }
    }
    EXPECT_TRUE(roles.count("summary"));
    EXPECT_TRUE(roles.count("timeseries"));
}

namespace {

/// Width and height from a PNG's IHDR chunk (0, 0 when it is not a PNG).
std::pair<int, int> pngSize(const std::string& png) {
    if (png.size() < 24 || png.compare(1, 3, "PNG") != 0 || png.compare(12, 4, "IHDR") != 0)
        return {0, 0};
    const auto be32 = [&](std::size_t at) {
        int v = 0;
        for (std::size_t i = 0; i < 4; ++i)
            v = (v << 8) | static_cast<unsigned char>(png[at + i]);
        return v;
    };
    return {be32(16), be32(20)};
}

}  // namespace

TEST_F(RealSolver, RendersAStoredSnapshotOnDemandAndCachesTheImage) {
    const std::string id = client_->postJson("/jobs", smoke_).json()["jobID"];
    const std::string renders = "/jobs/" + id + "/renders";
    const json request = {{"view", "top"},
                          {"layers", {"particles", "q"}},
                          {"q", 1e-4},
                          {"width", 320},
                          {"height", 240}};
    ASSERT_EQ(waitForFinal(*client_, id, 120s)["status"], "successful");

    const auto listing = client_->get(renders).json();
    ASSERT_EQ(listing["snapshots"].size(), 1u) << listing.dump();
    EXPECT_DOUBLE_EQ(listing["snapshots"][0]["time"].get<double>(), 0.6);

    auto r = client_->postJson(renders, json(request).dump());
    ASSERT_TRUE(r.status == 202 || r.status == 200) << r.body;
    const std::string location = r.header("location");
    ASSERT_FALSE(location.empty());
    json doc = r.json();
    EXPECT_EQ(doc["parameters"]["time"], 0.6);  // the default: the last snapshot
    EXPECT_EQ(doc["parameters"]["layers"], json({"particles", "q"}));
    for (int i = 0; i < 600 && (doc["status"] == "accepted" || doc["status"] == "running"); ++i) {
        std::this_thread::sleep_for(50ms);
        doc = client_->get(location).json();
    }
    ASSERT_EQ(doc["status"], "successful") << doc.dump();
    std::string image;
    for (const auto& l : doc["links"]) {
        if (l["rel"] == "image") image = l["href"];
    }
    ASSERT_FALSE(image.empty()) << doc.dump();
    const auto png = client_->get(image);
    ASSERT_EQ(png.status, 200);
    EXPECT_EQ(png.header("content-type"), "image/png");
    EXPECT_EQ(pngSize(png.body), std::make_pair(320, 240));

    // The same parameters again: the cached picture at once, no second render.
    const auto cached = client_->postJson(renders, json(request).dump());
    EXPECT_EQ(cached.status, 200);
    EXPECT_EQ(cached.json()["renderID"], doc["renderID"]);
    EXPECT_EQ(client_->get(renders).json()["renders"].size(), 1u);
    bool listed = false;
    const json results = client_->get("/jobs/" + id + "/results").json();
    for (const auto& a : results["artifacts"])
        listed |= a["role"] == "render" && a["href"] == image;
    EXPECT_TRUE(listed) << results.dump();

    // Bad parameters name the member; nothing is queued.
    const auto bad = client_->postJson(renders, R"({"view":"front","width":9999,"time":0.2})");
    EXPECT_EQ(bad.status, 422);
    std::set<std::string> pointers;
    const json problem = bad.json();
    for (const auto& e : problem["errors"])
        pointers.insert(e["pointer"].get<std::string>());
    EXPECT_EQ(pointers, (std::set<std::string>{"/view", "/width", "/time"})) << bad.body;
    EXPECT_EQ(client_->get(renders).json()["renders"].size(), 1u);
    EXPECT_EQ(client_->get(renders + "/nope").status, 404);
}

TEST_F(RealSolver, SweepOfSixSmokeCasesWithMaxParallelTwo) {
    json sweep = {
        {"base", json::parse(smoke_)},
        {"vary",
         {{"/motion/frequency", {0.3, 0.4, 0.5}}, {"/structure/bodyFreedom", {"fixed", "free-z"}}}},
        {"maxParallel", 2}};
    const auto r = client_->postJson("/sweeps", sweep.dump());
    ASSERT_EQ(r.status, 201) << r.body;
    const std::string id = r.json()["sweepID"];
    json doc;
    long maxRunning = 0;
    for (int i = 0; i < 3000; ++i) {
        doc = client_->get("/sweeps/" + id).json();
        maxRunning = std::max(maxRunning, doc["counts"]["running"].get<long>());
        if (doc["status"] == "finished") break;
        std::this_thread::sleep_for(50ms);
    }
    EXPECT_EQ(doc["counts"]["successful"], 6) << doc.dump();
    EXPECT_LE(maxRunning, 2);
    const auto csv = client_->get("/sweeps/" + id + "/results.csv");
    EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), 7);
}

TEST_F(RealSolver, CancellingARunningJobStopsItAndKeepsPartialResults) {
    json c = json::parse(smoke_);
    c["numerics"]["endTime"] = 60.0;
    c["outputs"]["snapshotTimes"] = json::array({60.0});
    const std::string id = client_->postJson("/jobs", c.dump()).json()["jobID"];
    for (int i = 0; i < 600 && client_->get("/jobs/" + id).json()["progress"] == 0; ++i)
        std::this_thread::sleep_for(50ms);
    // Its snapshots are not stored yet: nothing to render.
    const auto early = client_->postJson("/jobs/" + id + "/renders", "{}");
    EXPECT_EQ(early.status, 409) << early.body;
    EXPECT_EQ(client_->request("DELETE", "/jobs/" + id).json()["status"], "dismissed");
    for (int i = 0; i < 600 && client_->get("/health").json()["running"] != 0; ++i)
        std::this_thread::sleep_for(50ms);
    EXPECT_EQ(client_->get("/health").json()["running"], 0);
    const auto res = client_->get("/jobs/" + id + "/results").json();
    EXPECT_EQ(client_->get("/jobs/" + id).json()["status"], "dismissed");
    EXPECT_EQ(res["complete"], false);
}

// numerics.coupling.onNonConvergence: at its iteration cap a step is accepted with a warning
// that reaches summary.json ("warn", the default), or the job fails with coupling-diverged.
TEST_F(RealSolver, CouplingAtItsCapWarnsOrFailsAsTheCaseSays) {
    json c = json::parse(smoke_);
    c["numerics"]["coupling"]["maxIterations"] = 4;
    const std::string warned = client_->postJson("/jobs", c.dump()).json()["jobID"];
    c["numerics"]["coupling"]["onNonConvergence"] = "fail";
    const std::string failed = client_->postJson("/jobs", c.dump()).json()["jobID"];

    const auto w = waitForFinal(*client_, warned, 120s);
    ASSERT_EQ(w["status"], "successful") << w.dump();
    const auto results = client_->get("/jobs/" + warned + "/results").json();
    const auto fsi = results["summary"]["value"]["fsi"];
    ASSERT_TRUE(fsi["warnings"].is_array()) << fsi.dump();
    EXPECT_GT(fsi["unconvergedSteps"].get<long>(), 0);
    EXPECT_EQ(fsi["warnings"].size(), fsi["unconvergedSteps"].get<std::size_t>());
    for (const auto& x : fsi["warnings"]) {
        EXPECT_NE(x["message"].get<std::string>().find("did not converge in step " + std::to_string(x["step"].get<long>())),
                  std::string::npos)
            << x.dump();
    }
    // timeseries.json carries the CSV's per-step columns, the convergence flag among them.
    bool sawTimeseries = false;
    for (const auto& a : results["artifacts"]) {
        if (a["name"] != "timeseries.json") continue;
        sawTimeseries = true;
        const auto ts = json::parse(client_->get(a["href"]).body);
        for (const char* column : {"Mx", "My", "Mz", "motorPower", "fsiRelativeResidual", "newtonIterations", "wallTotal"})
            EXPECT_EQ(ts[column].size(), ts["t"].size()) << column;
        long unconverged = 0;
        for (const auto& v : ts["fsiConverged"]) unconverged += v.get<bool>() ? 0 : 1;
        EXPECT_EQ(unconverged, fsi["unconvergedSteps"].get<long>());
    }
    EXPECT_TRUE(sawTimeseries);

    const auto f = waitForFinal(*client_, failed, 120s);
    EXPECT_EQ(f["status"], "failed") << f.dump();
    EXPECT_EQ(f["failure"]["kind"], "coupling-diverged") << f.dump();
    EXPECT_NE(f["failure"]["message"].get<std::string>().find("did not converge"), std::string::npos) << f.dump();
}

// summary.json cavitation against the per-step columns it is made of: with the ambient pressure
// only 100 Pa above the vapour pressure (any suction past 100 Pa counts), the lowest pressure
// and its step are those of timeseries.json's minimumPressure, and the steps below are the steps
// with a panel counted; with the default one atmosphere the smoke fin stays above p_v.
TEST_F(RealSolver, SummaryReportsTheStepsWhosePressureFellBelowTheVapourPressure) {
    json c = json::parse(smoke_);
    c["outputs"]["snapshotTimes"] = json::array();
    c["outputs"]["images"] = json::array();
    c["outputs"]["vtk"] = false;
    const std::string plain = client_->postJson("/jobs", c.dump()).json()["jobID"];
    c["flow"]["vapourPressure"] = 2339.0;
    c["flow"]["ambientPressure"] = 2439.0;
    const std::string shallow = client_->postJson("/jobs", c.dump()).json()["jobID"];

    ASSERT_EQ(waitForFinal(*client_, shallow, 120s)["status"], "successful");
    const auto res = client_->get("/jobs/" + shallow + "/results").json();
    const auto& cav = res["summary"]["value"]["cavitation"];
    ASSERT_TRUE(cav.is_object()) << res["summary"].dump();
    EXPECT_EQ(cav["ambientPressure"], 2439.0);
    EXPECT_EQ(cav["floored"], false);
    json ts;
    for (const auto& a : res["artifacts"])
        if (a["name"] == "timeseries.json") ts = json::parse(client_->get(a["href"]).body);
    ASSERT_TRUE(ts.contains("minimumPressure")) << "no timeseries.json with minimumPressure";
    const auto& pmin = ts["minimumPressure"];
    const auto& below = ts["panelsBelowVapour"];
    ASSERT_EQ(pmin.size(), ts["t"].size());
    std::size_t lowest = 0;
    long steps = 0;
    for (std::size_t k = 0; k < pmin.size(); ++k) {
        if (pmin[k].get<double>() < pmin[lowest].get<double>()) lowest = k;
        steps += below[k].get<int>() > 0 ? 1 : 0;
        EXPECT_EQ(below[k].get<int>() > 0, pmin[k].get<double>() < -100.0) << "step " << k + 1;
    }
    EXPECT_GT(steps, 0) << "the smoke fin's suction never passed 100 Pa";
    EXPECT_EQ(cav["stepsBelowVapour"].get<long>(), steps);
    EXPECT_EQ(cav["lowestPressure"].get<double>(), pmin[lowest].get<double>());
    EXPECT_EQ(cav["lowestAt"]["step"].get<long>(), static_cast<long>(lowest) + 1);
    EXPECT_NEAR(cav["lowestAbsolutePressure"].get<double>(), 2439.0 + pmin[lowest].get<double>(), 1e-9);
    EXPECT_TRUE(cav["lastCycleThrustShare"].is_null()) << "the smoke run has no whole cycle";

    ASSERT_EQ(waitForFinal(*client_, plain, 120s)["status"], "successful");
    const auto p = client_->get("/jobs/" + plain + "/results").json()["summary"]["value"]["cavitation"];
    EXPECT_EQ(p["ambientPressure"], 101325.0);
    EXPECT_EQ(p["vapourPressure"], 2339.0);
    EXPECT_EQ(p["stepsBelowVapour"], 0);
    EXPECT_GT(p["lowestAbsolutePressure"].get<double>(), 2339.0);
}

// numerics.untilPeriodic: the smoke case's second and third cycles agree within 1 % (C_T 0.610
// and 0.605, input power 1 267 and 1 260 W), so from two cycles on with at most five the run
// stops after the third, with its snapshot at that last step (outputs.snapshotAtEnd); with at
// most two it ends there, successful but not periodic (the first cycle is the start-up's).
TEST_F(RealSolver, UntilPeriodicStopsAtTheFirstCycleThatRepeatsItsPredecessor) {
    json c = json::parse(smoke_);
    c["numerics"].erase("endTime");
    c["numerics"]["cycles"] = 2;
    c["numerics"]["untilPeriodic"] = {{"tolerance", 0.01}, {"maxCycles", 5}};
    c["outputs"]["snapshotTimes"] = json::array();
    c["outputs"]["images"] = json::array();
    c["outputs"]["vtk"] = false;
    c["outputs"]["snapshotAtEnd"] = true;
    const std::string periodic = client_->postJson("/jobs", c.dump()).json()["jobID"];
    c["numerics"]["untilPeriodic"]["maxCycles"] = 2;
    const std::string bounded = client_->postJson("/jobs", c.dump()).json()["jobID"];

    ASSERT_EQ(waitForFinal(*client_, periodic, 180s)["status"], "successful");
    const auto res = client_->get("/jobs/" + periodic + "/results").json();
    const auto& s = res["summary"]["value"];
    EXPECT_EQ(s["complete"], true);
    EXPECT_EQ(s["steps"], 120) << s.dump();
    EXPECT_EQ(s["periodicity"]["reached"], true) << s["periodicity"].dump();
    EXPECT_EQ(s["periodicity"]["cycles"], 3);
    EXPECT_LE(s["periodicity"]["thrustChange"].get<double>(), 0.01);
    EXPECT_LE(s["periodicity"]["powerChange"].get<double>(), 0.01);
    EXPECT_NEAR(s["lastCycle"]["from"].get<double>(), 4.0, 1e-9);
    std::vector<std::string> snapshots;
    for (const auto& a : res["artifacts"])
        if (a["role"] == "snapshot") snapshots.push_back(a["name"]);
    EXPECT_EQ(snapshots, std::vector<std::string>{"snapshot-t6.000.mfsnap"});

    ASSERT_EQ(waitForFinal(*client_, bounded, 180s)["status"], "successful");
    const auto b = client_->get("/jobs/" + bounded + "/results").json()["summary"]["value"];
    EXPECT_EQ(b["steps"], 80);
    EXPECT_EQ(b["periodicity"]["reached"], false) << b["periodicity"].dump();
    EXPECT_EQ(b["periodicity"]["cycles"], 2);
    EXPECT_GT(b["periodicity"]["thrustChange"].get<double>(), 0.01);
}

// numerics.untilSteady: the smoke fin held rigid at 11° incidence (V∞ = (1, 0, 0.2) m/s),
// Δt 0.1 s, settles as a wing started impulsively does: its mean force over the third chord of
// travel (1.569 s each) is within 1 % of the second's (0.6 %, after 2.1 % from the first), so
// from 0.6 s on the run stops there, after 47 steps; bounded at 3.5 s it ends unsettled.
TEST_F(RealSolver, UntilSteadyStopsAtTheFirstChordOfTravelWhoseForceRepeatsThePrevious) {
    json c = json::parse(smoke_);
    c["motion"] = {{"kind", "static"}};
    c["flow"]["freeStream"] = {1.0, 0.0, 0.2};
    c["structure"]["rigid"] = true;
    c["numerics"]["timeStep"] = 0.1;
    c["numerics"]["untilSteady"] = {{"tolerance", 0.01}, {"chords", 1}, {"maxTime", 30.0}};
    c["outputs"]["snapshotTimes"] = json::array();
    c["outputs"]["images"] = json::array();
    c["outputs"]["vtk"] = false;
    const std::string steady = client_->postJson("/jobs", c.dump()).json()["jobID"];
    c["numerics"]["untilSteady"]["maxTime"] = 3.5;
    const std::string bounded = client_->postJson("/jobs", c.dump()).json()["jobID"];

    ASSERT_EQ(waitForFinal(*client_, steady, 120s)["status"], "successful");
    const auto s = client_->get("/jobs/" + steady + "/results").json()["summary"]["value"];
    EXPECT_EQ(s["complete"], true);
    EXPECT_EQ(s["steps"], 47) << s.dump();
    const auto& st = s["steadiness"];
    EXPECT_EQ(st["reached"], true) << st.dump();
    EXPECT_EQ(st["chords"], 3);
    EXPECT_NEAR(st["window"].get<double>(), 1.6 / std::hypot(1.0, 0.2), 1e-12);
    EXPECT_LE(st["changes"].back().get<double>(), 0.01);
    EXPECT_GT(st["changes"].front().get<double>(), 0.01) << "the second chord still changed";
    EXPECT_GT(st["meanForce"][2].get<double>(), 0.0) << "lift at positive incidence";

    ASSERT_EQ(waitForFinal(*client_, bounded, 120s)["status"], "successful");
    const auto b = client_->get("/jobs/" + bounded + "/results").json()["summary"]["value"];
    EXPECT_EQ(b["steps"], 35);
    EXPECT_EQ(b["steadiness"]["reached"], false) << b["steadiness"].dump();
    EXPECT_EQ(b["steadiness"]["chords"], 2);
}
