// ControlCycle inside the RT loop [DESIGN §1, §4]: ~3 s at 1 kHz with the trivial plant, policy
// warn (no privileges needed), statistics written as JSON and read back. Asserts the cycle count
// loosely and zero allocations after start; never the latency (the machine is shared and noisy:
// speed is bench_cycle's job).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "control_cycle_test_support.hpp"
#include "teleassist/rt_core/allocation_hook.hpp"
#include "teleassist/rt_core/control_cycle.hpp"
#include "teleassist/rt_core/cycle_statistics.hpp"
#include "teleassist/rt_core/rt_runtime.hpp"

namespace teleassist::rt_core {
namespace {

using test_support::TrivialPlant;

// The RT loop's callable: plant → step() → plant, with the loop's overrun flag as an input.
struct PlantCycle {
  PlantCycle(const config::Configuration& c) : cycle(c), plant(c) {
    plant.start_reference = plant.position(kMasterDevice);
    plant.in.operator_input.grasp = true;
  }
  void operator()(const CycleTiming& t) noexcept {
    const double time_s = 1e-3 * static_cast<double>(t.cycle);
    plant.human_force = plant.operator_force(time_s);
    plant.in.label = {
        t.cycle / 500 % 2 == 0 ? classifier::Task::transportation : classifier::Task::carrying,
        classifier::Task::positioning, LabelStatus::fresh};
    plant.in.overrun_limit_reached = t.overrun_limit_reached;
    const CycleOutputs& o = plant.cycle(cycle);
    if (o.safety_state != SafetyState::running) stopped.store(true, std::memory_order_relaxed);
    steps.fetch_add(1, std::memory_order_relaxed);
  }
  ControlCycle cycle;
  TrivialPlant plant;
  std::atomic<std::uint64_t> steps{0};
  std::atomic<bool> stopped{false};
};

TEST(ControlCycleRuntime, RunsThreeSecondsInTheRtLoopWithoutAllocating) {
  ASSERT_TRUE(allocation_counting_available());
  config::RuntimeParameters params;
  params.prefault_stack_kib = 64;
  params.prefault_heap_mib = 4;
  RtProcess process(params, RtPolicy::warn);
  CycleStatistics stats(1'000'000);
  RtLoopOptions options;
  options.period_ns = 1'000'000;
  options.duration_s = 3.0;
  options.runtime = params;
  options.policy = RtPolicy::warn;
  PlantCycle cycle(test_support::hard_drive_config());
  RtLoop loop(options, stats);
  const RtSetupReport report = loop.start(cycle, &process);
  EXPECT_FALSE(report.refused());
  loop.wait();

  const StatisticsSnapshot s = stats.snapshot();
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("control_cycle_runtime_" + std::to_string(::getpid()) + ".json");
  write_statistics_json(s, path);
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  std::filesystem::remove(path);
  std::cout << "RT set-up:\n" << report.describe() << "\nstatistics:\n" << text.str() << "\n";
  EXPECT_NE(text.str().find("\"cycles\""), std::string::npos);

  // Loosely: a loaded machine skips periods, it never runs more than the duration allows.
  EXPECT_GT(s.cycles, 1500U);
  EXPECT_LE(s.cycles, 3100U);
  EXPECT_EQ(cycle.steps.load(), s.cycles);
  ASSERT_TRUE(s.allocations_after_start.has_value());
  EXPECT_EQ(*s.allocations_after_start, 0U);
  if (cycle.stopped.load()) {
    std::cout << "note: safe stop during the run (overruns on this machine): "
              << describe_causes(cycle.cycle.supervisor().stop_record().causes_at_latch) << "\n";
  }
}

}  // namespace
}  // namespace teleassist::rt_core
