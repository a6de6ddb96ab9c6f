#include "mantafsi/jobs/Metrics.hpp"

#include <sstream>

namespace mantafsi::jobs {

void Metrics::countResponse(int status) {
    if (status >= 100 && status < 600) {
        responsesByCode_[static_cast<std::size_t>(status)].fetch_add(1, std::memory_order_relaxed);
        responsesByClass_[static_cast<std::size_t>(status / 100)].fetch_add(
            1, std::memory_order_relaxed);
    }
}

void Metrics::recordJob(const std::string& finalStatus, double seconds) {
    if (finalStatus == "successful")
        successful_.fetch_add(1, std::memory_order_relaxed);
    else if (finalStatus == "failed")
        failed_.fetch_add(1, std::memory_order_relaxed);
    else
        dismissed_.fetch_add(1, std::memory_order_relaxed);
    std::size_t b = 0;
    while (b < kDurationBuckets.size() && seconds > kDurationBuckets[b])
        ++b;
    durationBuckets_[b].fetch_add(1, std::memory_order_relaxed);
    durationCount_.fetch_add(1, std::memory_order_relaxed);
    durationSumMillis_.fetch_add(static_cast<std::uint64_t>(seconds * 1000.0),
                                 std::memory_order_relaxed);
}

void Metrics::recordRender(bool successful, double seconds) {
    (successful ? rendersSuccessful_ : rendersFailed_).fetch_add(1, std::memory_order_relaxed);
    renderMillis_.fetch_add(static_cast<std::uint64_t>(seconds * 1000.0),
                            std::memory_order_relaxed);
}

std::string Metrics::prometheusText() const {
    std::ostringstream os;
    os << "# HELP mantafsi_http_responses_total HTTP responses sent, by status code.\n"
          "# TYPE mantafsi_http_responses_total counter\n";
    for (std::size_t c = 100; c < responsesByCode_.size(); ++c) {
        const auto n = responsesByCode_[c].load(std::memory_order_relaxed);
        if (n) os << "mantafsi_http_responses_total{code=\"" << c << "\"} " << n << '\n';
    }
    os << "# HELP mantafsi_runs_finished_total Runs that ended in this process, by final status.\n"
          "# TYPE mantafsi_runs_finished_total counter\n"
       << "mantafsi_runs_finished_total{status=\"successful\"} " << successful_.load() << '\n'
       << "mantafsi_runs_finished_total{status=\"failed\"} " << failed_.load() << '\n'
       << "mantafsi_runs_finished_total{status=\"dismissed\"} " << dismissed_.load() << '\n';
    os << "# HELP mantafsi_job_duration_seconds Wall time of runs that ended in this process.\n"
          "# TYPE mantafsi_job_duration_seconds histogram\n";
    std::uint64_t cumulative = 0;
    for (std::size_t b = 0; b < kDurationBuckets.size(); ++b) {
        cumulative += durationBuckets_[b].load(std::memory_order_relaxed);
        os << "mantafsi_job_duration_seconds_bucket{le=\"" << kDurationBuckets[b] << "\"} "
           << cumulative << '\n';
    }
    cumulative += durationBuckets_.back().load(std::memory_order_relaxed);
    os << "mantafsi_job_duration_seconds_bucket{le=\"+Inf\"} " << cumulative << '\n'
       << "mantafsi_job_duration_seconds_sum "
       << static_cast<double>(durationSumMillis_.load()) / 1000.0 << '\n'
       << "mantafsi_job_duration_seconds_count " << durationCount_.load() << '\n';
    os << "# HELP mantafsi_renders_finished_total On-demand renders that ended, by outcome.\n"
          "# TYPE mantafsi_renders_finished_total counter\n"
       << "mantafsi_renders_finished_total{status=\"successful\"} " << rendersSuccessful_.load()
       << '\n'
       << "mantafsi_renders_finished_total{status=\"failed\"} " << rendersFailed_.load() << '\n'
       << "# HELP mantafsi_render_seconds_total Wall time spent on on-demand renders.\n"
          "# TYPE mantafsi_render_seconds_total counter\n"
       << "mantafsi_render_seconds_total " << static_cast<double>(renderMillis_.load()) / 1000.0
       << '\n';
    return os.str();
}

}  // namespace mantafsi::jobs
