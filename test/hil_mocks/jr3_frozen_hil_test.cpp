// Issue 16 item 1 in the HIL: `--inject jr3-frozen@5` (the JR3 keeps streaming its last pair
// with the same frame counter, as the firmware does when the sensor cable or power is lost)
// stops the robot through the stale-sensor path of the safety supervisor:
//  - lock-step (deterministic, one process): the safe stop latches with cause stale_sensor
//    within stale_sensor_cycles cycles of the injection;
//  - the real processes: RtProcess.AnInjectedJr3FreezeEndsInAStaleSensorStop
//    (rt_process_test.cpp).
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "teleassist/config/loader.hpp"
#include "teleassist/hil_mocks/hil_fault.hpp"
#include "teleassist/hil_mocks/lockstep.hpp"
#include "teleassist/rt_core/controller.hpp"
#include "teleassist/rt_core/safety_supervisor.hpp"

namespace teleassist::hil_mocks {
namespace {

TEST(Jr3FrozenHil, LockstepStopsWithinStaleSensorCyclesOfTheInjection) {
  const config::Configuration config = config::load_configuration(
      std::string(TELEASSIST_SOURCE_DIR) + "/config/sliding_object_1dof.yaml");
  const int stale_sensor_cycles = config.safety.stale_sensor_cycles;
  LockstepOptions o;
  o.max_duration_s = 8.0;
  LockstepTrial trial(config, o);
  std::string expected;
  const auto fault = parse_hil_fault("jr3-frozen@5", expected);
  ASSERT_TRUE(fault) << expected;
  while (trial.simulated_s() < fault->at_s) ASSERT_TRUE(trial.tick());
  ASSERT_TRUE(trial.controller().started());
  ASSERT_EQ(trial.counters().safe_stops, 0U) << "stopped before the injection";
  EXPECT_EQ(apply_hil_fault(trial.host(), *fault), trial.host().jr3_count());
  int cycles = 0;
  while (trial.counters().safe_stops == 0 && cycles < 2000) {
    ASSERT_TRUE(trial.tick());
    ++cycles;
  }
  RecordProperty("cycles_from_freeze_to_stop", cycles);
  EXPECT_EQ(trial.counters().safe_stops, 1U) << "a frozen JR3 never stopped the robot";
  EXPECT_NE(
      trial.counters().first_cause & static_cast<std::uint32_t>(rt_core::SafetyCause::stale_sensor),
      0U)
      << "cause " << trial.counters().first_cause;
  // The pair of the injection tick is the first repeated one: from that tick on no cycle has a
  // fresh pair, and the supervisor latches when the count reaches stale_sensor_cycles. The
  // controller's count at a tick is the cycles completed without a fresh pair (0 at the first
  // such tick), hence the one tick on top.
  EXPECT_LE(cycles, stale_sensor_cycles + 1);
}

}  // namespace
}  // namespace teleassist::hil_mocks
