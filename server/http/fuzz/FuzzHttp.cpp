// libFuzzer target: arbitrary bytes through the Beast request parser (with the service's
// limits), the router and handlers (Api::handle, with a real store in a temporary directory and
// no workers), and case validation. Built by the `fuzz` preset; run with `make fuzz`.

#include <stdlib.h>
#include <unistd.h>

#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http.hpp>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "BeastBridge.hpp"
#include "mantafsi/caseio/Validation.hpp"
#include "mantafsi/http/Api.hpp"
#include "mantafsi/jobs/EventHub.hpp"
#include "mantafsi/jobs/JobQueue.hpp"
#include "mantafsi/jobs/Metrics.hpp"
#include "mantafsi/store/Store.hpp"

namespace {

using namespace mantafsi;

struct World {
    std::filesystem::path dir;
    std::unique_ptr<store::Store> store;
    jobs::EventHub events;
    jobs::Metrics metrics;
    std::unique_ptr<jobs::JobQueue> queue;
    std::unique_ptr<http::Api> api;
    std::string token;

    World() {
        const std::filesystem::path base =
            std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp";
        std::string tmpl = (base / "mantafsi-fuzz-XXXXXX").string();
        dir = ::mkdtemp(tmpl.data());
        store = std::make_unique<store::Store>(dir / "mantafsi.db");
        token = store->createToken("admin", true);
        jobs::QueueOptions q;
        q.dataDir = dir;
        q.workers = 0;  // requests only: nothing runs
        queue = std::make_unique<jobs::JobQueue>(*store, events, metrics, jobs::Executor(), q);
        http::ApiConfig c;
        c.dataDir = dir;
        c.staticDir = dir / "static";
        c.corsOrigins = {"https://viewer.example"};
        c.limits.maxQueuedPerUser = 1 << 30;
        api = std::make_unique<http::Api>(c, *store, *queue, events, metrics);
    }
    ~World() {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
    }
};

World& world() {
    static World w;
    return w;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    namespace bhttp = boost::beast::http;
    World& w = world();
    const http::HttpLimits limits;
    const std::string_view bytes(reinterpret_cast<const char*>(data), size);

    bhttp::request_parser<bhttp::string_body> parser;
    parser.header_limit(static_cast<std::uint32_t>(limits.maxHeaderBytes));
    parser.body_limit(limits.maxBodyBytes);
    parser.eager(true);
    boost::beast::error_code ec;
    parser.put(boost::asio::buffer(bytes.data(), bytes.size()), ec);
    if (!ec && parser.is_done()) {
        http::Request request = http::detail::toRequest(parser.release());
        // Half the inputs are authenticated, so the fuzzer reaches the handlers behind auth.
        if (request.header("authorization").empty() && size > 0 && (data[0] & 1)) {
            request.headers.emplace_back("authorization", "Bearer " + w.token);
        }
        const http::Response response = w.api->handle(request);
        if (response.status < 100 || response.status > 599) __builtin_trap();
        // Bodies handed to the case validator on their own as well.
        caseio::validateCaseText(request.body, caseio::ValidationLimits{});
    } else {
        caseio::validateCaseText(bytes, caseio::ValidationLimits{});
    }
    return 0;
}
