// The control cycle as a whole [DESIGN §1, §4] with a trivial plant: admittance behaviour
// (f/D steady state), label-driven assistance with blending, stale/invalid labels, the
// agreement criterion's correction, the grasp-registered field, threshold updates and the 1-DOF
// configuration. Safety paths: control_cycle_safety_test.cpp.
#include "teleassist/rt_core/control_cycle.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "control_cycle_test_support.hpp"

namespace teleassist::rt_core {
namespace {

using classifier::Task;
using config::AssistanceLaw;
using test_support::TrivialPlant;
using test_support::vec;

config::Configuration hard_drive() {
  return test_support::hard_drive_config();
}

TEST(ControlCycle, StartsAtTheMeasuredPoseWithoutAJump) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  const JointVector q0 = plant.q(kMasterDevice);
  const CycleOutputs& o = plant.cycle(cycle);
  EXPECT_TRUE(o.resynchronised);
  EXPECT_TRUE(o.targets_valid);
  EXPECT_EQ(o.safety_state, SafetyState::running);
  EXPECT_EQ(o.drive_command, DriveCommand::enable);
  for (int j = 0; j < 7; ++j) {
    EXPECT_EQ(o.devices[kMasterDevice].joint_targets[static_cast<std::size_t>(j)], q0[j]);
  }
  // No force: nothing moves (within the IK tolerance and the slow posture pull).
  plant.run(cycle, 500);
  EXPECT_LT(
      (plant.position(kMasterDevice) - vec(o.devices[kMasterDevice].desired_position_m)).norm(),
      1e-4);
  EXPECT_EQ(plant.out.safety_causes, 0U);
}

// docs/control.md "Sensor zero": JR3s zeroed with the tool mounted read w − w_load(R0); after
// capture_sensor_bias at the zeroing pose the cycle sees the external force only.
TEST(ControlCycle, CapturedSensorZeroRemovesTheToolLoadOfTheZeroingPose) {
  const auto c = hard_drive();
  std::array<std::array<double, 6>, kCycleDevices> zero{};  // what ZERO_OFFS subtracts
  {
    TrivialPlant at_home(c);
    for (std::size_t d = 0; d < kCycleDevices; ++d) zero[d] = at_home.in.devices[d].wrench;
  }
  // The plant's readings as a zeroed sensor gives them.
  auto fill_zeroed = [&](TrivialPlant& plant) {
    plant.fill();
    for (std::size_t d = 0; d < kCycleDevices; ++d) {
      for (std::size_t k = 0; k < 6; ++k) plant.in.devices[d].wrench[k] -= zero[d][k];
    }
  };
  const Eigen::Vector3d push(5.0, -2.0, 1.0);
  const double weight = c.devices.master.tool_load.mass_kg * 9.81;
  ASSERT_GT(weight, 0.1);
  for (const bool capture : {false, true}) {
    TrivialPlant plant(c);
    ControlCycle cycle(c);
    fill_zeroed(plant);
    ASSERT_TRUE(cycle.reset(plant.in));
    if (capture) {
      EXPECT_EQ(cycle.capture_sensor_bias(plant.in), 2);
    }
    plant.human_force = push;
    fill_zeroed(plant);
    cycle.step(plant.in, plant.out);
    const Eigen::Vector3d seen = vec(plant.out.telemetry.human_force_n);
    if (capture) {
      EXPECT_LT((seen - push).norm(), 1e-6) << seen.transpose();
      // A device without a fresh reading keeps its bias.
      plant.in.devices[kSlaveDevice].wrench_fresh = false;
      EXPECT_EQ(cycle.capture_sensor_bias(plant.in), 1);
    } else {
      // Without the captured zero, the tool load at home appears as a force of its weight.
      EXPECT_NEAR((seen - push).norm(), weight, 0.05 * weight) << seen.transpose();
    }
  }
}

// AGR §3.1 without assistance: M ẍ + D ẋ = f_h, so the steady state is ẋ = f_h / D_n on master and
// slave, measured through the drives (J·q̇ of the followed targets).
TEST(ControlCycle, ConstantHumanForceMovesBothDevicesAtForceOverDamping) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.human_force = {5.0, -3.0, 2.0};
  plant.run(cycle, 1500);  // 8.8 time constants M/D = 0.17 s
  const Eigen::Vector3d expected = plant.human_force / 70.0;
  const CycleOutputs& o = plant.out;
  EXPECT_EQ(o.assistance, AssistanceLaw::none);  // no grasp: idle
  EXPECT_NEAR(vec(o.telemetry.human_force_n).x(), 5.0, 1e-6);
  EXPECT_LT((vec(o.telemetry.master_velocity_m_per_s) - expected).norm(), 0.02 * expected.norm());
  EXPECT_LT((vec(o.telemetry.slave_velocity_m_per_s) - expected).norm(), 0.02 * expected.norm());
  EXPECT_EQ(o.safety_state, SafetyState::running);
}

