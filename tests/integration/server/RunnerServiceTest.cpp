// The service as shipped: `mantafsi serve` with the real solver (runner::runCase). These tests
// run the bundled smoke case end to end (seconds per run).

#include <gtest/gtest.h>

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
    EXPECT_TRUE(results["summary"].is_object());
    EXPECT_FALSE(results["summary"].empty());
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
    EXPECT_EQ(client_->request("DELETE", "/jobs/" + id).json()["status"], "dismissed");
    for (int i = 0; i < 600 && client_->get("/health").json()["running"] != 0; ++i)
        std::this_thread::sleep_for(50ms);
    EXPECT_EQ(client_->get("/health").json()["running"], 0);
    const auto res = client_->get("/jobs/" + id + "/results").json();
    EXPECT_EQ(res["status"], "dismissed");
    EXPECT_EQ(res["complete"], false);
}
