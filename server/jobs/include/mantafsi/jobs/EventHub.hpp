#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace mantafsi::jobs {

/// Tells listeners (Server-Sent-Event streams) that a job's status or progress changed.
///
/// Each change gets an event id from one process-wide counter that starts at the start time in
/// microseconds, so ids grow across restarts. Listeners are told *that* something changed and
/// read the current state themselves: slow streams coalesce changes instead of queueing them.
/// Thread-safe; listeners are called on the publishing thread and must only post work.
class EventHub {
  public:
    using Listener = std::function<void()>;

    EventHub();

    /// Registers a listener for one job; returns a handle for unsubscribe().
    std::uint64_t subscribe(const std::string& jobId, Listener listener);
    /// Removes a listener (harmless if already gone).
    void unsubscribe(const std::string& jobId, std::uint64_t handle);
    /// Records a change of a job and calls its listeners. `final` forgets the job once told.
    void publish(const std::string& jobId, bool final = false);
    /// Event id of the job's latest change (the start id when none was seen by this process).
    std::uint64_t version(const std::string& jobId) const;

  private:
    struct Entry {
        std::uint64_t version = 0;
        std::vector<std::pair<std::uint64_t, Listener>> listeners;
    };
    mutable std::mutex mutex_;
    std::unordered_map<std::string, Entry> entries_;
    std::uint64_t startVersion_;
    std::uint64_t nextVersion_;
    std::uint64_t nextHandle_ = 1;
};

}  // namespace mantafsi::jobs
