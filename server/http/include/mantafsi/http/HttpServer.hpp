#pragma once

#include <functional>
#include <memory>
#include <string>

namespace mantafsi::http {

class Api;

/// The Boost.Beast transport: accepts connections, reads requests within the named limits,
/// hands each to Api::handle(), writes the response (files and byte ranges streamed, event
/// streams kept open). Beast stays inside HttpServer.cpp.
class HttpServer {
  public:
    /// Binds `host`:`port` (port 0 picks a free one) and prepares `threads` network threads.
    /// Throws std::runtime_error when the address cannot be bound.
    HttpServer(Api& api, const std::string& host, unsigned short port, int threads);
    ~HttpServer();
    HttpServer(const HttpServer&) = delete;
    HttpServer& operator=(const HttpServer&) = delete;

    /// The bound port.
    unsigned short port() const;
    /// Starts accepting on the network threads.
    void start();
    /// Calls `handler` (on a network thread) when SIGINT or SIGTERM arrives.
    void onSignal(std::function<void(int)> handler);
    /// Stops accepting, closes every connection (event streams included) and joins the threads.
    void stop();

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace mantafsi::http
