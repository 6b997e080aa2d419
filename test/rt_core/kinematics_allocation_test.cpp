// RT safety of the kinematics and gravity compensation: FK, Jacobian, IK and compensation make
// no heap allocation, proven with the malloc-counting hook (every build) and Eigen's own
// allocation guard (EIGEN_RUNTIME_NO_MALLOC; its check is an eigen_assert, so it fires in
// builds without NDEBUG).
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>

#include "alloc_counter.hpp"
#include "kinematics_test_support.hpp"
#include "teleassist/config/devices.hpp"
#include "teleassist/rt_core/gravity_compensation.hpp"
#include "teleassist/rt_core/kinematics.hpp"

namespace teleassist::rt_core {
namespace {

// Forbids Eigen heap allocation while alive.
class EigenNoMalloc {
 public:
  EigenNoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~EigenNoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
  EigenNoMalloc(const EigenNoMalloc&) = delete;
  EigenNoMalloc& operator=(const EigenNoMalloc&) = delete;
};

TEST(KinematicsAllocation, TheCounterSeesEigenHeapAllocations) {
  // The proof below is only worth something if a dynamic Eigen object is counted.
  teleassist::test::AllocationCounter counter;
  Eigen::VectorXd v(100);
  v.setZero();
  EXPECT_GT(counter.count(), 0u);
}

TEST(KinematicsAllocation, FkJacobianIkAndGravityCompensationAllocateNothing) {
  // Set-up (non-RT): models, workspaces, inputs.
  const config::DeviceParameters device = config::franka_panda();
  const SerialChain chain(device);
  const SerialChain axis(config::prismatic_x_axis());
  IkSettings settings;
  settings.posture = test::panda_home();
  settings.posture_gain = 0.1;
  DlsIkSolver solver(chain, settings);
  DlsIkSolver axis_solver(axis, config::prismatic_x_axis().ik);
  GravityCompensation gravity(device.tool_load, config::DevicesParameters{}.gravity_m_per_s2);
  KinematicsData data;
  Jacobian jacobian;
  JointVector q = test::panda_home();
  JointVector solution(7);
  JointVector axis_q(1);
  std::mt19937_64 rng(41);
  std::vector<JointVector> configurations;
  configurations.reserve(20);
  for (int i = 0; i < 20; ++i) configurations.push_back(test::random_within_limits(chain, rng));
  std::vector<Eigen::Isometry3d> targets;
  targets.reserve(configurations.size());
  for (const auto& c : configurations) {
    ASSERT_TRUE(forward_kinematics(chain, c, data));
    targets.push_back(data.tool);
  }
  Wrench reading = Wrench::Constant(1.0);
  Wrench sum = Wrench::Zero();
  int converged = 0;

  {
    EigenNoMalloc guard;
    teleassist::test::AllocationCounter counter;
    for (std::size_t i = 0; i < configurations.size(); ++i) {
      if (!forward_kinematics(chain, configurations[i], data)) continue;
      geometric_jacobian(chain, data, jacobian);
      sum += gravity.compensate(reading, data.sensor.linear());
      sum += wrench_in_base(sum, data.sensor, data.tool.translation());
      (void)gravity.set_bias_from_unloaded(reading, data.sensor.linear());
      // From a far seed (many iterations, joint locking) and from a near one (posture term).
      if (solver.solve(targets[i], IkTask::pose, q, solution).status == IkStatus::converged) {
        ++converged;
      }
      (void)solver.solve(targets[i], IkTask::position, configurations[i], solution);
      (void)solver.solve(targets[i], IkTask::pose, configurations[i], solution);
      Eigen::Isometry3d off_axis = Eigen::Isometry3d::Identity();
      off_axis.translation() = Eigen::Vector3d(0.7, 0.1, 0.0);
      (void)axis_solver.solve(off_axis, IkTask::position, JointVector::Zero(1), axis_q);
      (void)chain.within_limits(solution);
      chain.clamp_to_limits(q);
    }
    EXPECT_EQ(counter.count(), 0u);
  }
  // The work was real: some solves converged, the sums are finite.
  EXPECT_GT(converged, 0);
  EXPECT_TRUE(sum.allFinite());
}

}  // namespace
}  // namespace teleassist::rt_core
