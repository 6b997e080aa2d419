// RT runtime [DESIGN §4]: set-up steps and the periodic loop (docs/realtime.md).
#include "teleassist/rt_core/rt_runtime.hpp"

#include <alloca.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <malloc.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/sysinfo.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <stdexcept>
#include <system_error>

#include "teleassist/rt_core/allocation_hook.hpp"

namespace teleassist::rt_core {

namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

std::string errno_text(int error) {
  return fmt::format("{} ({})", std::error_code(error, std::generic_category()).message(), error);
}

std::int64_t now_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

timespec to_timespec(std::int64_t ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(ns % kNsPerS);
  return ts;
}

void add_step(RtSetupReport& r, std::string_view step, bool ok, std::string message) {
  r.steps.push_back({std::string(step), ok, std::move(message)});
}

// Touches `bytes` of the stack below the caller's frame, so the pages are mapped (and locked by
// mlockall) before the loop: a first touch inside a cycle would be a page fault.
__attribute__((noinline)) void prefault_stack(std::size_t bytes) noexcept {
  auto* stack = static_cast<volatile unsigned char*>(alloca(bytes));
  const auto page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  for (std::size_t i = 0; i < bytes; i += page) stack[i] = 0;
  if (bytes > 0) stack[bytes - 1] = 0;
}

// Allocates `mib` MiB, touches every page and frees the block: with the malloc tuning the pages
// stay in the calling thread's arena, so later allocations there find them resident.
void prefault_heap(RtSetupReport& r, std::string_view step, int mib, std::string_view by) {
  if (mib == 0) {
    add_step(r, step, true, "skipped (runtime.prefault_heap_mib: 0)");
    return;
  }
  const auto bytes = static_cast<std::size_t>(mib) << 20U;
  // NOLINTNEXTLINE(cppcoreguidelines-no-malloc): the point is the C heap itself.
  auto* block = static_cast<volatile unsigned char*>(std::malloc(bytes));
  if (block == nullptr) {
    add_step(r, step, false, fmt::format("malloc({} MiB) failed", mib));
    return;
  }
  const auto page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  for (std::size_t i = 0; i < bytes; i += page) block[i] = 0;
  std::free(const_cast<unsigned char*>(block));  // NOLINT: see above
  add_step(r, step, true, fmt::format("{} MiB allocated, touched and freed{}", mib, by));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// RtSetupReport

bool RtSetupReport::all_ok() const noexcept {
  return std::all_of(steps.begin(), steps.end(), [](const RtSetupStep& s) { return s.ok; });
}

std::string RtSetupReport::failures() const {
  std::string out;
  for (const auto& s : steps) {
    if (s.ok) continue;
    if (!out.empty()) out += "; ";
    out += fmt::format("{}: {}", s.step, s.message);
  }
  return out;
}

std::string RtSetupReport::describe() const {
  std::string out;
  for (const auto& s : steps) {
    out += fmt::format("[{}] {}: {}\n", s.ok ? " ok " : "FAIL", s.step, s.message);
  }
  return out;
}

const RtSetupStep* RtSetupReport::find(std::string_view step) const noexcept {
  for (const auto& s : steps) {
    if (s.step == step) return &s;
  }
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// RtProcess

RtProcess::RtProcess(const config::RuntimeParameters& p, RtPolicy policy) {
  report_.policy = policy;
  // Order matters: malloc must keep freed memory before the heap prefault frees its block, and
  // mlockall(MCL_FUTURE) must be active when the prefaulted pages are touched.
  if (!p.tune_malloc) {
    add_step(report_, kStepMallocTuning, true, "skipped (runtime.tune_malloc: false)");
  } else {
    // mallopt returns 1 on success and does not set errno. It is not thread-safe against other
    // mallopt calls; RtProcess is made once, at start-up.
    const bool trim = ::mallopt(M_TRIM_THRESHOLD, -1) == 1;  // NOLINT(concurrency-mt-unsafe)
    const bool mmap = ::mallopt(M_MMAP_MAX, 0) == 1;         // NOLINT(concurrency-mt-unsafe)
    // One arena: threads started from now on (the RT thread among them) share the main arena,
    // which the heap prefault below warms. Threads that already have an arena keep it, so the
    // RT thread also prefaults its own (RtLoop, step rt_thread_heap_prefault).
    const bool arenas = ::mallopt(M_ARENA_MAX, 1) == 1;  // NOLINT(concurrency-mt-unsafe)
    const bool ok = trim && mmap && arenas;
    add_step(
        report_, kStepMallocTuning, ok,
        ok ? std::string("M_TRIM_THRESHOLD = -1 (never trim), M_MMAP_MAX = 0, M_ARENA_MAX = 1")
           : fmt::format("mallopt failed: M_TRIM_THRESHOLD {}, M_MMAP_MAX {}, M_ARENA_MAX {}",
                         trim ? "ok" : "failed", mmap ? "ok" : "failed", arenas ? "ok" : "failed"));
  }
  if (!p.lock_memory) {
    add_step(report_, kStepMlockall, true, "skipped (runtime.lock_memory: false)");
  } else if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    add_step(report_, kStepMlockall, true, "MCL_CURRENT | MCL_FUTURE");
  } else {
    add_step(report_, kStepMlockall, false,
             fmt::format("mlockall(MCL_CURRENT | MCL_FUTURE): {}", errno_text(errno)));
  }
  prefault_heap(report_, kStepHeapPrefault, p.prefault_heap_mib, "");
  if (!p.cpu_dma_latency) {
    add_step(report_, kStepCpuDmaLatency, true, "skipped (runtime.cpu_dma_latency: false)");
  } else {
    dma_latency_fd_ = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    if (dma_latency_fd_ < 0) {
      add_step(report_, kStepCpuDmaLatency, false,
               fmt::format("open /dev/cpu_dma_latency: {}", errno_text(errno)));
    } else {
      const std::int32_t zero = 0;
      if (::write(dma_latency_fd_, &zero, sizeof zero) == static_cast<ssize_t>(sizeof zero)) {
        add_step(report_, kStepCpuDmaLatency, true, "0 µs, held while the process runs");
      } else {
        add_step(report_, kStepCpuDmaLatency, false,
                 fmt::format("write /dev/cpu_dma_latency: {}", errno_text(errno)));
        ::close(dma_latency_fd_);
        dma_latency_fd_ = -1;
      }
    }
  }
}

RtProcess::~RtProcess() {
  if (dma_latency_fd_ >= 0) ::close(dma_latency_fd_);
}

// ---------------------------------------------------------------------------------------------
// RtLoop

RtLoop::RtLoop(const RtLoopOptions& options, CycleStatistics& statistics)
    : options_(options), statistics_(statistics) {
  if (options_.period_ns <= 0) throw std::invalid_argument("RtLoop: period must be > 0");
  if (!(options_.duration_s >= 0.0)) throw std::invalid_argument("RtLoop: duration must be >= 0");
  if (statistics.period_ns() != options_.period_ns) {
    throw std::invalid_argument(
        fmt::format("RtLoop: statistics kept for a period of {} ns, loop period {} ns",
                    statistics.period_ns(), options_.period_ns));
  }
}

RtLoop::~RtLoop() {
  request_stop();
  wait();
}

void RtLoop::wait() {
  if (joinable_) {
    ::pthread_join(thread_, nullptr);
    joinable_ = false;
  }
}

RtSetupReport RtLoop::start_thread(void* cycle, CycleFunction function, const RtProcess* process) {
  if (joinable_) throw std::logic_error("RtLoop::start: already started");
  cycle_ = cycle;
  function_ = function;
  stop_.store(false, std::memory_order_relaxed);
  RtSetupReport report;
  report.policy = options_.policy;
  if (process != nullptr) report.steps = process->report().steps;
  refuse_ = options_.policy == RtPolicy::enforce && !report.all_ok();
  setup_finished_ = false;
  thread_report_ = {};

  pthread_attr_t attr;
  ::pthread_attr_init(&attr);
  // The stack must hold the prefaulted part plus what the cycle itself uses.
  const std::size_t stack =
      std::max<std::size_t>(std::size_t{8} << 20U,
                            (static_cast<std::size_t>(options_.runtime.prefault_stack_kib) << 10U) +
                                (std::size_t{1} << 20U));
  ::pthread_attr_setstacksize(&attr, stack);
  const int created = ::pthread_create(&thread_, &attr, &RtLoop::thread_entry, this);
  ::pthread_attr_destroy(&attr);
  if (created != 0) {
    throw std::runtime_error(fmt::format("RtLoop: pthread_create: {}", errno_text(created)));
  }
  joinable_ = true;
  {
    std::unique_lock lock(setup_mutex_);
    setup_done_.wait(lock, [this] { return setup_finished_; });
  }
  for (auto& s : thread_report_.steps) report.steps.push_back(std::move(s));
  if (report.refused()) wait();
  return report;
}

void* RtLoop::thread_entry(void* self) noexcept {
  static_cast<RtLoop*>(self)->thread_main();
  return nullptr;
}

void RtLoop::thread_main() noexcept {
  // Set-up steps of the RT thread itself (scheduling and affinity are per thread). This part
  // may allocate (report strings); the loop below does not.
  RtSetupReport r;
  // Named, so that ps -L, top -H and the process tests find the RT thread ("rt-loop").
  ::pthread_setname_np(::pthread_self(), kRtLoopThreadName);
  try {
    const config::RuntimeParameters& p = options_.runtime;
    sched_param param{};
    param.sched_priority = p.priority;
    const int sched = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param);
    add_step(r, kStepSchedFifo, sched == 0,
             sched == 0 ? fmt::format("SCHED_FIFO priority {}", p.priority)
                        : fmt::format("pthread_setschedparam(SCHED_FIFO, {}): {}", p.priority,
                                      errno_text(sched)));
    if (p.cpu_affinity.empty()) {
      add_step(r, kStepCpuAffinity, true, "not pinned (runtime.cpu_affinity: [])");
    } else {
      const int configured = ::get_nprocs_conf();
      const int highest = *std::max_element(p.cpu_affinity.begin(), p.cpu_affinity.end());
      if (highest >= configured) {
        add_step(r, kStepCpuAffinity, false,
                 fmt::format("CPU {} does not exist (this machine has CPUs 0-{})", highest,
                             configured - 1));
      } else {
        const auto count = static_cast<std::size_t>(configured);
        cpu_set_t* set = CPU_ALLOC(count);
        const std::size_t size = CPU_ALLOC_SIZE(count);
        CPU_ZERO_S(size, set);
        for (int cpu : p.cpu_affinity) CPU_SET_S(static_cast<std::size_t>(cpu), size, set);
        const int affinity = ::pthread_setaffinity_np(::pthread_self(), size, set);
        CPU_FREE(set);
        // fmt::join, not `"," + std::to_string(cpu)`: GCC 12 at -O3 reports a false -Wrestrict in
        // the inlined operator+ of a literal and a temporary string (GCC bug 105329).
        const std::string cpus = fmt::format("{}", fmt::join(p.cpu_affinity, ","));
        add_step(r, kStepCpuAffinity, affinity == 0,
                 affinity == 0 ? fmt::format("pinned to CPU {}", cpus)
                               : fmt::format("pthread_setaffinity_np(CPU {}): {}", cpus,
                                             errno_text(affinity)));
      }
    }
    const auto stack_bytes = static_cast<std::size_t>(p.prefault_stack_kib) << 10U;
    prefault_stack(stack_bytes);
    add_step(r, kStepStackPrefault, true,
             stack_bytes == 0 ? std::string("skipped (runtime.prefault_stack_kib: 0)")
                              : fmt::format("{} KiB touched", p.prefault_stack_kib));
    // The RT thread's own malloc arena (it allocated its set-up strings above, and may have
    // been given an arena other than the one RtProcess warmed): allocated, touched and freed
    // from this thread, so a later allocation here finds resident pages.
    prefault_heap(r, kStepRtThreadHeapPrefault, p.prefault_heap_mib, " by the RT thread");
  } catch (...) {
    add_step(r, "setup", false, "out of memory while reporting the set-up");
  }
  const bool refuse = refuse_ || (options_.policy == RtPolicy::enforce && !r.all_ok());
  if (!refuse) running_.store(true, std::memory_order_release);
  {
    std::lock_guard lock(setup_mutex_);
    thread_report_ = std::move(r);
    setup_finished_ = true;
  }
  setup_done_.notify_all();
  if (refuse) return;
  run_cycles();
  running_.store(false, std::memory_order_release);
}

void RtLoop::run_cycles() noexcept {
  const std::int64_t period = options_.period_ns;
  const bool counting = allocation_counting_available();
  statistics_.mark_started(process_page_faults(), counting);
  const std::uint64_t allocations_at_start = thread_allocation_count();
  const std::uint64_t thread_faults_at_start = thread_page_faults();

  const std::int64_t start = now_ns();
  const std::int64_t end_ns =
      options_.duration_s > 0.0
          ? start + static_cast<std::int64_t>(options_.duration_s * static_cast<double>(kNsPerS))
          : INT64_MAX;
  std::int64_t planned = start + period;
  CycleTiming timing;
  std::uint32_t consecutive = 0;
  while (!stop_.load(std::memory_order_acquire) && planned <= end_ns) {
    const timespec wake_at = to_timespec(planned);
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake_at, nullptr) == EINTR) {
    }
    const std::int64_t woke = now_ns();
    timing.planned_wake_ns = planned;
    timing.wake_ns = woke;
    timing.wake_latency_ns = woke - planned;
    timing.consecutive_overruns = consecutive;
    timing.overrun_limit_reached = consecutive >= options_.max_consecutive_overruns;

