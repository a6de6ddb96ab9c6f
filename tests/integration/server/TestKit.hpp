#pragma once

// Test kit for the service's integration tests: a real server started as a child process on
// 127.0.0.1:0 with a real SQLite database in a fresh temporary directory, and a small blocking
// HTTP/1.1 client (Boost.Beast, kept out of this header).

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mantafsi::testkit {

/// A fresh directory under the system temp dir, removed at destruction.
class TempDir {
  public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::filesystem::path& path() const { return path_; }

  private:
    std::filesystem::path path_;
};

/// One HTTP response as the tests see it (header names in lower case).
struct HttpResult {
    int status = 0;
    std::map<std::string, std::string> headers;
    std::string body;
    /// The body parsed as JSON (discarded value when it is not JSON).
    nlohmann::json json() const;
    /// A header or "".
    std::string header(const std::string& lowerName) const;
};

/// A keep-alive HTTP/1.1 connection to 127.0.0.1:port (reconnects when the server closed it).
class Client {
  public:
    explicit Client(unsigned short port, std::string token = {});
    ~Client();
    Client(const Client&) = delete;
    Client& operator=(const Client&) = delete;

    /// Sends a request; `headers` are added (and may override Authorization/Content-Type).
    HttpResult request(const std::string& method,
                       const std::string& target,
                       const std::string& body = {},
                       const std::vector<std::pair<std::string, std::string>>& headers = {});
    HttpResult get(const std::string& target,
                   const std::vector<std::pair<std::string, std::string>>& headers = {}) {
        return request("GET", target, {}, headers);
    }
    HttpResult postJson(const std::string& target,
                        const std::string& body,
                        const std::vector<std::pair<std::string, std::string>>& headers = {});

    /// Token sent as Bearer (empty: none).
    void setToken(std::string token) { token_ = std::move(token); }

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::string token_;
};

/// Sends raw bytes on a new connection and returns everything the server sends back until it
/// closes the connection or `timeout` passes.
std::string rawExchange(unsigned short port,
                        const std::string& bytes,
                        std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));

/// One Server-Sent Event.
struct SseEvent {
    std::string id, event, data;
};

/// Opens GET target as an event stream and calls `onEvent` for each event until it returns
/// false, the server closes the stream, or `timeout` passes. Returns the events seen; comment
/// lines (heartbeats) are counted in `heartbeats` when not null.
std::vector<SseEvent> readEvents(unsigned short port,
                                 const std::string& target,
                                 const std::string& token,
                                 const std::string& lastEventId,
                                 const std::function<bool(const SseEvent&)>& onEvent,
                                 std::chrono::milliseconds timeout,
                                 int* heartbeats = nullptr);

/// A server child process (`BINARY serve --port 0 --data-dir DIR …`).
class ServerProcess {
  public:
    /// Starts the server and waits until it prints its port.
    ServerProcess(const std::string& binary,
                  const std::filesystem::path& dataDir,
                  const std::vector<std::string>& extraArgs = {},
                  const std::vector<std::pair<std::string, std::string>>& env = {});
    ~ServerProcess();
    ServerProcess(const ServerProcess&) = delete;
    ServerProcess& operator=(const ServerProcess&) = delete;

    unsigned short port() const { return port_; }
    /// The admin token from DATA_DIR/token.
    const std::string& adminToken() const { return token_; }
    /// Sends SIGTERM and waits; returns the exit status (or -1 on timeout, then SIGKILL).
    int terminate(std::chrono::seconds timeout = std::chrono::seconds(30));
    /// SIGKILL, then reaps the child.
    void kill9();
    /// Everything the server printed so far (stdout and stderr).
    std::string output() const;

  private:
    pid_t pid_ = -1;
    unsigned short port_ = 0;
    std::string token_;
    std::filesystem::path logFile_;
};

/// Runs `BINARY args…` to completion and returns (exit status, stdout).
std::pair<int, std::string> runCommand(const std::string& binary,
                                       const std::vector<std::string>& args);

/// Polls GET /jobs/{id} until the status is final or `timeout` passes; returns the last status.
nlohmann::json waitForFinal(Client& client,
                            const std::string& jobId,
                            std::chrono::milliseconds timeout);

/// A bundled preset's text, fetched from GET /presets/{name}.
std::string presetText(Client& client, const std::string& name);

}  // namespace mantafsi::testkit