// f_e is the force the slave applies to the environment, minus what the slave's JR3 reads: an
// environment pushing the tool back with 4 N against a 10 N operator leaves (10 − 4)/D.
TEST(ControlCycle, EnvironmentForceOpposesTheHuman) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.human_force = {10.0, 0.0, 0.0};
  plant.environment_force_on_tool = {-4.0, 0.0, 0.0};
  plant.run(cycle, 1500);
  EXPECT_NEAR(plant.out.telemetry.environment_force_n[0], 4.0, 1e-6);
  EXPECT_NEAR(plant.out.telemetry.master_velocity_m_per_s[0], 6.0 / 70.0, 0.02 * 6.0 / 70.0);
  EXPECT_NEAR(plant.out.signal_sample[1], 4.0, 1e-6);  // |f_e|
}

// Break-away shaping (docs/control.md "Break-away"): the operator presses the slave against an
// edge with 50 N for 2 s (the edge holds it: f_h = f_e, nothing moves); the edge gives way
// within 5 ms while the push is still held. Without the hold the push drives the commanded
// speed along the released force up at the growth limit to the recommended 0.3 m/s within
// 0.1 s, into whatever face comes next. With it, that speed stays at 10 % of
// safety.max_velocity_m_per_s for one reaction time (0.2 s) and then rises smoothly to the
// recommended limit; motion across the released force is not held, and a contact that unloads
// slowly (the operator easing off, a drive lowered along a face) is no break-away.
TEST(ControlCycle, ABreakAwayHoldsTheSpeedAlongTheReleasedContactForAReactionTime) {
  const auto c = hard_drive();
  const double hold_speed = 0.1 * c.safety.max_velocity_m_per_s;
  const double recommended = 0.3 * c.safety.max_velocity_m_per_s;
  const auto commanded = [](const TrivialPlant& p, std::size_t d) {
    return vec(p.out.devices[d].desired_velocity_m_per_s);
  };
  {
    ControlCycle cycle(c);
    TrivialPlant plant(c);
    plant.human_force = {50.0, 0.0, 5.0};
    plant.environment_force_on_tool = {-50.0, 0.0, 0.0};
    plant.run(cycle, 2000);
    ASSERT_LT(std::abs(commanded(plant, kSlaveDevice).x()), 1e-6);
    const double across = commanded(plant, kSlaveDevice).z();
    ASSERT_GT(across, 0.06);  // 5 N / 70 Ns/m
    double fastest_held = 0.0;
    for (int k = 0; k < 200; ++k) {  // the edge gives way over 5 cycles, then one reaction time
      plant.environment_force_on_tool.x() = -50.0 * std::max(0.0, 1.0 - (k + 1) / 5.0);
      (void)plant.cycle(cycle);
      ASSERT_EQ(plant.out.safety_state, SafetyState::running);
      for (std::size_t d = 0; d < kCycleDevices; ++d) {
        fastest_held = std::max(fastest_held, commanded(plant, d).x());
      }
      EXPECT_GT(commanded(plant, kSlaveDevice).z(), 0.9 * across) << "cycle " << k;
    }
    EXPECT_LE(fastest_held, hold_speed + 1e-9);
    // Then the hold is released smoothly: the speed rises without a step and reaches the
    // recommended limit.
    double before = commanded(plant, kSlaveDevice).x();
    for (int k = 0; k < 400; ++k) {
      (void)plant.cycle(cycle);
      const double now = commanded(plant, kSlaveDevice).x();
      EXPECT_GE(now, before - 1e-9) << "cycle " << k;
      EXPECT_LE(now - before, 3.0 * c.scenario.sample_period_s() + 1e-9) << "cycle " << k;
      before = now;
    }
    EXPECT_GT(commanded(plant, kSlaveDevice).norm(), 0.99 * recommended);
  }
  {
    // The same contact unloading over 2 s: nothing is held, the speed follows the push.
    ControlCycle cycle(c);
    TrivialPlant plant(c);
    plant.human_force = {50.0, 0.0, 0.0};
    plant.environment_force_on_tool = {-50.0, 0.0, 0.0};
    plant.run(cycle, 2000);
    for (int k = 0; k < 2000; ++k) {
      plant.environment_force_on_tool.x() = -50.0 * (1.0 - (k + 1) / 2000.0);
      (void)plant.cycle(cycle);
    }
    EXPECT_GT(commanded(plant, kSlaveDevice).x(), 0.99 * recommended);
  }
}

