// Every safety supervisor trigger routed through ControlCycle::step() [DESIGN §4]: latched safe
// stop with the velocity ramp and hold, quick stop, recovery only through request_recovery()
// after the cause is gone, and no jump at the joint targets on recovery (docs/cycle.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "control_cycle_test_support.hpp"
#include "teleassist/rt_core/control_cycle.hpp"

namespace teleassist::rt_core {
namespace {

using test_support::TrivialPlant;
using test_support::vec;

struct Trigger {
  const char* name;
  SafetyCause cause;
  bool one_shot;  // the cause is gone by itself after the injection cycle
  void (*set)(TrivialPlant&, bool on);
};

const Trigger kTriggers[] = {
    {"non_finite", SafetyCause::non_finite, true,
     [](TrivialPlant& p, bool on) { p.nan_master_joint = on; }},
    {"stale_sensor", SafetyCause::stale_sensor, false,
     [](TrivialPlant& p, bool on) { p.jr3_silent[kSlaveDevice] = on; }},
    {"stale_drive", SafetyCause::stale_drive, false,
     [](TrivialPlant& p, bool on) { p.drives_silent[kMasterDevice] = on; }},
    {"drive_fault", SafetyCause::drive_fault, false,
     [](TrivialPlant& p, bool on) { p.in.devices[kSlaveDevice].drives[2].fault = on; }},
    {"drive_emcy", SafetyCause::drive_emcy, false,
     [](TrivialPlant& p, bool on) { p.in.devices[kMasterDevice].drives[5].emcy_active = on; }},
    {"heartbeat_loss", SafetyCause::heartbeat_loss, false,
     [](TrivialPlant& p, bool on) { p.in.devices[kSlaveDevice].drives[0].heartbeat_lost = on; }},
    {"bus_off", SafetyCause::bus_off, false,
     [](TrivialPlant& p, bool on) { p.in.bus_off[5] = on; }},
    {"estop", SafetyCause::estop, false,
     [](TrivialPlant& p, bool on) { p.in.operator_input.estop_active = on; }},
    {"deadman", SafetyCause::deadman, false,
     [](TrivialPlant& p, bool on) { p.in.operator_input.deadman_held = !on; }},
    {"overruns", SafetyCause::overruns, true,
     [](TrivialPlant& p, bool on) { p.in.overrun_limit_reached = on; }},
};

class ControlCycleSafety : public ::testing::TestWithParam<Trigger> {};

TEST_P(ControlCycleSafety, StopsRampsHoldsAndRecoversWithoutAJump) {
  const Trigger& t = GetParam();
  const auto c = test_support::hard_drive_config();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.human_force = {6.0, 0.0, 0.0};
  plant.run(cycle, 800);
  ASSERT_EQ(plant.out.safety_state, SafetyState::running);
  const double moving = vec(plant.out.devices[kMasterDevice].desired_velocity_m_per_s).norm();
  ASSERT_GT(moving, 0.08);

  // Inject; the stale-data causes need their cycle count first.
  t.set(plant, true);
  int cycles = 0;
  while (plant.out.safety_state == SafetyState::running && cycles < 30) {
    (void)plant.cycle(cycle);
    ++cycles;
    if (t.one_shot) t.set(plant, false);
  }
  ASSERT_NE(plant.out.safety_state, SafetyState::running) << t.name;
  EXPECT_EQ(plant.out.first_cause, t.cause) << t.name;
  EXPECT_TRUE(plant.out.hold);

  // Stopping: the forces are ignored (a large push now changes nothing), the commanded velocity
  // ramps down in the latch direction and the drives stay enabled.
  plant.human_force = {0.0, 80.0, 0.0};
  double previous = moving;
  int ramp = 0;
  while (plant.out.safety_state == SafetyState::stopping && ramp < 100) {
    const Eigen::Vector3d v = vec(plant.out.devices[kMasterDevice].desired_velocity_m_per_s);
    EXPECT_LE(v.norm(), previous + 1e-12);
    EXPECT_LT(std::abs(v.y()), 1e-12);
    EXPECT_EQ(plant.out.drive_command, DriveCommand::enable);
    previous = v.norm();
    (void)plant.cycle(cycle);
    ++ramp;
  }
  ASSERT_EQ(plant.out.safety_state, SafetyState::stopped) << t.name;
  // 5 m/s² from ≤ 0.09 m/s: at most 18 cycles at 1 kHz (0 when there was nothing to ramp from).
  EXPECT_LE(ramp, 19);

  // Stopped: held targets, quick stop (fault reset only after a recovery request).
  const CycleOutputs held = plant.out;
  plant.run(cycle, 50);
  EXPECT_EQ(plant.out.drive_command, DriveCommand::quick_stop);
  for (std::size_t d = 0; d < kCycleDevices; ++d) {
    for (std::size_t j = 0; j < 7; ++j) {
      EXPECT_EQ(plant.out.devices[d].joint_targets[j], held.devices[d].joint_targets[j]);
    }
  }

  // Recovery while the cause is present: not accepted.
  if (!t.one_shot) {
    cycle.request_recovery();
    plant.run(cycle, 3);
    EXPECT_NE(plant.out.recovery, RecoveryResult::accepted) << t.name;
    EXPECT_EQ(plant.out.safety_state, SafetyState::stopped) << t.name;
    plant.run(cycle, 600);  // a pending fault reset times out (0.5 s)
    EXPECT_EQ(plant.out.safety_state, SafetyState::stopped) << t.name;
    t.set(plant, false);
  }
  plant.human_force.setZero();
  plant.run(cycle, 5);
  EXPECT_EQ(plant.out.safety_state, SafetyState::stopped) << "no recovery without a request";

  // Cause gone + request: accepted, targets = measured joints (no jump), running again.
  cycle.request_recovery();
  const JointVector q_master = plant.q(kMasterDevice);
  const JointVector q_slave = plant.q(kSlaveDevice);
  (void)plant.cycle(cycle);
  ASSERT_EQ(plant.out.recovery, RecoveryResult::accepted) << t.name;
  EXPECT_TRUE(plant.out.resynchronised);
  EXPECT_EQ(plant.out.safety_state, SafetyState::running);
  EXPECT_EQ(plant.out.drive_command, DriveCommand::enable);
  for (std::size_t j = 0; j < 7; ++j) {
    EXPECT_EQ(plant.out.devices[kMasterDevice].joint_targets[j],
              q_master[static_cast<Eigen::Index>(j)]);
    EXPECT_EQ(plant.out.devices[kSlaveDevice].joint_targets[j],
              q_slave[static_cast<Eigen::Index>(j)]);
  }
  EXPECT_EQ(plant.out.assistance, config::AssistanceLaw::none);
  // And it moves on from there smoothly under a new force.
  plant.human_force = {0.0, 4.0, 0.0};
  double largest_step = 0.0;
  for (int k = 0; k < 300; ++k) {
    const JointVector before = plant.q(kMasterDevice);
    (void)plant.cycle(cycle);
    largest_step = std::max(largest_step, (plant.q(kMasterDevice) - before).cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(plant.out.safety_state, SafetyState::running);
  EXPECT_LT(largest_step, 1e-3);  // ≤ 0.06 m/s of Cartesian motion per ms
  EXPECT_GT(vec(plant.out.telemetry.master_velocity_m_per_s).y(), 0.03);
}

INSTANTIATE_TEST_SUITE_P(Triggers, ControlCycleSafety, ::testing::ValuesIn(kTriggers),
                         [](const ::testing::TestParamInfo<Trigger>& p) { return p.param.name; });

// Command shaping (docs/control.md) keeps a hard push below the supervisor's velocity limit (the
// same push through an unshaped admittance passes 1 m/s: AdmittanceBilateral.Shaping…), and a
// real fault, a drive reporting a runaway velocity, still stops the robot with the shaping on.
TEST(ControlCycleSafetyDirect, ShapingKeepsAHardPushRunningButDoesNotMaskARunawayDrive) {
  const config::Configuration shaped = test_support::hard_drive_config();
  {
    TrivialPlant plant(shaped);
    ControlCycle cycle(shaped);
    plant.run(cycle, 5);
    plant.human_force = {0.0, 140.0, 0.0};  // below max_human_force_n (150 N)
    double fastest = 0.0;
    for (int k = 0; k < 500; ++k) {
      (void)plant.cycle(cycle);
      ASSERT_EQ(plant.out.safety_state, SafetyState::running) << "cycle " << k;
      for (std::size_t d = 0; d < 2; ++d) {
        fastest = std::max(fastest, vec(plant.out.devices[d].desired_velocity_m_per_s).norm());
      }
    }
    // The recommended limit: 30 % of safety.max_velocity_m_per_s (docs/control.md "Impact speed").
    EXPECT_LE(fastest, 0.3 * shaped.safety.max_velocity_m_per_s + 1e-9);
    EXPECT_GT(fastest, 0.25 * shaped.safety.max_velocity_m_per_s);
  }

  // A runaway slave drive (its TPDO reports 5 rad/s on joint 1): the measured velocity trips the
  // supervisor although every command is shaped.
  TrivialPlant plant(shaped);
  ControlCycle cycle(shaped);
  plant.run(cycle, 5);
  plant.fill();
  plant.in.devices[kSlaveDevice].drives[0].velocity = 5.0;
  cycle.step(plant.in, plant.out);
  EXPECT_NE(plant.out.safety_state, SafetyState::running);
  EXPECT_EQ(plant.out.first_cause, SafetyCause::velocity);
}

// The break-away hold (docs/control.md "Break-away") shapes the command only: while it holds
// the speed along a released contact, a contact force above the supervisor's limit (the next
// face hit hard) and a runaway drive still stop the robot with their own causes.
TEST(ControlCycleSafetyDirect, TheBreakAwayHoldDoesNotMaskAHardContactOrARunawayDrive) {
  const config::Configuration c = test_support::hard_drive_config();
  enum class Fault { contact, runaway };
  for (const Fault fault : {Fault::contact, Fault::runaway}) {
    TrivialPlant plant(c);
    ControlCycle cycle(c);
    plant.human_force = {50.0, 0.0, 0.0};
    plant.environment_force_on_tool = {-50.0, 0.0, 0.0};
    plant.run(cycle, 1000);
    plant.environment_force_on_tool.setZero();  // the edge gives way
    plant.run(cycle, 20);
    ASSERT_EQ(plant.out.safety_state, SafetyState::running);
    ASSERT_TRUE(cycle.admittance().break_away().holding());
    if (fault == Fault::contact) {
      plant.environment_force_on_tool = {-1.2 * c.safety.max_environment_force_n, 0.0, 0.0};
      (void)plant.cycle(cycle);
    } else {
      plant.fill();
      plant.in.devices[kSlaveDevice].drives[0].velocity = 5.0;
      cycle.step(plant.in, plant.out);
    }
    EXPECT_NE(plant.out.safety_state, SafetyState::running);
    EXPECT_EQ(plant.out.first_cause,
              fault == Fault::contact ? SafetyCause::environment_force : SafetyCause::velocity);
  }
}

// Non-finite IK output is caught by check_joint_targets: stop at once, targets not sent.
TEST(ControlCycleSafetyDirect, NonFiniteForceStopsWithoutSendingNewTargets) {
  const auto c = test_support::hard_drive_config();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.run(cycle, 10);
  plant.human_force = {std::nan(""), 0.0, 0.0};
  (void)plant.cycle(cycle);
  EXPECT_NE(plant.out.safety_state, SafetyState::running);
  EXPECT_EQ(plant.out.first_cause, SafetyCause::non_finite);
  EXPECT_TRUE(std::isfinite(plant.out.telemetry.human_force_n[0]));  // the last good f_h is kept
}

// hard_drive.yaml has 14 buses (one per joint, JR3s on the last joint's bus); the supervisor
// used to take only 8, so a bus-off on buses 8..13 went unseen.
TEST(ControlCycleSafetyDirect, EveryConfiguredBusIsSupervised) {
  const auto c = test_support::hard_drive_config();
  ASSERT_EQ(c.can.buses.size(), 14U);
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.run(cycle, 10);
  plant.in.bus_off[13] = true;
  (void)plant.cycle(cycle);
  EXPECT_EQ(plant.out.first_cause, SafetyCause::bus_off);
  EXPECT_EQ(cycle.supervisor().stop_record().first_cause_index, 13U);
}

// Issue 14's soak: teleassist-hil (the simulated drives) was descheduled for 45 ms while
// teleassist-rt, with the soak's relaxed stale_drive_cycles, kept integrating the admittance;
// the target ran 10 mm ahead of the frozen drive, which then caught up at 0.85 m/s and tripped
// `velocity`. Likewise a silent JR3 let the admittance integrate the last force out of the
// workspace. On stale feedback the admittance holds: the targets do not move until every drive
// and sensor reports again (or the staleness limit stops the robot).
TEST(ControlCycleSafetyDirect, TheTargetsHoldWhileAMeasurementIsStale) {
  auto c = test_support::load_config("sliding_object_1dof.yaml");
  c.safety.stale_drive_cycles = 500;
  c.safety.stale_sensor_cycles = 500;
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.human_force = {8.0, 0.0, 0.0};
  plant.run(cycle, 300);
  ASSERT_EQ(plant.out.safety_state, SafetyState::running);
  const auto target = [&] { return plant.out.devices[kMasterDevice].joint_targets[0]; };
  ASSERT_GT(std::abs(vec(plant.out.devices[kMasterDevice].desired_velocity_m_per_s).x()), 0.01);
  for (const bool drive : {true, false}) {
    const double held = target();
    for (int k = 0; k < 45; ++k) {
      (drive ? plant.drives_silent : plant.jr3_silent)[kMasterDevice] = true;
      (void)plant.cycle(cycle);
      ASSERT_EQ(plant.out.safety_state, SafetyState::running) << k;
      EXPECT_EQ(target(), held) << (drive ? "drive" : "JR3") << " silent, cycle " << k;
      EXPECT_EQ(vec(plant.out.devices[kMasterDevice].desired_velocity_m_per_s).norm(), 0.0);
    }
    plant.drives_silent[kMasterDevice] = false;
    plant.jr3_silent[kMasterDevice] = false;
    plant.run(cycle, 20);
    EXPECT_EQ(plant.out.safety_state, SafetyState::running);
    EXPECT_NE(target(), held) << "moving again once fresh";
  }
}

TEST(ControlCycleSafetyDirect, OneDofEstopStopsAndRecovers) {
  const auto c = test_support::load_config("sliding_object_1dof.yaml");
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.human_force = {2.0, 0.0, 0.0};
  plant.run(cycle, 100);
  plant.in.operator_input.estop_active = true;
  plant.run(cycle, 200);
  EXPECT_EQ(plant.out.safety_state, SafetyState::stopped);
  EXPECT_EQ(plant.out.first_cause, SafetyCause::estop);
  plant.in.operator_input.estop_active = false;
  cycle.request_recovery();
  const double q = plant.q(kMasterDevice)[0];
  (void)plant.cycle(cycle);
  EXPECT_EQ(plant.out.recovery, RecoveryResult::accepted);
  EXPECT_EQ(plant.out.devices[kMasterDevice].joint_targets[0], q);
}

}  // namespace
}  // namespace teleassist::rt_core
