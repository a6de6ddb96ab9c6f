// kill -9 of the server at several moments while jobs run; after a restart on the same data
// directory every job reaches a final state exactly once, successful jobs have every artifact
// with its recorded digest, and the database passes PRAGMA integrity_check.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <set>
#include <thread>

#include "TestKit.hpp"
#include "mantafsi/store/Crypto.hpp"
#include "mantafsi/store/FileOps.hpp"

using namespace mantafsi::testkit;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

std::string integrityCheck(const std::filesystem::path& db) {
    sqlite3* h = nullptr;
    sqlite3_open(db.c_str(), &h);
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(h, "PRAGMA integrity_check", -1, &s, nullptr);
    std::string out = sqlite3_step(s) == SQLITE_ROW
                          ? reinterpret_cast<const char*>(sqlite3_column_text(s, 0))
                          : "";
    sqlite3_finalize(s);
    sqlite3_close(h);
    return out;
}

}  // namespace

TEST(CrashRecovery, KillNineWhileJobsRunLosesNothingAndDuplicatesNothing) {
    TempDir dir;
    const auto data = dir.path() / "data";
    const std::vector<std::pair<std::string, std::string>> env = {
        {"MANTAFSI_TEST_STEP_SECONDS", "0.03"}};
    const std::vector<std::string> args = {"--workers", "2", "--max-attempts", "10"};
    std::vector<std::string> ids;
    std::string token;
    {
        ServerProcess server(MANTAFSI_TEST_SERVER, data, args, env);
        token = server.adminToken();
        Client client(server.port(), token);
        json c = json::parse(presetText(client, "smoke"));
        c["numerics"]["endTime"] = 1.5;  // 15 steps x 0.03 s
        for (int i = 0; i < 6; ++i) {
            c["motion"]["frequency"] = 0.5 + 0.1 * i;
            const auto r = client.postJson("/jobs", c.dump());
            ASSERT_EQ(r.status, 201);
            ids.push_back(r.json()["jobID"]);
        }
        for (int i = 0; i < 200 && client.get("/health").json()["running"] == 0; ++i)
            std::this_thread::sleep_for(5ms);
        std::this_thread::sleep_for(150ms);
        server.kill9();
    }
    // Two more crashes at other moments: right after start, and in the middle of the runs.
    for (const auto delay : {30ms, 400ms}) {
        ServerProcess server(MANTAFSI_TEST_SERVER, data, args, env);
        std::this_thread::sleep_for(delay);
        server.kill9();
    }
    ServerProcess server(MANTAFSI_TEST_SERVER, data, args, env);
    EXPECT_EQ(server.adminToken(), token);  // the token is created once
    Client client(server.port(), token);
    std::set<std::string> listed;
    const auto list = client.get("/jobs?limit=100").json();
    for (const auto& j : list["jobs"])
        listed.insert(j["jobID"].get<std::string>());
    EXPECT_EQ(listed, std::set<std::string>(ids.begin(), ids.end())) << server.output();
    for (const auto& id : ids) {
        const auto s = waitForFinal(client, id, 30s);
        ASSERT_EQ(s["status"], "successful") << s.dump();
        EXPECT_GE(s["attempt"].get<int>(), 1);
        const auto results = client.get("/jobs/" + id + "/results").json();
        ASSERT_EQ(results["artifacts"].size(), 4u);
        for (const auto& a : results["artifacts"]) {
            const auto file = client.get(a["href"]);
            EXPECT_EQ(mantafsi::store::sha256Hex(file.body), a["sha256"]);
        }
    }
    EXPECT_EQ(server.terminate(), 0);
    EXPECT_EQ(integrityCheck(data / "mantafsi.db"), "ok");
    // No run directory is left behind, and no result directory without a job.
    EXPECT_TRUE(std::filesystem::is_empty(data / "work"));
    std::size_t resultDirs = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(data / "results"))
        ++resultDirs;
    EXPECT_EQ(resultDirs, ids.size());
}