TEST(ControlCycle, ResetRefusesNonFiniteJointsAndAlignsOtherwise) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.fill();
  CycleInputs bad = plant.in;
  bad.devices[kSlaveDevice].drives[6].position = std::nan("");
  EXPECT_FALSE(cycle.reset(bad));
  EXPECT_FALSE(cycle.initialised());
  EXPECT_TRUE(cycle.reset(plant.in));
  EXPECT_TRUE(cycle.initialised());
  EXPECT_LT((cycle.admittance().master().position() - plant.position(kMasterDevice)).norm(), 1e-12);
  // Non-finite joints at start: no targets are released until they are finite.
  ControlCycle fresh(c);
  fresh.step(bad, plant.out);
  EXPECT_FALSE(plant.out.targets_valid);
  EXPECT_EQ(plant.out.drive_command, DriveCommand::quick_stop);
}

// Holds the object with label (first, second) until the blend is over.
void hold_label(TrivialPlant& plant, ControlCycle& cycle, Task first, Task second, int cycles) {
  plant.in.operator_input.grasp = true;
  plant.in.label = {first, second, LabelStatus::fresh};
  plant.run(cycle, cycles);
}

TEST(ControlCycle, LabelSelectsEachAssistanceAfterTheBlend) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.run(cycle, 10);
  const struct {
    Task task;
    AssistanceLaw law;
  } cases[] = {{Task::transportation, AssistanceLaw::transportation},
               {Task::positioning, AssistanceLaw::positioning},
               {Task::carrying, AssistanceLaw::carrying},
               {Task::idle, AssistanceLaw::none}};
  for (const auto& k : cases) {
    hold_label(plant, cycle, k.task, Task::idle, 1);
    EXPECT_EQ(plant.out.assistance, k.law);
    EXPECT_LT(plant.out.blend_weight, 0.5);  // the first cycle of the blend
    plant.run(cycle, 25);                    // blend_time_s = 20 ms
    EXPECT_EQ(plant.out.assistance, k.law);
    EXPECT_DOUBLE_EQ(plant.out.blend_weight, 1.0);
    EXPECT_EQ(plant.out.raw_task, k.task);
    EXPECT_EQ(plant.out.corrected_task, k.task);
  }
}

// Under CT the human force in z is scaled to 10 % and the damping is 70 + 30 Ns/m
// (AGR §2.2): the steady vertical velocity through the whole cycle is 0.1 f / 100.
TEST(ControlCycle, TransportationScalesTheVerticalForceThroughTheWholeCycle) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  hold_label(plant, cycle, Task::transportation, Task::positioning, 30);
  plant.human_force = {4.0, 0.0, 10.0};
  plant.run(cycle, 1500);
  const Eigen::Vector3d v = vec(plant.out.telemetry.master_velocity_m_per_s);
  EXPECT_NEAR(v.z(), 0.1 * 10.0 / 100.0, 0.02 * 0.01);
  EXPECT_NEAR(v.x(), 4.0 / 100.0, 0.02 * 0.04);
  EXPECT_NEAR(vec(plant.out.assistance_force_n).z(), -9.0, 1e-6);
}

