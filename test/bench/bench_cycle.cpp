// ControlCycle::step() compute time [DESIGN §4, §11]: the whole cycle (FK, Jacobians, gravity
// compensation, features, agreement, correction, blending, admittance, supervisor, IK) for the
// two 7-DOF Pandas of config/hard_drive.yaml and for config/sliding_object_1dof.yaml, driven by
// the trivial plant of the tests with an operator pursuing a moving reference and the label
// switching CT → CA → CP → idle every 2 s (so blends and the field run). Only step() is timed
// (CLOCK_MONOTONIC around the call), pinned to one CPU; p50/p99/max are reported, not asserted.
// Usage: bench_cycle [--cycles N] [--cpu K]
#include <fmt/format.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "control_cycle_test_support.hpp"
#include "teleassist/rt_core/allocation_hook.hpp"
#include "teleassist/rt_core/control_cycle.hpp"

namespace {

using namespace teleassist::rt_core;  // NOLINT(google-build-using-namespace): a small program
using teleassist::classifier::Task;

std::int64_t now_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Result {
  double p50_us = 0.0;
  double p99_us = 0.0;
  double p999_us = 0.0;
  double max_us = 0.0;
  double mean_us = 0.0;
  std::uint64_t allocations = 0;
  std::uint64_t stopped_cycles = 0;
};

Result run(const teleassist::config::Configuration& c, int cycles) {
  ControlCycle cycle(c);
  test_support::TrivialPlant plant(c);
  plant.start_reference = plant.position(kMasterDevice);
  plant.in.operator_input.grasp = true;
  std::vector<std::int64_t> samples(static_cast<std::size_t>(cycles));
  constexpr Task kLabels[] = {Task::transportation, Task::carrying, Task::positioning, Task::idle};
  Result r;
  const std::uint64_t allocations_before = thread_allocation_count();
  for (int k = 0; k < cycles; ++k) {
    const double t = 1e-3 * k;
    plant.human_force = plant.operator_force(t);
    const Task label = kLabels[(k / 2000) % 4];
    plant.in.label = {label, Task::positioning, LabelStatus::fresh};
    plant.fill();
    const std::int64_t start = now_ns();
    cycle.step(plant.in, plant.out);
    samples[static_cast<std::size_t>(k)] = now_ns() - start;
    plant.apply(plant.out);
    if (plant.out.safety_state != SafetyState::running) ++r.stopped_cycles;
  }
  r.allocations = thread_allocation_count() - allocations_before;
  std::vector<std::int64_t> sorted = samples;
  std::sort(sorted.begin(), sorted.end());
  const auto at = [&](double q) {
    const auto i = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1));
    return 1e-3 * static_cast<double>(sorted[i]);
  };
  r.p50_us = at(0.5);
  r.p99_us = at(0.99);
  r.p999_us = at(0.999);
  r.max_us = 1e-3 * static_cast<double>(sorted.back());
  double sum = 0.0;
  for (std::int64_t s : sorted) sum += static_cast<double>(s);
  r.mean_us = 1e-3 * sum / static_cast<double>(sorted.size());
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  int cycles = 100'000;
  int cpu = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--cycles" && i + 1 < argc) {
      cycles = std::atoi(argv[++i]);
    } else if (arg == "--cpu" && i + 1 < argc) {
      cpu = std::atoi(argv[++i]);
    } else {
      fmt::print(stderr, "usage: bench_cycle [--cycles N] [--cpu K]\n");
      return arg == "--help" ? 0 : 2;
    }
  }
  if (cycles < 100) {
    fmt::print(stderr, "bench_cycle: --cycles must be at least 100\n");
    return 2;
  }
  if (cpu < 0) {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (::sched_getaffinity(0, sizeof(allowed), &allowed) == 0) {
      for (int k = 0; k < CPU_SETSIZE; ++k) {
        if (CPU_ISSET(static_cast<std::size_t>(k), &allowed)) cpu = k;  // the last allowed CPU
      }
    }
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  const bool pinned = ::sched_setaffinity(0, sizeof(set), &set) == 0;
  fmt::print("bench_cycle: {} cycles per configuration, {}\n", cycles,
             pinned ? fmt::format("pinned to CPU {}", cpu) : std::string("not pinned"));
  fmt::print("{:<28} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7} {:>8}\n", "configuration", "p50_us",
             "p99_us", "p999_us", "max_us", "mean_us", "allocs", "stopped");
  const struct {
    const char* name;
    teleassist::config::Configuration config;
  } setups[] = {{"hard_drive (2 x 7-DOF)", test_support::hard_drive_config()},
                {"sliding_object_1dof", test_support::load_config("sliding_object_1dof.yaml")}};
  for (const auto& s : setups) {
    (void)run(s.config, std::min(cycles, 5000));  // warm-up (caches, page faults)
    const Result r = run(s.config, cycles);
    fmt::print("{:<28} {:>9.2f} {:>9.2f} {:>9.2f} {:>9.2f} {:>9.2f} {:>7} {:>8}\n", s.name,
               r.p50_us, r.p99_us, r.p999_us, r.max_us, r.mean_us, r.allocations, r.stopped_cycles);
  }
  return 0;
}
