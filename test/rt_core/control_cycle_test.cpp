// The control cycle as a whole [DESIGN §1, §4] with a trivial plant: admittance behaviour
// (f/D steady state), label-driven assistance with blending, stale/invalid labels, the
// agreement criterion's correction, the grasp-registered field, threshold updates and the 1-DOF
// configuration. Safety paths: control_cycle_safety_test.cpp.
#include "teleassist/rt_core/control_cycle.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "control_cycle_test_support.hpp"

namespace teleassist::rt_core {
namespace {

using classifier::Task;
using config::AssistanceLaw;
using test_support::TrivialPlant;
using test_support::vec;

config::Configuration hard_drive() {
  return test_support::load_config("hard_drive.yaml");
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

}  // namespace
}  // namespace teleassist::rt_core