// The largest change of the joint-target acceleration (third difference of the targets) across
// a none → CT switch under a constant force: with the 20 ms blend it is a fraction of the
// unblended switch (blend over one period).
double max_target_jerk_over_switch(const config::Configuration& c) {
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.human_force = {3.0, 2.0, 10.0};
  plant.in.operator_input.grasp = true;
  plant.in.label = {Task::idle, Task::idle, LabelStatus::fresh};
  plant.run(cycle, 600);
  std::array<JointVector, 3> history;
  for (auto& h : history) {
    (void)plant.cycle(cycle);
    h = plant.q(kMasterDevice);
  }
  plant.in.label = {Task::transportation, Task::positioning, LabelStatus::fresh};
  double peak = 0.0;
  for (int k = 0; k < 60; ++k) {
    (void)plant.cycle(cycle);
    const JointVector q = plant.q(kMasterDevice);
    const JointVector jerk = q - 3.0 * history[2] + 3.0 * history[1] - history[0];
    peak = std::max(peak, jerk.cwiseAbs().maxCoeff());
    history = {history[1], history[2], q};
  }
  EXPECT_EQ(plant.out.assistance, AssistanceLaw::transportation);
  return peak;
}

TEST(ControlCycle, AssistanceSwitchHasNoStepAtTheJointTargets) {
  auto c = hard_drive();
  const double blended = max_target_jerk_over_switch(c);
  c.control.assistance.blend_time_s = c.scenario.sample_period_s();
  const double unblended = max_target_jerk_over_switch(c);
  EXPECT_GT(unblended, 0.0);
  EXPECT_LT(blended, 0.25 * unblended) << "blended " << blended << " unblended " << unblended;
}

TEST(ControlCycle, StaleAndInvalidLabelsFallBackToNoneWithoutAStop) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  for (LabelStatus status : {LabelStatus::stale, LabelStatus::invalid}) {
    hold_label(plant, cycle, Task::transportation, Task::positioning, 30);
    ASSERT_EQ(plant.out.assistance, AssistanceLaw::transportation);
    plant.in.label.status = status;
    plant.run(cycle, 30);
    EXPECT_EQ(plant.out.assistance, AssistanceLaw::none);
    EXPECT_DOUBLE_EQ(plant.out.blend_weight, 1.0);
    EXPECT_EQ(plant.out.safety_state, SafetyState::running);
    EXPECT_EQ(plant.out.drive_command, DriveCommand::enable);
    EXPECT_EQ(plant.out.telemetry.label_status, status);
  }
  plant.in.label.status = LabelStatus::fresh;
  plant.run(cycle, 30);
  EXPECT_EQ(plant.out.assistance, AssistanceLaw::transportation);
}

// AGR §2.4–2.5: under CT, f_a = −0.9 f_hz gives f_i = 0.9 f_hz. 21 N → 18.9 N ≥ 17.8 N (CT's DT):
// DC, correction to T(2) = CP; under CP (DT 19.8 N) DC drops, so CP stays until T(1) changes.
TEST(ControlCycle, DisagreementInTransportationCorrectsToTheRunnerUp) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  hold_label(plant, cycle, Task::transportation, Task::positioning, 30);
  plant.human_force = {0.0, 0.0, 21.0};
  (void)plant.cycle(cycle);  // f_a of the last cycle was 0: no interactive force yet
  EXPECT_FALSE(plant.out.disagreement);
  (void)plant.cycle(cycle);
  EXPECT_TRUE(plant.out.disagreement);
  EXPECT_NEAR(vec(plant.out.interactive_force_n).z(), 18.9, 1e-6);
  EXPECT_EQ(plant.out.raw_task, Task::transportation);
  EXPECT_EQ(plant.out.corrected_task, Task::positioning);
  EXPECT_EQ(plant.out.assistance, AssistanceLaw::positioning);
  plant.run(cycle, 300);  // well past the 100 ms timer
  EXPECT_FALSE(plant.out.disagreement);
  EXPECT_EQ(plant.out.corrected_task, Task::positioning);
  // The classifier follows (T(1) changes): back to NORMAL, output T(1).
  plant.in.label = {Task::positioning, Task::transportation, LabelStatus::fresh};
  (void)plant.cycle(cycle);
  EXPECT_EQ(cycle.correction().mode(), CorrectionStateMachine::Mode::normal);
  EXPECT_EQ(plant.out.corrected_task, Task::positioning);
}