    function_(cycle_, timing);

    const std::int64_t finished = now_ns();
    // Overrun: the cycle ended after the next planned wake-up. The next wake-up is the first
    // slot of the original grid after `finished`; the slots in between are skipped (a late
    // cycle is not followed by a burst of catch-up cycles, and the phase stays put).
    const std::int64_t slots = (finished - planned) / period + 1;  // ≥ 1
    const bool overrun = slots > 1;
    const bool limit_before = consecutive >= options_.max_consecutive_overruns;
    // The limit counts missed periods, not late cycles: one 300 ms stall (SIGSTOP, an SMI) at
    // 1 kHz is one late cycle but 300 periods without control, and must trip the stop just as
    // 300 late cycles in a row would. The stale-sensor and stale-drive limits count executed
    // cycles and so cannot see it. Saturating: a stall of years does not wrap the counter.
    const auto missed = static_cast<std::uint64_t>(slots - 1);
    consecutive = overrun ? static_cast<std::uint32_t>(std::min<std::uint64_t>(
                                std::uint64_t{consecutive} + missed, UINT32_MAX))
                          : 0;
    CycleSample sample;
    sample.wake_latency_ns = timing.wake_latency_ns;
    sample.overrun = overrun;
    // Skipped slots of the run only: a stall across the end of a timed run leaves slots past
    // end_ns, which were never planned (cycles + skipped_periods = the run's slots).
    sample.skipped_periods =
        std::min(missed, static_cast<std::uint64_t>((end_ns - planned) / period));
    sample.consecutive_overruns = consecutive;
    sample.overrun_limit_reached =
        !limit_before && consecutive >= options_.max_consecutive_overruns;
    sample.allocations_after_start = thread_allocation_count() - allocations_at_start;
    statistics_.begin_record(sample);
    statistics_.finish_record(now_ns() - woke);  // wake to the end of the bookkeeping
    planned += slots * period;
    ++timing.cycle;
  }
  statistics_.mark_finished(
      thread_page_faults() - thread_faults_at_start,
      counting ? std::optional<std::uint64_t>(thread_allocation_count() - allocations_at_start)
               : std::nullopt);
}

}  // namespace teleassist::rt_core
