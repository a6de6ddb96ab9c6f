#include "mantafsi/jobs/EventHub.hpp"

#include <chrono>

namespace mantafsi::jobs {

EventHub::EventHub() {
    startVersion_ =
        static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                       std::chrono::system_clock::now().time_since_epoch())
                                       .count());
    nextVersion_ = startVersion_ + 1;
}

std::uint64_t EventHub::subscribe(const std::string& jobId, Listener listener) {
    std::lock_guard lock(mutex_);
    auto& e = entries_[jobId];
    if (e.version == 0) e.version = startVersion_;
    const std::uint64_t h = nextHandle_++;
    e.listeners.emplace_back(h, std::move(listener));
    return h;
}

void EventHub::unsubscribe(const std::string& jobId, std::uint64_t handle) {
    std::lock_guard lock(mutex_);
    auto it = entries_.find(jobId);
    if (it == entries_.end()) return;
    std::erase_if(it->second.listeners, [handle](const auto& p) { return p.first == handle; });
}

void EventHub::publish(const std::string& jobId, bool final) {
    std::vector<Listener> toCall;
    {
        std::lock_guard lock(mutex_);
        auto& e = entries_[jobId];
        e.version = nextVersion_++;
        toCall.reserve(e.listeners.size());
        for (const auto& [h, l] : e.listeners)
            toCall.push_back(l);
        if (final && e.listeners.empty()) entries_.erase(jobId);
    }
    for (const auto& l : toCall)
        l();
}

std::uint64_t EventHub::version(const std::string& jobId) const {
    std::lock_guard lock(mutex_);
    auto it = entries_.find(jobId);
    return it == entries_.end() ? startVersion_ : it->second.version;
}

}  // namespace mantafsi::jobs