// 25 N: f_i = 22.5 N also exceeds CP's 19.8 N, so DC stays 1 and the timer (100 ms) ends the
// correction as wrongly triggered: back to T(1) = CT.
TEST(ControlCycle, PersistentDisagreementEndsTheCorrectionAtTheTimer) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  hold_label(plant, cycle, Task::transportation, Task::positioning, 30);
  plant.human_force = {0.0, 0.0, 25.0};
  int corrected = 0;
  bool back = false;
  for (int k = 0; k < 200 && !back; ++k) {
    (void)plant.cycle(cycle);
    if (plant.out.corrected_task == Task::positioning) ++corrected;
    back = corrected > 0 && plant.out.corrected_task == Task::transportation;
  }
  EXPECT_TRUE(back);
  EXPECT_EQ(corrected, 100);  // adaptation_timer_s = 0.1 at 1 kHz
  EXPECT_EQ(plant.out.assistance, AssistanceLaw::transportation);
}

// AGR §2.5: the model file's DT arrive in a ThresholdUpdateInput (here without feature
// thresholds) and replace the configured ones. CT's DT raised to 25 N: the 18.9 N of the test
// above no longer fires DC; lowered to 10 N it does. Invalid thresholds reject the whole update.
TEST(ControlCycle, AgreementThresholdsOfTheUpdateDecideTheDisagreement) {
  const auto c = hard_drive();
  for (const double dt : {25.0, 10.0}) {
    SCOPED_TRACE(dt);
    ControlCycle cycle(c);
    TrivialPlant plant(c);
    ThresholdUpdateInput& u = plant.in.thresholds;
    u.pending = true;  // signals = thresholds = 0: agreement thresholds only
    u.agreement.has_transportation = true;
    u.agreement.transportation_force_n = dt;
    (void)plant.cycle(cycle);
    EXPECT_TRUE(plant.out.thresholds_applied);
    EXPECT_FALSE(plant.out.features_active);  // no feature thresholds came with it
    EXPECT_EQ(cycle.agreement().parameters().transportation.interactive_force_n, dt);
    EXPECT_EQ(cycle.agreement().parameters().positioning.interactive_force_n,
              c.agreement.positioning.interactive_force_n);  // not in the update: kept
    u.pending = false;
    hold_label(plant, cycle, Task::transportation, Task::positioning, 30);
    plant.human_force = {0.0, 0.0, 21.0};
    plant.run(cycle, 2);
    EXPECT_NEAR(vec(plant.out.interactive_force_n).z(), 18.9, 1e-6);
    EXPECT_EQ(plant.out.disagreement, dt < 18.9);
  }
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  ThresholdUpdateInput& u = plant.in.thresholds;
  u.pending = true;
  u.agreement.has_transportation = true;
  u.agreement.transportation_force_n = 30.0;
  u.agreement.has_carrying = true;
  for (const double bad : {-1.0, 0.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    u.agreement.carrying_acceleration_m_per_s2 = {1.0, bad, 1.0};
    (void)plant.cycle(cycle);
    EXPECT_TRUE(plant.out.thresholds_rejected) << bad;
  }
  EXPECT_EQ(cycle.rejected_threshold_updates(), 4U);
  EXPECT_EQ(cycle.agreement().parameters(), c.agreement);  // nothing of them applied
}

TEST(ControlCycle, GraspRegistersTheFieldAtTheSlavePosition) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.human_force = {6.0, 0.0, 0.0};
  plant.run(cycle, 300);
  EXPECT_FALSE(plant.out.field_registered);
  const Eigen::Vector3d slave = vec(plant.out.devices[kSlaveDevice].desired_position_m);
  plant.in.operator_input.grasp = true;
  plant.in.label = {Task::carrying, Task::transportation, LabelStatus::fresh};
  (void)plant.cycle(cycle);
  EXPECT_TRUE(plant.out.field_registered);
  const Eigen::Vector2d centre = cycle.blender().laws().field().centre_m();
  EXPECT_LT((centre - slave.head<2>()).norm(), 1e-3);  // one cycle of motion at 0.09 m/s
  // Release and grasp again elsewhere: the first grasp's field stays (THMS).
  plant.in.operator_input.grasp = false;
  plant.run(cycle, 200);
  plant.in.operator_input.grasp = true;
  (void)plant.cycle(cycle);
  EXPECT_EQ(cycle.blender().laws().field().centre_m(), centre);
  // Without a grasp the task is idle whatever the label says (idle_from_grasp).
  plant.in.operator_input.grasp = false;
  plant.run(cycle, 30);
  EXPECT_EQ(plant.out.raw_task, Task::idle);
  EXPECT_EQ(plant.out.assistance, AssistanceLaw::none);
}

