#pragma once
// RtStatus publisher (DESIGN §6): a non-RT thread of teleassist-rt that builds an RtStatus from
// the controller's atomics and the statistics snapshot at ipc.dds.status_rate_hz and hands it to
// `publish` (a DDS writer in teleassist-rt). A failing publish (DdsError, bad_alloc, anything)
// never ends the process: it is caught and counted (faults()), and after kDegradeAfter failures
// in a row the thread slows to one attempt per second until a publish succeeds again.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <thread>

#include "teleassist/ipc/messages.hpp"
#include "teleassist/ipc/thread_faults.hpp"
#include "teleassist/rt_core/controller.hpp"
#include "teleassist/rt_core/cycle_statistics.hpp"

namespace teleassist::rt_core {

// One RtStatus from the controller's counters and a statistics snapshot (taken into `scratch`);
// opens a new wake-up latency window (CycleStatistics::take_window_max_wake_latency_ns), so
// only the status publisher calls it in teleassist-rt. Non-RT.
[[nodiscard]] ipc::RtStatus build_status(const Controller& controller, CycleStatistics& statistics,
                                         StatisticsSnapshot& scratch, std::uint64_t sequence);

class StatusPublisher {
 public:
  using Publish = std::function<void(const ipc::RtStatus&)>;
  static constexpr std::uint64_t kDegradeAfter = 10;

  // Starts the thread. `controller` and `statistics` must outlive the publisher. rate_hz > 0.
  StatusPublisher(Publish publish, const Controller& controller, CycleStatistics& statistics,
                  double rate_hz);
  ~StatusPublisher();  // stops and joins
  StatusPublisher(const StatusPublisher&) = delete;
  StatusPublisher& operator=(const StatusPublisher&) = delete;
  StatusPublisher(StatusPublisher&&) = delete;
  StatusPublisher& operator=(StatusPublisher&&) = delete;

  // Attempts (successful or not) and successful publishes.
  [[nodiscard]] std::uint64_t attempts() const noexcept {
    return attempts_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint64_t published() const noexcept {
    return published_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] const ipc::ThreadFaults& faults() const noexcept { return faults_; }
  // True while the thread is backed off (kDegradeAfter failures in a row).
  [[nodiscard]] bool degraded() const noexcept { return faults_.consecutive() >= kDegradeAfter; }

 private:
  void run() noexcept;

  Publish publish_;
  const Controller& controller_;
  CycleStatistics& statistics_;
  std::chrono::nanoseconds period_;
  ipc::ThreadFaults faults_{"status publisher"};
  std::atomic<std::uint64_t> attempts_{0};
  std::atomic<std::uint64_t> published_{0};
  std::atomic<bool> done_{false};
  std::thread thread_;
};

}  // namespace teleassist::rt_core