// The same with the shipped solver (`mantafsi serve`, runner::runCase on the smoke case): the
// crash lands inside real time loops, and after the restart every job is computed again from
// the start and ends successful with all its files — snapshots, images and VTK included. An
// on-demand render interrupted by a second crash is queued again and finishes.
TEST(CrashRecovery, KillNineDuringRealSolverRunsAndRendersLosesNothing) {
    TempDir dir;
    const auto data = dir.path() / "data";
    const std::vector<std::string> args = {"--workers", "2", "--solver-threads", "1",
                                           "--max-attempts", "10"};
    std::vector<std::string> ids;
    std::string token;
    {
        ServerProcess server(MANTAFSI_BINARY, data, args);
        token = server.adminToken();
        Client client(server.port(), token);
        json c = json::parse(presetText(client, "smoke"));
        for (int i = 0; i < 3; ++i) {
            c["motion"]["frequency"] = 0.4 + 0.1 * i;
            const auto r = client.postJson("/jobs", c.dump());
            ASSERT_EQ(r.status, 201);
            ids.push_back(r.json()["jobID"]);
        }
        // Kill it inside a time loop: a running job with some steps done.
        bool inLoop = false;
        for (int i = 0; i < 1000 && !inLoop; ++i) {
            for (const auto& id : ids) {
                const auto s = client.get("/jobs/" + id).json();
                inLoop |= s["status"] == "running" && s["progress"].get<int>() > 0;
            }
            if (!inLoop) std::this_thread::sleep_for(5ms);
        }
        EXPECT_TRUE(inLoop);
        server.kill9();
    }
    std::string renderId;
    {
        ServerProcess server(MANTAFSI_BINARY, data, args);
        EXPECT_EQ(server.adminToken(), token);
        Client client(server.port(), token);
        const auto first = waitForFinal(client, ids.front(), 120s);
        ASSERT_EQ(first["status"], "successful") << first.dump();
        const auto r = client.postJson("/jobs/" + ids.front() + "/renders",
                                       R"({"layers":["surface","particles","q"],"q":1e-4})");
        ASSERT_EQ(r.status, 202) << r.body;
        renderId = r.json()["renderID"];
        server.kill9();
    }
    ServerProcess server(MANTAFSI_BINARY, data, args);
    Client client(server.port(), token);
    std::set<std::string> listed;
    const auto list = client.get("/jobs?limit=100").json();
    for (const auto& j : list["jobs"])
        listed.insert(j["jobID"].get<std::string>());
    EXPECT_EQ(listed, std::set<std::string>(ids.begin(), ids.end())) << server.output();
    for (const auto& id : ids) {
        const auto s = waitForFinal(client, id, 120s);
        ASSERT_EQ(s["status"], "successful") << s.dump();
        EXPECT_FALSE(s["incomplete"].get<bool>());
        const auto results = client.get("/jobs/" + id + "/results").json();
        std::set<std::string> roles;
        for (const auto& a : results["artifacts"]) {
            roles.insert(a["role"].get<std::string>());
            const auto file = client.get(a["href"]);
            EXPECT_EQ(mantafsi::store::sha256Hex(file.body), a["sha256"]) << a["name"];
        }
        for (const char* role : {"summary", "timeseries", "snapshot", "image", "vtk", "provenance"})
            EXPECT_TRUE(roles.count(role)) << id << " has no " << role << " artifact";
    }
    json render;
    for (int i = 0; i < 600; ++i) {
        render = client.get("/jobs/" + ids.front() + "/renders/" + renderId).json();
        if (render["status"] == "successful" || render["status"] == "failed") break;
        std::this_thread::sleep_for(50ms);
    }
    ASSERT_EQ(render["status"], "successful") << render.dump();
    const auto image = client.get("/jobs/" + ids.front() + "/results/" +
                                  render["artifact"].get<std::string>());
    EXPECT_EQ(image.status, 200);
    EXPECT_EQ(image.header("content-type"), "image/png");
    EXPECT_EQ(server.terminate(), 0);
    EXPECT_EQ(integrityCheck(data / "mantafsi.db"), "ok");
    EXPECT_TRUE(std::filesystem::is_empty(data / "work"));
    std::size_t resultDirs = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(data / "results"))
        ++resultDirs;
    EXPECT_EQ(resultDirs, ids.size());
}