// Thresholds: none in hard_drive.yaml, so the extraction starts inactive (samples, no events);
// an update activates it; a later update moves the levels and so the symbols.
TEST(ControlCycle, ThresholdUpdateChangesTheSymbols) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  plant.human_force = {0.0, 5.0, 0.0};
  plant.run(cycle, 50);
  EXPECT_FALSE(plant.out.features_active);
  EXPECT_EQ(plant.out.event_count, 0U);
  EXPECT_EQ(plant.out.signal_count, 4);
  EXPECT_NEAR(plant.out.signal_sample[0], 5.0, 1e-9);  // |f_h|

  ThresholdUpdateInput& u = plant.in.thresholds;
  u.pending = true;
  u.signals = 4;
  u.thresholds = 3;
  for (std::size_t s = 0; s < 4; ++s) u.values[s] = {};
  u.values[0] = {10.0, 20.0, 30.0};  // |f_h| = 5 → level 0
  u.values[1] = {1.0, 2.0, 3.0};
  u.values[2] = {0.1, 0.2, 0.3};
  u.values[3] = {0.1, 0.2, 0.3};
  (void)plant.cycle(cycle);
  EXPECT_TRUE(plant.out.thresholds_applied);
  ASSERT_EQ(plant.out.event_count, 1U);  // the initial CFN
  const classifier::Symbol before = plant.out.events[0].symbol;
  EXPECT_EQ(classifier::cfn_level(before, 0, 4), 0);
  u.pending = false;
  plant.run(cycle, 5);
  EXPECT_EQ(plant.out.event_count, 0U);

  u.pending = true;
  u.values[0] = {1.0, 2.0, 3.0};  // now |f_h| = 5 is in the top subrange
  (void)plant.cycle(cycle);
  ASSERT_EQ(plant.out.event_count, 1U);
  EXPECT_EQ(classifier::cfn_level(plant.out.events[0].symbol, 0, 4), 3);
  EXPECT_NE(plant.out.events[0].symbol, before);
  EXPECT_EQ(plant.out.telemetry.symbol_count, 1U);
  EXPECT_EQ(plant.out.telemetry.symbols[0], plant.out.events[0].symbol);

  u.values[1] = {3.0, 2.0, 1.0};  // not increasing: rejected, nothing changes
  (void)plant.cycle(cycle);
  EXPECT_TRUE(plant.out.thresholds_rejected);
  EXPECT_EQ(cycle.rejected_threshold_updates(), 1U);
  u.values[1] = {1.0, 2.0, 3.0};
  u.thresholds = 2;  // wrong count
  (void)plant.cycle(cycle);
  EXPECT_TRUE(plant.out.thresholds_rejected);
  EXPECT_EQ(cycle.features().quantizer(0).thresholds()[0], 1.0);
}

