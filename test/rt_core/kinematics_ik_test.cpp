// Damped-least-squares IK: convergence to reachable targets, joint limits, the null-space
// posture term, the 1-DOF prismatic device, bad input.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "kinematics_test_support.hpp"
#include "teleassist/config/devices.hpp"
#include "teleassist/rt_core/kinematics.hpp"

namespace teleassist::rt_core {
namespace {

using test::panda;
using test::panda_home;

Eigen::Isometry3d tool_pose(const SerialChain& chain, const JointVector& q) {
  KinematicsData data;
  EXPECT_TRUE(forward_kinematics(chain, q, data));
  return data.tool;
}

// The solver's own error report agrees with an independent FK of the returned q.
void expect_reaches(const SerialChain& chain, const Eigen::Isometry3d& target, const JointVector& q,
                    const IkSettings& settings) {
  const Eigen::Isometry3d reached = tool_pose(chain, q);
  EXPECT_LE((reached.translation() - target.translation()).norm(), settings.tolerance_m);
  EXPECT_LE(orientation_error(target.linear(), reached.linear()).norm(), settings.tolerance_rad);
}

IkSettings panda_settings() {
  IkSettings s;
  s.posture = panda_home();
  return s;
}

// Smallest singular value of the Jacobian at q: how far q is from a singular configuration.
double smallest_singular_value(const SerialChain& chain, const JointVector& q) {
  KinematicsData data;
  EXPECT_TRUE(forward_kinematics(chain, q, data));
  Jacobian jacobian;
  geometric_jacobian(chain, data, jacobian);
  const Eigen::MatrixXd j = jacobian;
  return Eigen::JacobiSVD<Eigen::MatrixXd>(j).singularValues().minCoeff();
}

struct Outcome {
  int converged = 0;
  int trials = 0;
};

// Targets from FK of random configurations away from singularities; seeds `offset_rad` per
// joint away from them (or uniformly random when offset_rad < 0).
Outcome solve_random_targets(const SerialChain& chain, const IkSettings& settings,
                             double offset_rad, int trials, std::uint64_t seed) {
  DlsIkSolver solver(chain, settings);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> offset(-std::abs(offset_rad), std::abs(offset_rad));
  Outcome outcome;
  while (outcome.trials < trials) {
    const JointVector q_target = test::random_within_limits(chain, rng, 0.05);
    if (smallest_singular_value(chain, q_target) < 0.05) continue;
    ++outcome.trials;
    const Eigen::Isometry3d target = tool_pose(chain, q_target);
    JointVector start = q_target;
    if (offset_rad < 0.0) {
      start = test::random_within_limits(chain, rng);
    } else {
      for (int i = 0; i < start.size(); ++i) start(i) += offset(rng);
      chain.clamp_to_limits(start);
    }
    JointVector q;
    const IkResult r = solver.solve(target, IkTask::pose, start, q);
    EXPECT_TRUE(chain.within_limits(q));
    EXPECT_NE(r.status, IkStatus::invalid_input);
    if (r.status == IkStatus::converged) {
      ++outcome.converged;
      expect_reaches(chain, target, q, settings);
    } else {
      // A failure is reported as one, with the error it left.
      EXPECT_TRUE(r.position_error_m > settings.tolerance_m ||
                  r.orientation_error_rad > settings.tolerance_rad);
      EXPECT_NEAR(r.position_error_m,
                  (tool_pose(chain, q).translation() - target.translation()).norm(), 1e-12);
    }
  }
  return outcome;
}

TEST(KinematicsIk, ConvergesFromNearbyStartsToReachableTargets) {
  // The RT use: the seed is last cycle's solution and the target moved by far less than what
  // 0.05 or 0.3 rad per joint produce.
  const SerialChain chain = panda();
  for (double offset : {0.05, 0.3}) {
    const Outcome o = solve_random_targets(chain, panda_settings(), offset, 300, 21);
    EXPECT_EQ(o.converged, o.trials) << "offset " << offset;
  }
}

TEST(KinematicsIk, ConvergesFromRandomStartsToRandomReachableTargets) {
  // DLS is a local method and the Panda's joint limits (q4, q6) leave local minima, so from
  // far away a share of the solves ends at a limit; the rates here are a regression guard
  // (measured: ~97 % at 1 rad per joint, ~50 % from uniformly random seeds).
  const SerialChain chain = panda();
  IkSettings settings = panda_settings();
  settings.max_iterations = 500;
  const Outcome far = solve_random_targets(chain, settings, 1.0, 300, 22);
  EXPECT_GE(far.converged, far.trials * 90 / 100) << far.converged << " of " << far.trials;
  const Outcome anywhere = solve_random_targets(chain, settings, -1.0, 300, 23);
  EXPECT_GE(anywhere.converged, anywhere.trials * 40 / 100)
      << anywhere.converged << " of " << anywhere.trials;
}

TEST(KinematicsIk, PositionOnlyTaskOnThePanda) {
  const SerialChain chain = panda();
  IkSettings settings = panda_settings();
  DlsIkSolver solver(chain, settings);
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 50; ++trial) {
    const JointVector q_target = test::random_within_limits(chain, rng, 0.05);
    Eigen::Isometry3d target = tool_pose(chain, q_target);
    // Any orientation: only the position counts.
    target.linear() = Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
    JointVector q;
    const IkResult r = solver.solve(target, IkTask::position, panda_home(), q);
    ASSERT_EQ(r.status, IkStatus::converged) << trial << " " << to_string(r.status);
    EXPECT_EQ(r.orientation_error_rad, 0.0);
    EXPECT_LE((tool_pose(chain, q).translation() - target.translation()).norm(),
              settings.tolerance_m);
  }
}

TEST(KinematicsIk, EveryReturnedJointIsWithinItsLimits) {
  // Targets made by a copy of the Panda without limits, at configurations outside the Panda's
  // limits: the solver must stay inside them and say why it could not converge.
  const SerialChain chain = panda();
  config::DeviceParameters unlimited_device = config::franka_panda();
  for (auto& j : unlimited_device.kinematics.joints) {
    j.lower = -6.0;
    j.upper = 6.0;
  }
  const SerialChain unlimited(unlimited_device);
  DlsIkSolver solver(chain, panda_settings());
  std::mt19937_64 rng(24);
  int at_limit = 0;
  for (int trial = 0; trial < 100; ++trial) {
    JointVector q_target = test::random_within_limits(chain, rng);
    q_target(3) = std::uniform_real_distribution<double>(0.3, 2.5)(rng);  // q4 must be < −0.07
    if (trial % 2 == 0) q_target(1) = std::uniform_real_distribution<double>(2.0, 3.0)(rng);
    const Eigen::Isometry3d target = tool_pose(unlimited, q_target);
    JointVector q;
    const IkResult r = solver.solve(target, IkTask::pose, panda_home(), q);
    ASSERT_NE(r.status, IkStatus::invalid_input);
    ASSERT_EQ(q.size(), 7);
    for (int i = 0; i < 7; ++i) {
      EXPECT_GE(q(i), chain.lower_limits()(i)) << "trial " << trial << " joint " << i;
      EXPECT_LE(q(i), chain.upper_limits()(i)) << "trial " << trial << " joint " << i;
    }
    if (r.status == IkStatus::joint_limit) ++at_limit;
  }
  // Most of these targets are outside the reachable set of the limited arm.
  EXPECT_GT(at_limit, 0);
}

TEST(KinematicsIk, SeedOutsideTheLimitsIsClampedFirst) {
  const SerialChain chain = panda();
  DlsIkSolver solver(chain, panda_settings());
  const Eigen::Isometry3d target = tool_pose(chain, panda_home());
  JointVector seed = panda_home();
  seed(3) = -3.5;  // below −3.0718
  seed(5) = 4.0;   // above 3.7525
  JointVector q;
  const IkResult r = solver.solve(target, IkTask::pose, seed, q);
  EXPECT_EQ(r.status, IkStatus::converged);
  EXPECT_TRUE(chain.within_limits(q));
}

TEST(KinematicsIk, NullSpacePostureMovesTheElbowWithoutMovingTheTool) {
  const SerialChain chain = panda();
  IkSettings settings = panda_settings();
  settings.posture_gain = 0.2;
  // The posture asks for another arm angle: joint 1 and 3 turned in opposite directions.
  JointVector posture = panda_home();
  posture(0) += 0.6;
  posture(2) -= 0.6;
  settings.posture = posture;
  DlsIkSolver solver(chain, settings);

  const JointVector start = panda_home();
  KinematicsData data;
  ASSERT_TRUE(forward_kinematics(chain, start, data));
  const Eigen::Isometry3d target = data.tool;
  const Eigen::Vector3d elbow_start = data.frames[3].translation();  // frame 4: the elbow joint

  // Successive control cycles: same target, last solution as seed.
  JointVector q = start;
  for (int cycle = 0; cycle < 300; ++cycle) {
    JointVector next;
    const IkResult r = solver.solve(target, IkTask::pose, q, next);
    ASSERT_EQ(r.status, IkStatus::converged) << "cycle " << cycle;
    // The posture term acts even when the seed is on target.
    if (cycle == 0) {
      ASSERT_GE(r.iterations, 1);
    }
    expect_reaches(chain, target, next, settings);
    q = next;
  }
  ASSERT_TRUE(forward_kinematics(chain, q, data));
  const double elbow_moved = (data.frames[3].translation() - elbow_start).norm();
  EXPECT_GT(elbow_moved, 0.02) << "elbow moved " << elbow_moved << " m";
  EXPECT_LT((q - posture).norm(), 0.7 * (start - posture).norm());

  // Without the posture term nothing moves.
  settings.posture_gain = 0.0;
  DlsIkSolver still(chain, settings);
  JointVector same;
  const IkResult r = still.solve(target, IkTask::pose, start, same);
  EXPECT_EQ(r.status, IkStatus::converged);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(same, start);
}

TEST(KinematicsIk, OneDofPrismaticDevice) {
  const config::DeviceParameters device = config::prismatic_x_axis();
  const SerialChain chain(device);
  DlsIkSolver solver(chain, device.ik);
  JointVector q;
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();

  target.translation() = Eigen::Vector3d(0.3, 0.0, 0.0);
  IkResult r = solver.solve(target, IkTask::position, JointVector::Zero(1), q);
  EXPECT_EQ(r.status, IkStatus::converged);
  EXPECT_NEAR(q(0), 0.3, solver.settings().tolerance_m);
  // The orientation of the axis never changes, so a pose target with it is reachable too.
  r = solver.solve(target, IkTask::pose, JointVector::Zero(1), q);
  EXPECT_EQ(r.status, IkStatus::converged);

  target.translation() = Eigen::Vector3d(0.7, 0.0, 0.0);
  r = solver.solve(target, IkTask::position, JointVector::Zero(1), q);
  EXPECT_EQ(r.status, IkStatus::joint_limit);
  EXPECT_EQ(q(0), 0.5);
  EXPECT_NEAR(r.position_error_m, 0.2, 1e-12);

  // Off the axis: the closest point on it, and the status says the rest cannot be reached.
  target.translation() = Eigen::Vector3d(-0.2, 0.1, 0.05);
  r = solver.solve(target, IkTask::position, JointVector::Zero(1), q);
  EXPECT_EQ(r.status, IkStatus::unreachable);
  EXPECT_NEAR(q(0), -0.2, 1e-9);
  EXPECT_NEAR(r.position_error_m, std::hypot(0.1, 0.05), 1e-9);
}

TEST(KinematicsIk, StatusMaxIterationsWhenTheBudgetIsTooSmall) {
  const SerialChain chain = panda();
  IkSettings settings = panda_settings();
  settings.max_iterations = 2;
  settings.max_step = 0.01;
  DlsIkSolver solver(chain, settings);
  JointVector q_target = panda_home();
  q_target(0) += 0.5;
  JointVector q;
  const IkResult r = solver.solve(tool_pose(chain, q_target), IkTask::pose, panda_home(), q);
  EXPECT_EQ(r.status, IkStatus::max_iterations);
  EXPECT_EQ(r.iterations, 2);
  // The step limit held: no joint moved more than 2 × 0.01 rad.
  EXPECT_LE((q - panda_home()).cwiseAbs().maxCoeff(), 0.02 + 1e-15);
}

TEST(KinematicsIk, InvalidInputLeavesTheOutputUnchanged) {
  const SerialChain chain = panda();
  DlsIkSolver solver(chain, panda_settings());
  const Eigen::Isometry3d target = tool_pose(chain, panda_home());
  JointVector q = JointVector::Constant(7, 0.123);
  const JointVector before = q;
  EXPECT_EQ(solver.solve(target, IkTask::pose, JointVector::Zero(6), q).status,
            IkStatus::invalid_input);
  JointVector seed = panda_home();
  seed(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver.solve(target, IkTask::pose, seed, q).status, IkStatus::invalid_input);
  Eigen::Isometry3d bad_target = target;
  bad_target.translation().z() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(solver.solve(bad_target, IkTask::pose, panda_home(), q).status,
            IkStatus::invalid_input);
  EXPECT_EQ(q, before);
}

TEST(KinematicsIk, SolverRejectsBadSettings) {
  const SerialChain chain = panda();
  const auto with = [](auto change) {
    IkSettings s = panda_settings();
    change(s);
    return s;
  };
  EXPECT_NO_THROW(DlsIkSolver(chain, panda_settings()));
  EXPECT_THROW(DlsIkSolver(chain, with([](IkSettings& s) { s.damping = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(DlsIkSolver(chain, with([](IkSettings& s) { s.max_iterations = 0; })),
               std::invalid_argument);
  EXPECT_THROW(DlsIkSolver(chain, with([](IkSettings& s) { s.tolerance_m = -1.0; })),
               std::invalid_argument);
  EXPECT_THROW(DlsIkSolver(chain, with([](IkSettings& s) { s.max_step = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(DlsIkSolver(chain, with([](IkSettings& s) { s.posture_gain = 1.5; })),
               std::invalid_argument);
  EXPECT_THROW(DlsIkSolver(chain, with([](IkSettings& s) { s.posture = JointVector::Zero(6); })),
               std::invalid_argument);
  // q4 = 0 is outside its limits.
  EXPECT_THROW(DlsIkSolver(chain, with([](IkSettings& s) { s.posture = JointVector::Zero(7); })),
               std::invalid_argument);
  config::IkParameters p = config::franka_panda().ik;
  p.posture = {0.0, 0.0};
  EXPECT_THROW(DlsIkSolver(chain, p), std::invalid_argument);
  // An empty posture means the middle of the limits.
  IkSettings middle = panda_settings();
  middle.posture.resize(0);
  const DlsIkSolver solver(chain, middle);
  EXPECT_TRUE(
      solver.settings().posture.isApprox(0.5 * (chain.lower_limits() + chain.upper_limits())));
}

TEST(KinematicsIk, StandardConventionRandomArm) {
  std::mt19937_64 rng(25);
  const SerialChain chain = test::random_chain(DhConvention::standard, 8, 4, rng);
  IkSettings settings;
  DlsIkSolver solver(chain, settings);
  std::uniform_real_distribution<double> offset(-0.2, 0.2);
  for (int trial = 0; trial < 50; ++trial) {
    const JointVector q_target = test::random_within_limits(chain, rng, 0.1);
    const Eigen::Isometry3d target = tool_pose(chain, q_target);
    JointVector seed = q_target;
    for (int i = 0; i < seed.size(); ++i) seed(i) += offset(rng);
    JointVector q;
    const IkResult r = solver.solve(target, IkTask::pose, seed, q);
    ASSERT_EQ(r.status, IkStatus::converged) << trial << " " << to_string(r.status);
    expect_reaches(chain, target, q, settings);
  }
}

}  // namespace
}  // namespace teleassist::rt_core
