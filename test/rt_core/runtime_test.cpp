// RtProcess / RtLoop: a 2 s run at 1 kHz with policy warn (statistics printed, never judged on
// absolute latency), enforce refusing an impossible request and naming the step, overrun
// counting and re-basing, stop requests.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "teleassist/rt_core/allocation_hook.hpp"
#include "teleassist/rt_core/rt_runtime.hpp"

namespace teleassist::rt_core {
namespace {

using ::testing::HasSubstr;

std::int64_t monotonic_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void spin_for(std::int64_t ns) noexcept {
  const std::int64_t until = monotonic_ns() + ns;
  while (monotonic_ns() < until) {
  }
}

// A cycle with a little arithmetic, recording what the loop told it (preallocated).
struct CountingCycle {
  explicit CountingCycle(std::size_t capacity) { timings.reserve(capacity); }
  void operator()(const CycleTiming& t) noexcept {
    if (timings.size() < timings.capacity()) timings.push_back(t);
    for (int i = 0; i < 200; ++i) work = work * 1.0000001 + 1.0;
    calls.fetch_add(1, std::memory_order_relaxed);
  }
  std::vector<CycleTiming> timings;
  std::atomic<std::uint64_t> calls{0};
  double work = 0.0;
};

config::RuntimeParameters small_runtime() {
  config::RuntimeParameters p;
  p.prefault_stack_kib = 64;
  p.prefault_heap_mib = 4;
  return p;
}

TEST(RuntimeLoop, RunsTwoSecondsAtOneKilohertzWithoutAllocating) {
  ASSERT_TRUE(allocation_counting_available());  // the test support links the counter
  const config::RuntimeParameters params = small_runtime();
  RtProcess process(params, RtPolicy::warn);
  CycleStatistics stats(1'000'000);
  RtLoopOptions options;
  options.period_ns = 1'000'000;
  options.duration_s = 2.0;
  options.runtime = params;
  options.policy = RtPolicy::warn;
  CountingCycle cycle(3000);
  RtLoop loop(options, stats);
  const RtSetupReport report = loop.start(cycle, &process);
  EXPECT_FALSE(report.refused());
  for (auto step :
       {kStepMallocTuning, kStepMlockall, kStepHeapPrefault, kStepCpuDmaLatency, kStepSchedFifo,
        kStepCpuAffinity, kStepStackPrefault, kStepRtThreadHeapPrefault}) {
    EXPECT_NE(report.find(step), nullptr) << step;
  }
  loop.wait();
  EXPECT_FALSE(loop.running());
  const StatisticsSnapshot s = stats.snapshot();
  std::printf("RT set-up (policy warn):\n%s", report.describe().c_str());
  std::printf("statistics:\n%s", statistics_json(s).c_str());
  ::testing::Test::RecordProperty("cycles", static_cast<int>(s.cycles));
  ::testing::Test::RecordProperty("overruns", static_cast<int>(s.overruns));
  ::testing::Test::RecordProperty("wake_latency_p99_ns",
                                  static_cast<int>(s.wake_latency.percentile_ns(0.99)));
  ::testing::Test::RecordProperty("wake_latency_max_ns", static_cast<int>(s.wake_latency.max_ns));
  ::testing::Test::RecordProperty("compute_p99_ns",
                                  static_cast<int>(s.compute.percentile_ns(0.99)));

  // Every period slot of the 2 s is either a cycle or a skipped slot; loose bounds for the
  // count itself (a noisy machine skips slots, it never adds cycles).
  EXPECT_EQ(s.cycles, cycle.calls.load());
  EXPECT_LE(s.cycles, 2000U);
  EXPECT_GE(s.cycles, 500U);
  EXPECT_NEAR(static_cast<double>(s.cycles + s.skipped_periods), 2000.0, 2.0);
  EXPECT_EQ(s.wake_latency.count, s.cycles);
  ASSERT_TRUE(s.allocations_after_start.has_value());
  EXPECT_EQ(*s.allocations_after_start, 0U);
  EXPECT_TRUE(s.rt_thread_page_faults_after_start.has_value());
  EXPECT_TRUE(s.page_faults_after_start.has_value());
  // The cycle saw consecutive cycle numbers on the period grid.
  ASSERT_FALSE(cycle.timings.empty());
  const std::int64_t origin = cycle.timings.front().planned_wake_ns;
  for (std::size_t i = 0; i < cycle.timings.size(); ++i) {
    ASSERT_EQ(cycle.timings[i].cycle, i);
    ASSERT_EQ((cycle.timings[i].planned_wake_ns - origin) % options.period_ns, 0);
    ASSERT_GE(cycle.timings[i].wake_latency_ns, 0);
  }
}

TEST(RuntimeLoop, EnforceRefusesAnImpossibleRequestAndNamesTheStep) {
  config::RuntimeParameters params = small_runtime();
  params.priority = 99;
  params.cpu_affinity = {4095};
  CycleStatistics stats(1'000'000);
  RtLoopOptions options;
  options.duration_s = 1.0;
  options.runtime = params;
  options.policy = RtPolicy::enforce;
  CountingCycle cycle(10);
  RtLoop loop(options, stats);
  const RtSetupReport report = loop.start(cycle);
  EXPECT_TRUE(report.refused());
  EXPECT_FALSE(report.all_ok());
  const RtSetupStep* affinity = report.find(kStepCpuAffinity);
  ASSERT_NE(affinity, nullptr);
  EXPECT_FALSE(affinity->ok);
  EXPECT_THAT(affinity->message, HasSubstr("CPU 4095 does not exist"));
  EXPECT_THAT(report.failures(), HasSubstr("cpu_affinity: CPU 4095 does not exist"));
  EXPECT_THAT(report.describe(), HasSubstr("[FAIL] cpu_affinity"));
  loop.wait();
  EXPECT_FALSE(loop.running());
  EXPECT_EQ(cycle.calls.load(), 0U);
  EXPECT_EQ(stats.snapshot().cycles, 0U);
}

TEST(RuntimeLoop, WarnRunsDespiteAFailedStep) {
  config::RuntimeParameters params = small_runtime();
  params.cpu_affinity = {4095};
  CycleStatistics stats(1'000'000);
  RtLoopOptions options;
  options.duration_s = 0.05;
  options.runtime = params;
  CountingCycle cycle(100);
  RtLoop loop(options, stats);
  const RtSetupReport report = loop.start(cycle);
  EXPECT_FALSE(report.refused());
  EXPECT_FALSE(report.all_ok());
  loop.wait();
  EXPECT_GT(cycle.calls.load(), 0U);
}

TEST(RuntimeLoop, EnforceAlsoRefusesWhenAProcessStepFailed) {
  config::RuntimeParameters params = small_runtime();
  params.lock_memory = false;
  params.tune_malloc = false;
  params.prefault_heap_mib = 65536;  // 64 GiB cannot be allocated on this machine
  params.cpu_dma_latency = false;
  RtProcess process(params, RtPolicy::enforce);
  const RtSetupStep* heap = process.report().find(kStepHeapPrefault);
  ASSERT_NE(heap, nullptr);
  if (heap->ok) GTEST_SKIP() << "this machine allocated 64 GiB";
  CycleStatistics stats(1'000'000);
  RtLoopOptions options;
  options.duration_s = 0.05;
  options.runtime = params;
  options.policy = RtPolicy::enforce;
  CountingCycle cycle(10);
  RtLoop loop(options, stats);
  const RtSetupReport report = loop.start(cycle, &process);
  EXPECT_TRUE(report.refused());
  EXPECT_THAT(report.failures(), HasSubstr("heap_prefault: malloc(65536 MiB) failed"));
  loop.wait();
  EXPECT_EQ(cycle.calls.load(), 0U);
}

// Cycles 5–9 compute for 1.5 periods: each is an overrun, the next wake-up is re-based to the
// next slot of the grid (one slot skipped each), and from cycle 8 on the loop reports the
// consecutive-overrun limit (3).
struct OverrunningCycle {
  static constexpr std::int64_t kPeriod = 2'000'000;
  void operator()(const CycleTiming& t) noexcept {
    if (t.cycle < timings.size()) timings[t.cycle] = t;
    if (t.cycle >= 5 && t.cycle <= 9) spin_for(kPeriod * 3 / 2);
  }
  std::array<CycleTiming, 64> timings{};
};

TEST(RuntimeLoop, OverrunsAreCountedAndTheDeadlineIsRebasedOnTheGrid) {
  config::RuntimeParameters params = small_runtime();
  CycleStatistics stats(OverrunningCycle::kPeriod);
  RtLoopOptions options;
  options.period_ns = OverrunningCycle::kPeriod;
  options.duration_s = 0.1;
  options.max_consecutive_overruns = 3;
  options.runtime = params;
  OverrunningCycle cycle;
  RtLoop loop(options, stats);
  (void)loop.start(cycle);
  loop.wait();
  const StatisticsSnapshot s = stats.snapshot();
  EXPECT_GE(s.overruns, 5U);
  EXPECT_GE(s.skipped_periods, 5U);
  EXPECT_GE(s.max_consecutive_overruns, 5U);
  EXPECT_GE(s.overrun_limit_events, 1U);
  EXPECT_TRUE(cycle.timings[8].overrun_limit_reached);
  EXPECT_GE(cycle.timings[8].consecutive_overruns, 3U);
  // After each late cycle the next planned wake-up is the first grid slot after its end.
  const std::int64_t origin = cycle.timings[0].planned_wake_ns;
  for (std::size_t i = 6; i <= 10; ++i) {
    const std::int64_t gap =
        cycle.timings[i].planned_wake_ns - cycle.timings[i - 1].planned_wake_ns;
    EXPECT_GE(gap, 2 * OverrunningCycle::kPeriod) << i;
    EXPECT_EQ((cycle.timings[i].planned_wake_ns - origin) % OverrunningCycle::kPeriod, 0) << i;
  }
  // 0.1 s = 50 slots, each a cycle or skipped.
  EXPECT_NEAR(static_cast<double>(s.cycles + s.skipped_periods), 50.0, 2.0);
}

// One long stall (SIGSTOP, a page fault storm, an SMI) is one late cycle but many missed
// periods: cycle 5 takes 30 periods. The missed periods count towards the consecutive-overrun
// limit, so the next cycle reports the limit (the supervisor then latches `overruns`).
struct StallingCycle {
  static constexpr std::int64_t kPeriod = 1'000'000;
  void operator()(const CycleTiming& t) noexcept {
    if (t.cycle < timings.size()) timings[t.cycle] = t;
    if (t.cycle == 5) std::this_thread::sleep_for(std::chrono::nanoseconds(30 * kPeriod));
  }
  std::array<CycleTiming, 64> timings{};
};

TEST(RuntimeLoop, OneLongStallReachesTheOverrunLimit) {
  CycleStatistics stats(StallingCycle::kPeriod);
  RtLoopOptions options;
  options.period_ns = StallingCycle::kPeriod;
  options.duration_s = 0.08;
  options.max_consecutive_overruns = 10;
  options.runtime = small_runtime();
  StallingCycle cycle;
  RtLoop loop(options, stats);
  (void)loop.start(cycle);
  loop.wait();
  const StatisticsSnapshot s = stats.snapshot();
  EXPECT_GE(s.skipped_periods, 29U);
  EXPECT_GE(s.overrun_limit_events, 1U);
  EXPECT_TRUE(cycle.timings[6].overrun_limit_reached);
  EXPECT_GE(cycle.timings[6].consecutive_overruns, 10U);
}

// A stall across the end of a timed run: cycle 30 of a 40-period run takes 30 periods. The
// slots after the run's end were never planned, so they are not skipped periods: cycles +
// skipped_periods stays the run's 40 slots. (CI: a 99 ms stall at the end of the 2 s run
// above counted 2013 slots.)
struct StallAtTheEndCycle {
  void operator()(const CycleTiming& t) noexcept {
    if (t.cycle == 30) std::this_thread::sleep_for(std::chrono::nanoseconds(30 * 1'000'000));
  }
};

TEST(RuntimeLoop, AStallAcrossTheEndSkipsOnlyTheRunsOwnSlots) {
  CycleStatistics stats(1'000'000);
  RtLoopOptions options;
  options.period_ns = 1'000'000;
  options.duration_s = 0.04;
  options.max_consecutive_overruns = 1000;
  options.runtime = small_runtime();
  StallAtTheEndCycle cycle;
  RtLoop loop(options, stats);
  (void)loop.start(cycle);
  loop.wait();
  const StatisticsSnapshot s = stats.snapshot();
  EXPECT_LE(s.cycles, 31U);  // the stall ended the run
  EXPECT_LE(s.cycles + s.skipped_periods, 40U);
  EXPECT_GE(s.cycles + s.skipped_periods, 38U);
}

TEST(RuntimeLoop, StopRequestEndsAnUnlimitedLoop) {
  CycleStatistics stats(1'000'000);
  RtLoopOptions options;
  options.runtime = small_runtime();
  CountingCycle cycle(0);
  RtLoop loop(options, stats);
  (void)loop.start(cycle);
  EXPECT_TRUE(loop.running());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  loop.request_stop();
  loop.wait();
  EXPECT_FALSE(loop.running());
  const auto calls = cycle.calls.load();
  EXPECT_GT(calls, 0U);
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(cycle.calls.load(), calls);
}

TEST(RuntimeLoop, RejectsBadOptions) {
  CycleStatistics stats(1'000'000);
  RtLoopOptions options;
  options.period_ns = 0;
  EXPECT_THROW(RtLoop(options, stats), std::invalid_argument);
  options.period_ns = 1'000'000;
  options.duration_s = -1.0;
  EXPECT_THROW(RtLoop(options, stats), std::invalid_argument);
  options.duration_s = 1.0;
  options.period_ns = 2'000'000;  // the statistics were made for 1 ms
  EXPECT_THROW(RtLoop(options, stats), std::invalid_argument);
}

}  // namespace
}  // namespace teleassist::rt_core