// THMS eq. 1–2: with δ of a band or more a level can never be left (or entered). Training bounds
// δ to half the narrowest band; the RT side bounds the δ in force the same way (signal minimum 0,
// the signals are norms) for every threshold update, also when an adapted update narrows the
// bands without sending a new δ, and for explicit thresholds at construction.
TEST(ControlCycle, HysteresisIsBoundedToHalfTheNarrowestBand) {
  const auto c = hard_drive();
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  ThresholdUpdateInput& u = plant.in.thresholds;
  u.pending = true;
  u.signals = 4;
  u.thresholds = 3;
  for (std::size_t s = 0; s < 4; ++s) u.values[s] = {};
  u.values[0] = {6.5, 14.5, 30.0};   // narrowest band 6.5 (the lowest): δ ≤ 3.25
  u.values[1] = {2.0, 7.75, 25.0};   // 2.0: δ ≤ 1.0
  u.values[2] = {0.05, 0.09, 0.15};  // 0.04: δ ≤ 0.02
  u.values[3] = {0.02, 0.05, 0.15};  // 0.02: δ ≤ 0.01
  u.has_hysteresis = true;
  u.hysteresis = {6.6, 6.4, 0.001, 0.5};
  (void)plant.cycle(cycle);
  ASSERT_TRUE(plant.out.thresholds_applied);
  EXPECT_DOUBLE_EQ(cycle.features().quantizer(0).hysteresis(), 3.25);
  EXPECT_DOUBLE_EQ(cycle.features().quantizer(1).hysteresis(), 1.0);
  EXPECT_DOUBLE_EQ(cycle.features().quantizer(2).hysteresis(), 0.001);  // within: as sent
  EXPECT_DOUBLE_EQ(cycle.features().quantizer(3).hysteresis(), 0.01);
  // An adapted update narrows signal 0's bands and sends no δ: the δ in force is bounded again;
  // when the bands widen, the requested 6.6 comes back.
  u.has_hysteresis = false;
  u.values[0] = {6.5, 8.0, 30.0};
  (void)plant.cycle(cycle);
  EXPECT_DOUBLE_EQ(cycle.features().quantizer(0).hysteresis(), 0.75);
  u.values[0] = {20.0, 40.0, 60.0};
  (void)plant.cycle(cycle);
  EXPECT_DOUBLE_EQ(cycle.features().quantizer(0).hysteresis(), 6.6);

  FeatureThresholds t;
  t.thresholds = {{6.5, 14.5, 30.0}, {2.0, 7.75, 25.0}, {0.05, 0.09, 0.15}, {0.02, 0.05, 0.15}};
  t.hysteresis = {6.6, 6.4, 0.001, 0.5};
  ControlCycle at_start(c, t);
  EXPECT_DOUBLE_EQ(at_start.features().quantizer(0).hysteresis(), 3.25);
  EXPECT_DOUBLE_EQ(at_start.features().quantizer(3).hysteresis(), 0.01);
}

TEST(ControlCycle, ExplicitThresholdsOfTheWrongShapeAreRejectedAtConstruction) {
  const auto c = hard_drive();
  FeatureThresholds t;
  t.thresholds = {{1.0, 2.0, 3.0}, {1.0, 2.0, 3.0}, {1.0, 2.0, 3.0}};
  try {
    ControlCycle cycle(c, t);
    FAIL() << "accepted 3 signals for D = 4";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "control cycle: feature thresholds has 3 signals, expected 4");
  }
  t.thresholds.push_back({1.0, 2.0});
  EXPECT_THROW(ControlCycle(c, t), std::invalid_argument);
  t.thresholds.back() = {1.0, 2.0, 3.0};
  ControlCycle active(c, t);
  TrivialPlant plant(c);
  (void)plant.cycle(active);
  EXPECT_TRUE(plant.out.features_active);
  EXPECT_EQ(plant.out.event_count, 1U);
}

// OIR's 1-DOF object: M = 3 kg, D = 0 (pure mass), one prismatic axis along x. A constant force
// accelerates it at f/M; the force components off the axis are not the device's (projected away).
TEST(ControlCycle, OneDofConfigurationRunsAsThePureMass) {
  const auto c = test_support::load_config("sliding_object_1dof.yaml");
  ControlCycle cycle(c);
  TrivialPlant plant(c);
  EXPECT_EQ(cycle.dof(kMasterDevice), 1);
  plant.run(cycle, 5);
  plant.human_force = {3.0, 2.0, -4.0};
  plant.run(cycle, 100);
  const CycleOutputs& o = plant.out;
  EXPECT_EQ(o.safety_state, SafetyState::running);
  EXPECT_NEAR(o.telemetry.master_velocity_m_per_s[0], 3.0 / 3.0 * 0.1, 0.02 * 0.1);
  EXPECT_NEAR(o.telemetry.slave_velocity_m_per_s[0], 3.0 / 3.0 * 0.1, 0.02 * 0.1);
  EXPECT_NEAR(o.signal_sample[0], 3.0, 1e-9);  // |f_h| along the axis only
  EXPECT_EQ(o.devices[kMasterDevice].joints, 1);
  EXPECT_NEAR(o.devices[kMasterDevice].joint_targets[0], plant.position(kMasterDevice).x(), 1e-4);
  // Positioning selects static friction compensation in this file.
  plant.human_force.setZero();
  hold_label(plant, cycle, Task::positioning, Task::transportation, 30);
  EXPECT_EQ(plant.out.assistance, AssistanceLaw::static_friction);
}

}  // namespace
}  // namespace teleassist::rt_core
