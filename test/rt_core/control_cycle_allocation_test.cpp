// The WHOLE ControlCycle::step() is allocation-free [DESIGN §4]: thousands of cycles through
// every assistance law, blends, the correction, grasp/field, threshold updates (valid and
// rejected), stale/invalid labels and every safe-stop trigger with its ramp, hold and recovery,
// with the malloc counter armed (every build) and Eigen's heap guard off. The guard is an
// eigen_assert inside the library's translation units (rt_core is compiled with
// EIGEN_RUNTIME_NO_MALLOC, rt_core/CMakeLists.txt), so it aborts only in builds without NDEBUG:
// run this test in the debug or asan preset too (docs/cycle.md).
#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "alloc_counter.hpp"
#include "control_cycle_test_support.hpp"
#include "teleassist/rt_core/control_cycle.hpp"

namespace teleassist::rt_core {
namespace {

using classifier::Task;
using test_support::TrivialPlant;

struct EigenNoMalloc {
  EigenNoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~EigenNoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
  EigenNoMalloc(const EigenNoMalloc&) = delete;
  EigenNoMalloc& operator=(const EigenNoMalloc&) = delete;
  EigenNoMalloc(EigenNoMalloc&&) = delete;
  EigenNoMalloc& operator=(EigenNoMalloc&&) = delete;
};

// What the script saw, so the test proves the paths were really taken.
struct Coverage {
  std::array<bool, config::kAssistanceLawCount> laws{};
  bool corrected = false;
  bool field = false;
  bool events = false;
  bool applied = false;
  bool rejected = false;
  bool stale_label_running = false;
  std::uint32_t causes = 0;
  int stopped = 0;
  int recovered = 0;
};

// Sets one of ten faults (index 0..9) on or off.
void fault(TrivialPlant& p, int which, bool on) {
  switch (which) {
    case 0:
      p.nan_master_joint = on;
      break;
    case 1:
      p.jr3_silent[kMasterDevice] = on;
      break;
    case 2:
      p.drives_silent[kSlaveDevice] = on;
      break;
    case 3:
      p.in.devices[kSlaveDevice].drives[0].fault = on;
      break;
    case 4:
      p.in.devices[kMasterDevice].drives[0].emcy_active = on;
      break;
    case 5:
      p.in.devices[kMasterDevice].drives[0].heartbeat_lost = on;
      break;
    case 6:
      p.in.bus_off[0] = on;
      break;
    case 7:
      p.in.operator_input.estop_active = on;
      break;
    case 8:
      p.in.operator_input.deadman_held = !on;
      break;
    default:
      p.in.overrun_limit_reached = on;
      break;
  }
}

// One scripted cycle k of a 1000-cycle block b.
void script(TrivialPlant& p, ControlCycle& cycle, int block, int k, Coverage& cov) {
  const int phase = block % 8;
  // The operator pursues a slow circle (5 cm) with a vertical wave around the start pose, so
  // every law's motion stays bounded over the whole script.
  const double t = 0.001 * (1000.0 * block + k);
  p.human_force = p.operator_force(t);
  p.in.thresholds.pending = false;
  p.in.label.status = LabelStatus::fresh;
  p.in.operator_input.grasp = phase != 0;
  switch (phase) {
    case 0:
      p.in.label = {Task::idle, Task::idle, LabelStatus::fresh};
      break;
    case 1:
      p.in.label = {Task::transportation, Task::positioning, LabelStatus::fresh};
      break;
    case 2:  // CT with a disagreement: 21 N up (correction to CP)
      p.in.label = {Task::transportation, Task::positioning, LabelStatus::fresh};
      if (k >= 300 && k < 700) p.human_force.z() = 21.0;
      break;
    case 3:
      p.in.label = {Task::positioning, Task::transportation, LabelStatus::fresh};
      break;
    case 4:
      p.in.label = {Task::carrying, Task::transportation, LabelStatus::fresh};
      break;
    case 5:  // stale, then invalid labels
      p.in.label = {Task::carrying, Task::transportation,
                    k < 500 ? LabelStatus::stale : LabelStatus::invalid};
      break;
    case 6: {  // threshold updates: valid at 100, rejected at 600
      p.in.label = {Task::positioning, Task::carrying, LabelStatus::fresh};
      if (k == 100 || k == 600) {
        ThresholdUpdateInput& u = p.in.thresholds;
        u.pending = true;
        u.signals = 4;
        u.thresholds = 3;
        const double s = 1.0 + 0.1 * block;
        u.values[0] = {1.0 * s, 4.0 * s, 8.0 * s};
        u.values[1] = {0.5, 1.0, 2.0};
        u.values[2] = {0.02, 0.05, 0.1};
        u.values[3] = {0.01, 0.03, 0.06};
        if (k == 600) u.values[2] = {0.1, 0.05, 0.02};
      }
      break;
    }
    default: {  // a fault: on at 200, off at 400, recovery requested at 450 and 700
      p.in.label = {Task::transportation, Task::positioning, LabelStatus::fresh};
      const int which = (block / 8) % 10;
      if (k == 200) fault(p, which, true);
      if (k == 201 && (which == 0 || which == 9)) fault(p, which, false);  // one-shot causes
      if (k == 400) fault(p, which, false);
      if (k == 450 || k == 700) cycle.request_recovery();
      break;
    }
  }
  const CycleOutputs& o = p.cycle(cycle);
  cov.laws[static_cast<std::size_t>(o.assistance)] = true;
  cov.corrected = cov.corrected || o.corrected_task != o.raw_task;
  cov.field = cov.field || o.field_registered;
  cov.events = cov.events || o.event_count > 0;
  cov.applied = cov.applied || o.thresholds_applied;
  cov.rejected = cov.rejected || o.thresholds_rejected;
  cov.stale_label_running =
      cov.stale_label_running ||
      (o.telemetry.label_status != LabelStatus::fresh && o.safety_state == SafetyState::running);
  cov.causes |= o.safety_causes;
  if (o.safety_state == SafetyState::stopped && k == 399) ++cov.stopped;
  if (o.resynchronised) ++cov.recovered;
}

Coverage run_script(const config::Configuration& c, int blocks, std::size_t& allocations) {
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.start_reference = plant.position(kMasterDevice);
  plant.run(cycle, 10);  // first cycle initialises (no allocation either, but outside the count)
  Coverage cov;
  {
    EigenNoMalloc guard;
    test::AllocationCounter counter;
    for (int b = 0; b < blocks; ++b) {
      for (int k = 0; k < 1000; ++k) script(plant, cycle, b, k, cov);
    }
    allocations = counter.count();
  }
  return cov;
}

TEST(ControlCycleAllocation, EveryPathOfStepAllocatesNothing) {
  std::size_t allocations = 1;
  // 80 blocks: every fault (10) in the fault phase, every law, 80 000 cycles.
  const Coverage cov = run_script(test_support::hard_drive_config(), 80, allocations);
  EXPECT_EQ(allocations, 0U);
  for (std::size_t law = 0; law < 4; ++law) EXPECT_TRUE(cov.laws[law]) << "law " << law;
  EXPECT_TRUE(cov.corrected);
  EXPECT_TRUE(cov.field);
  EXPECT_TRUE(cov.events);
  EXPECT_TRUE(cov.applied);
  EXPECT_TRUE(cov.rejected);
  EXPECT_TRUE(cov.stale_label_running);
  for (SafetyCause cause :
       {SafetyCause::non_finite, SafetyCause::stale_sensor, SafetyCause::stale_drive,
        SafetyCause::drive_fault, SafetyCause::drive_emcy, SafetyCause::heartbeat_loss,
        SafetyCause::bus_off, SafetyCause::estop, SafetyCause::deadman, SafetyCause::overruns}) {
    EXPECT_NE(cov.causes & mask(cause), 0U) << to_string(cause);
  }
  EXPECT_EQ(cov.stopped, 10) << describe_causes(cov.causes);
  EXPECT_GE(cov.recovered, 10);
}

TEST(ControlCycleAllocation, OneDofConfigurationAllocatesNothing) {
  std::size_t allocations = 1;
  const Coverage cov =
      run_script(test_support::load_config("sliding_object_1dof.yaml"), 80, allocations);
  EXPECT_EQ(allocations, 0U);
  EXPECT_TRUE(cov.laws[static_cast<std::size_t>(config::AssistanceLaw::static_friction)]);
  EXPECT_EQ(cov.stopped, 10) << describe_causes(cov.causes);
  EXPECT_GE(cov.recovered, 10);
}

}  // namespace
}  // namespace teleassist::rt_core
