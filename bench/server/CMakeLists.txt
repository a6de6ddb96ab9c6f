# Service benchmarks: GET /jobs/{id} throughput and latency over 64 keep-alive connections, and
# accepting a 1000-case sweep; the service runs in-process with idle workers.
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
mantafsi_bench(server_bench
    SOURCES ServerBench.cpp
    LIBS mantafsi_server Boost::headers nlohmann_json::nlohmann_json)
