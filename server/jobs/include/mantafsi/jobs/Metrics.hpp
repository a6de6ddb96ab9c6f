#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

namespace mantafsi::jobs {

/// Process-wide counters for GET /metrics (lock-free; relaxed ordering is enough for counts).
class Metrics {
  public:
    /// Upper bounds of the job-duration histogram buckets, s (the last bucket is +Inf).
    static constexpr std::array<double, 9> kDurationBuckets = {1,   5,   10,   30,   60,
                                                               300, 900, 3600, 14400};

    /// Counts an HTTP response with this status code.
    void countResponse(int status);
    /// Records a finished run: its final status and wall time, s.
    void recordJob(const std::string& finalStatus, double seconds);
    /// Records a finished on-demand render and its wall time, s.
    void recordRender(bool successful, double seconds);

    /// Prometheus text-format lines for the counters (without the gauges read from the store).
    std::string prometheusText() const;

  private:
    std::array<std::atomic<std::uint64_t>, 6> responsesByClass_{};  ///< Index = status / 100.
    std::array<std::atomic<std::uint64_t>, 600> responsesByCode_{};
    std::array<std::atomic<std::uint64_t>, kDurationBuckets.size() + 1> durationBuckets_{};
    std::atomic<std::uint64_t> durationCount_{0};
    std::atomic<std::uint64_t> durationSumMillis_{0};
    std::atomic<std::uint64_t> successful_{0}, failed_{0}, dismissed_{0};
    std::atomic<std::uint64_t> rendersSuccessful_{0}, rendersFailed_{0};
    std::atomic<std::uint64_t> renderMillis_{0};
};

}  // namespace mantafsi::jobs
