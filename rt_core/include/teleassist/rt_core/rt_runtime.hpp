#pragma once
// The RT runtime [DESIGN §4]: process set-up (memory locking, malloc tuning, heap prefault,
// CPU DMA latency), the RT thread's set-up (SCHED_FIFO, affinity, stack prefault), and the
// periodic loop that calls the control cycle with clock_nanosleep(CLOCK_MONOTONIC,
// TIMER_ABSTIME). Every set-up step is reported on its own; with RtPolicy::enforce a failed
// step refuses the start and names the step, with RtPolicy::warn the loop runs anyway.
// Overruns: a cycle that ends after the next planned wake-up is an overrun; the next wake-up is
// the first period slot of the original grid after the cycle's end (missed slots are skipped
// and counted, never caught up). Details: docs/realtime.md.

#include <pthread.h>

#include <atomic>
#include <concepts>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <type_traits>
#include <vector>

#include "teleassist/config/runtime.hpp"
#include "teleassist/rt_core/cycle_statistics.hpp"

namespace teleassist::rt_core {

using RtPolicy = config::RtPolicy;

// Names of the set-up steps, as they appear in reports.
inline constexpr std::string_view kStepMallocTuning = "malloc_tuning";
inline constexpr std::string_view kStepMlockall = "mlockall";
inline constexpr std::string_view kStepHeapPrefault = "heap_prefault";
inline constexpr std::string_view kStepCpuDmaLatency = "cpu_dma_latency";
inline constexpr std::string_view kStepSchedFifo = "sched_fifo";
inline constexpr std::string_view kStepCpuAffinity = "cpu_affinity";
inline constexpr std::string_view kStepStackPrefault = "stack_prefault";
inline constexpr std::string_view kStepRtThreadHeapPrefault = "rt_thread_heap_prefault";
// The RT thread's name (pthread_setname_np; /proc/PID/task/TID/comm).
inline constexpr const char* kRtLoopThreadName = "rt-loop";

struct RtSetupStep {
  std::string step;  // one of the kStep* names
  bool ok = false;
  std::string message;  // what was done, or why it failed (with errno text)
};

struct RtSetupReport {
  RtPolicy policy = RtPolicy::warn;
  std::vector<RtSetupStep> steps;

  [[nodiscard]] bool all_ok() const noexcept;
  // enforce and a step failed: the loop must not (and RtLoop does not) run.
  [[nodiscard]] bool refused() const noexcept { return policy == RtPolicy::enforce && !all_ok(); }
  // "cpu_affinity: CPU 4095 does not exist ...; sched_fifo: ..."; empty when all ok.
  [[nodiscard]] std::string failures() const;
  // One line per step: "[ ok ] mlockall: ..." / "[FAIL] ...".
  [[nodiscard]] std::string describe() const;
  [[nodiscard]] const RtSetupStep* find(std::string_view step) const noexcept;
};

// Process-wide set-up, done once before the RT thread starts. Holds /dev/cpu_dma_latency open
// (the kernel keeps the 0 µs request only while the file is open) until destroyed. Non-RT.
class RtProcess {
 public:
  RtProcess(const config::RuntimeParameters& parameters, RtPolicy policy);
  RtProcess(const RtProcess&) = delete;
  RtProcess& operator=(const RtProcess&) = delete;
  RtProcess(RtProcess&&) = delete;
  RtProcess& operator=(RtProcess&&) = delete;
  ~RtProcess();

  [[nodiscard]] const RtSetupReport& report() const noexcept { return report_; }

 private:
  RtSetupReport report_;
  int dma_latency_fd_ = -1;
};

// What the loop tells the cycle each period.
struct CycleTiming {
  std::uint64_t cycle = 0;           // 0, 1, 2, ...
  std::int64_t planned_wake_ns = 0;  // CLOCK_MONOTONIC
  std::int64_t wake_ns = 0;          // CLOCK_MONOTONIC, when the wait returned
  std::int64_t wake_latency_ns = 0;  // wake_ns − planned_wake_ns
  // Periods missed by consecutive late cycles, up to and including the previous cycle: a late
  // cycle that overran k periods adds k (one long stall counts as the periods it missed).
  std::uint32_t consecutive_overruns = 0;
  // consecutive_overruns ≥ max_consecutive_overruns: a safe-stop trigger
  // (SafetyInputs::overrun_limit_reached).
  bool overrun_limit_reached = false;
};

struct RtLoopOptions {
  std::int64_t period_ns = 1'000'000;  // 1 / scenario.sample_rate_hz
  double duration_s = 0.0;             // > 0: stop after this long; 0 = until request_stop()
  std::uint32_t max_consecutive_overruns = 10;  // safety.max_consecutive_overruns
  config::RuntimeParameters runtime;            // priority, cpu_affinity, prefault_stack_kib
  RtPolicy policy = RtPolicy::warn;
};

// A cycle is any object callable as `void(const CycleTiming&) noexcept`; it is called through a
// plain function pointer (no std::function, nothing allocated per cycle).
template <class Cycle>
concept RtCycle = std::is_nothrow_invocable_v<Cycle&, const CycleTiming&>;

class RtLoop {
 public:
  // `statistics` must outlive the loop; it is written by the RT thread only.
  RtLoop(const RtLoopOptions& options, CycleStatistics& statistics);
  RtLoop(const RtLoop&) = delete;
  RtLoop& operator=(const RtLoop&) = delete;
  RtLoop(RtLoop&&) = delete;
  RtLoop& operator=(RtLoop&&) = delete;
  ~RtLoop();  // request_stop() and wait()

  // Non-RT. Starts the RT thread, waits for its set-up steps and returns their report; when the
  // policy is enforce and a step failed (report.refused()) no cycle runs. `process` (may be
  // null) is the process set-up: its failures also refuse an enforce start, and its steps are
  // included in the returned report. `cycle` must outlive the loop.
  template <RtCycle Cycle>
  RtSetupReport start(Cycle& cycle, const RtProcess* process = nullptr) {
    return start_thread(
        &cycle, [](void* c, const CycleTiming& t) noexcept { (*static_cast<Cycle*>(c))(t); },
        process);
  }

  // Any thread, lock-free.
  void request_stop() noexcept { stop_.store(true, std::memory_order_release); }
  [[nodiscard]] bool running() const noexcept { return running_.load(std::memory_order_acquire); }
  // Non-RT. Blocks until the loop thread has ended (duration over or stop requested).
  void wait();

 private:
  using CycleFunction = void (*)(void*, const CycleTiming&) noexcept;
  RtSetupReport start_thread(void* cycle, CycleFunction function, const RtProcess* process);
  static void* thread_entry(void* self) noexcept;
  void thread_main() noexcept;
  void run_cycles() noexcept;

  RtLoopOptions options_;
  CycleStatistics& statistics_;
  void* cycle_ = nullptr;
  CycleFunction function_ = nullptr;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  bool joinable_ = false;
  pthread_t thread_{};
  // Set-up handshake (before the first cycle only).
  std::mutex setup_mutex_;
  std::condition_variable setup_done_;
  bool setup_finished_ = false;
  bool refuse_ = false;  // the process set-up already refuses (enforce)
  RtSetupReport thread_report_;
};

}  // namespace teleassist::rt_core
