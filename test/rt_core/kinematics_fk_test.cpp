// Forward kinematics and the geometric Jacobian: the Panda at known configurations, a standard-DH
// arm with a published zero pose, random chains of both conventions against elementary
// transform products, the Jacobian against finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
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
using test::reference_tool_pose;

constexpr double kHalfPi = std::numbers::pi / 2.0;

void expect_pose_near(const Eigen::Isometry3d& actual, const Eigen::Isometry3d& expected,
                      double tolerance) {
  EXPECT_TRUE(actual.matrix().isApprox(expected.matrix(), tolerance) ||
              (actual.matrix() - expected.matrix()).cwiseAbs().maxCoeff() < tolerance)
      << "actual\n"
      << actual.matrix() << "\nexpected\n"
      << expected.matrix();
}

TEST(KinematicsFk, PandaFlangeAtZero) {
  const SerialChain chain = panda();
  ASSERT_EQ(chain.dof(), 7);
  KinematicsData data;
  ASSERT_TRUE(forward_kinematics(chain, JointVector::Zero(7), data));
  // q = 0: the arm stands straight up; a4 = 0.0825 and a5 = −0.0825 cancel, a7 = 0.088 is the
  // only horizontal offset; d1 + d3 + d5 = 0.333 + 0.316 + 0.384 = 1.033 up, then the flange
  // points down (α7 = π/2 after α6 = π/2), so d_F = 0.107 goes down: z = 0.926.
  EXPECT_NEAR(data.tool.translation().x(), 0.088, 1e-12);
  EXPECT_NEAR(data.tool.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(data.tool.translation().z(), 0.333 + 0.316 + 0.384 - 0.107, 1e-12);
  Eigen::Matrix3d down;
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  EXPECT_TRUE(data.tool.linear().isApprox(down, 1e-12)) << data.tool.linear();
  // The sensor sits 20 mm further along the flange z axis, i.e. lower.
  EXPECT_NEAR(data.sensor.translation().z(), 0.926 - 0.02, 1e-12);
}

TEST(KinematicsFk, PandaMatchesTheDhProductAtHomeAndRandomConfigurations) {
  const SerialChain chain = panda();
  KinematicsData data;
  ASSERT_TRUE(forward_kinematics(chain, panda_home(), data));
  expect_pose_near(data.tool, reference_tool_pose(chain, panda_home()), 1e-12);
  // Home, evaluated once by hand from the DH table (docs/kinematics.md): flange at
  // (0.30702, 0, 0.59027) pointing straight down, rotated 45° about the vertical.
  EXPECT_NEAR(data.tool.translation().x(), 0.30702, 1e-5);
  EXPECT_NEAR(data.tool.translation().y(), 0.0, 1e-5);
  EXPECT_NEAR(data.tool.translation().z(), 0.59027, 1e-5);
  EXPECT_NEAR(data.tool.linear()(2, 2), -1.0, 1e-5);

  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const JointVector q = test::random_within_limits(chain, rng);
    ASSERT_TRUE(forward_kinematics(chain, q, data));
    const Eigen::Isometry3d expected = reference_tool_pose(chain, q);
    expect_pose_near(data.tool, expected, 1e-12);
    expect_pose_near(data.sensor, expected * chain.sensor(), 1e-12);
  }
}

// Universal Robots' published standard DH parameters of the UR5; at q = 0 the tool flange is at
// (a2 + a3, −(d4 + d6), d1 − d5).
SerialChain ur5() {
  const double d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823;
  const double pi = std::numbers::pi;
  const std::vector<Joint> joints = {
      {JointType::revolute, 0.0, kHalfPi, d1, 0.0, -2 * pi, 2 * pi, 3.15},
      {JointType::revolute, a2, 0.0, 0.0, 0.0, -2 * pi, 2 * pi, 3.15},
      {JointType::revolute, a3, 0.0, 0.0, 0.0, -2 * pi, 2 * pi, 3.15},
      {JointType::revolute, 0.0, kHalfPi, d4, 0.0, -2 * pi, 2 * pi, 3.2},
      {JointType::revolute, 0.0, -kHalfPi, d5, 0.0, -2 * pi, 2 * pi, 3.2},
      {JointType::revolute, 0.0, 0.0, d6, 0.0, -2 * pi, 2 * pi, 3.2},
  };
  return SerialChain(DhConvention::standard, joints);
}

TEST(KinematicsFk, StandardConventionUr5AtZero) {
  const SerialChain chain = ur5();
  KinematicsData data;
  ASSERT_TRUE(forward_kinematics(chain, JointVector::Zero(6), data));
  EXPECT_NEAR(data.tool.translation().x(), -0.425 - 0.39225, 1e-12);
  EXPECT_NEAR(data.tool.translation().y(), -(0.10915 + 0.0823), 1e-12);
  EXPECT_NEAR(data.tool.translation().z(), 0.089159 - 0.09465, 1e-12);
}

TEST(KinematicsFk, PlanarTwoLinkArmInBothConventions) {
  // The same 2R planar arm (links 1 m and 0.5 m) written in each convention: standard puts a_i
  // on row i, modified on row i+1 and the last link into the tool transform.
  const std::vector<Joint> standard = {{JointType::revolute, 1.0, 0.0, 0.0, 0.0, -3, 3, 1},
                                       {JointType::revolute, 0.5, 0.0, 0.0, 0.0, -3, 3, 1}};
  const std::vector<Joint> modified = {{JointType::revolute, 0.0, 0.0, 0.0, 0.0, -3, 3, 1},
                                       {JointType::revolute, 1.0, 0.0, 0.0, 0.0, -3, 3, 1}};
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation().x() = 0.5;
  const SerialChain a(DhConvention::standard, standard);
  const SerialChain b(DhConvention::modified, modified, Eigen::Isometry3d::Identity(), tool);
  KinematicsData da;
  KinematicsData db;
  JointVector q(2);
  q << kHalfPi, -kHalfPi;
  ASSERT_TRUE(forward_kinematics(a, q, da));
  ASSERT_TRUE(forward_kinematics(b, q, db));
  // Up 1 m along y, then 0.5 m along x again.
  EXPECT_TRUE(da.tool.translation().isApprox(Eigen::Vector3d(0.5, 1.0, 0.0), 1e-12))
      << da.tool.translation().transpose();
  expect_pose_near(db.tool, da.tool, 1e-12);
}

TEST(KinematicsFk, PrismaticAxisFromTheOneDofConfig) {
  const SerialChain chain(config::prismatic_x_axis());
  ASSERT_EQ(chain.dof(), 1);
  KinematicsData data;
  for (double x : {-0.5, -0.1, 0.0, 0.25, 0.5}) {
    ASSERT_TRUE(forward_kinematics(chain, JointVector::Constant(1, x), data));
    EXPECT_TRUE(data.tool.translation().isApprox(Eigen::Vector3d(x, 0, 0), 1e-12) ||
                (data.tool.translation() - Eigen::Vector3d(x, 0, 0)).norm() < 1e-12)
        << data.tool.translation().transpose();
    // Tool and sensor axes are the base axes, so sensor x is the motion axis.
    EXPECT_TRUE(data.sensor.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  }
}

TEST(KinematicsFk, RandomChainsOfBothConventionsMatchTheElementaryProduct) {
  std::mt19937_64 rng(11);
  for (DhConvention convention : {DhConvention::standard, DhConvention::modified}) {
    for (int dof = 1; dof <= kMaxJoints; ++dof) {
      const SerialChain chain = test::random_chain(convention, dof, 3, rng);
      KinematicsData data;
      const JointVector q = test::random_within_limits(chain, rng);
      ASSERT_TRUE(forward_kinematics(chain, q, data));
      expect_pose_near(data.tool, reference_tool_pose(chain, q), 1e-12);
      expect_pose_near(data.sensor, reference_tool_pose(chain, q) * chain.sensor(), 1e-12);
    }
  }
}

TEST(KinematicsFk, RejectsWrongSizeAndNonFiniteJointPositions) {
  const SerialChain chain = panda();
  KinematicsData data;
  ASSERT_TRUE(forward_kinematics(chain, panda_home(), data));
  const Eigen::Isometry3d before = data.tool;
  EXPECT_FALSE(forward_kinematics(chain, JointVector::Zero(6), data));
  JointVector q = panda_home();
  q(3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(forward_kinematics(chain, q, data));
  q(3) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(forward_kinematics(chain, q, data));
  EXPECT_TRUE(data.tool.isApprox(before));
}

TEST(KinematicsFk, ChainConstructionRejectsBadParameters) {
  Joint ok{JointType::revolute, 0.1, 0.0, 0.0, 0.0, -1.0, 1.0, 1.0};
  EXPECT_NO_THROW(SerialChain(DhConvention::modified, std::vector<Joint>{ok}));
  EXPECT_THROW(SerialChain(DhConvention::modified, std::vector<Joint>{}), std::invalid_argument);
  EXPECT_THROW(SerialChain(DhConvention::modified, std::vector<Joint>(11, ok)),
               std::invalid_argument);
  Joint bad = ok;
  bad.lower = 1.0;
  EXPECT_THROW(SerialChain(DhConvention::modified, std::vector<Joint>{bad}), std::invalid_argument);
  bad = ok;
  bad.max_velocity = 0.0;
  EXPECT_THROW(SerialChain(DhConvention::modified, std::vector<Joint>{bad}), std::invalid_argument);
  bad = ok;
  bad.d_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(SerialChain(DhConvention::modified, std::vector<Joint>{bad}), std::invalid_argument);
  Eigen::Isometry3d nan_base = Eigen::Isometry3d::Identity();
  nan_base.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(SerialChain(DhConvention::modified, std::vector<Joint>{ok}, nan_base),
               std::invalid_argument);
}

TEST(KinematicsFk, LimitsHelpers) {
  const SerialChain chain = panda();
  JointVector q = panda_home();
  EXPECT_TRUE(chain.within_limits(q));
  q(3) = 0.5;  // q4 ≤ −0.0698
  EXPECT_FALSE(chain.within_limits(q));
  chain.clamp_to_limits(q);
  EXPECT_EQ(q(3), -0.0698);
  EXPECT_TRUE(chain.within_limits(q));
  EXPECT_FALSE(chain.within_limits(JointVector::Zero(3)));
  EXPECT_DOUBLE_EQ(chain.max_velocities()(4), 2.61);
}

// --- Jacobian against central finite differences ---------------------------------------------

void expect_jacobian_matches_finite_differences(const SerialChain& chain, const JointVector& q) {
  KinematicsData data;
  ASSERT_TRUE(forward_kinematics(chain, q, data));
  Jacobian jacobian;
  geometric_jacobian(chain, data, jacobian);
  ASSERT_EQ(jacobian.cols(), chain.dof());
  constexpr double h = 1e-6;
  for (int i = 0; i < chain.dof(); ++i) {
    JointVector plus = q;
    JointVector minus = q;
    plus(i) += h;
    minus(i) -= h;
    KinematicsData dp;
    KinematicsData dm;
    ASSERT_TRUE(forward_kinematics(chain, plus, dp));
    ASSERT_TRUE(forward_kinematics(chain, minus, dm));
    const Eigen::Vector3d linear = (dp.tool.translation() - dm.tool.translation()) / (2 * h);
    // R(q+h) = exp([ω]× 2h) R(q−h) with ω in the base frame.
    const Eigen::Vector3d angular = orientation_error(dp.tool.linear(), dm.tool.linear()) / (2 * h);
    EXPECT_LT((jacobian.col(i).head<3>() - linear).norm(), 1e-7)
        << "joint " << i << " linear " << jacobian.col(i).head<3>().transpose() << " vs "
        << linear.transpose();
    EXPECT_LT((jacobian.col(i).tail<3>() - angular).norm(), 1e-7)
        << "joint " << i << " angular " << jacobian.col(i).tail<3>().transpose() << " vs "
        << angular.transpose();
  }
}

TEST(KinematicsJacobian, PandaMatchesFiniteDifferences) {
  const SerialChain chain = panda();
  std::mt19937_64 rng(3);
  expect_jacobian_matches_finite_differences(chain, panda_home());
  for (int trial = 0; trial < 20; ++trial) {
    expect_jacobian_matches_finite_differences(chain, test::random_within_limits(chain, rng));
  }
}

TEST(KinematicsJacobian, RandomChainsWithPrismaticJointsMatchFiniteDifferences) {
  std::mt19937_64 rng(5);
  for (DhConvention convention : {DhConvention::standard, DhConvention::modified}) {
    for (int dof : {1, 2, 4, 7, 10}) {
      for (int prismatic_every : {0, 1, 2}) {
        SCOPED_TRACE(testing::Message() << "convention " << config::to_string(convention) << " dof "
                                        << dof << " prismatic " << prismatic_every);
        const SerialChain chain = test::random_chain(convention, dof, prismatic_every, rng);
        expect_jacobian_matches_finite_differences(chain, test::random_within_limits(chain, rng));
      }
    }
  }
}

TEST(KinematicsJacobian, PrismaticColumnIsTheAxisAndHasNoAngularPart) {
  const SerialChain chain(config::prismatic_x_axis());
  KinematicsData data;
  ASSERT_TRUE(forward_kinematics(chain, JointVector::Constant(1, 0.1), data));
  Jacobian jacobian;
  geometric_jacobian(chain, data, jacobian);
  Eigen::Matrix<double, 6, 1> expected;
  expected << 1, 0, 0, 0, 0, 0;
  EXPECT_LT((jacobian.col(0) - expected).norm(), 1e-12) << jacobian.transpose();
}

TEST(KinematicsFk, ToIsometryIsRollPitchYawAboutFixedAxes) {
  const auto rotate = [](double roll, double pitch, double yaw, const Eigen::Vector3d& v) {
    config::FramePlacement p;
    p.rpy_rad = {roll, pitch, yaw};
    return Eigen::Vector3d(to_isometry(p).linear() * v);
  };
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  EXPECT_LT((rotate(kHalfPi, 0, 0, y) - z).norm(), 1e-15);  // roll about x: y → z
  EXPECT_LT((rotate(0, kHalfPi, 0, z) - x).norm(), 1e-15);  // pitch about y: z → x
  EXPECT_LT((rotate(0, 0, kHalfPi, x) - y).norm(), 1e-15);  // yaw about z: x → y
  // Fixed axes, roll first: y →(roll) z →(yaw) z, and x →(roll) x →(yaw) y.
  EXPECT_LT((rotate(kHalfPi, 0, kHalfPi, y) - z).norm(), 1e-15);
  EXPECT_LT((rotate(kHalfPi, 0, kHalfPi, x) - y).norm(), 1e-15);
  config::FramePlacement p;
  p.position_m = {1.0, 2.0, 3.0};
  EXPECT_EQ(to_isometry(p).translation(), Eigen::Vector3d(1.0, 2.0, 3.0));
}

}  // namespace
}  // namespace teleassist::rt_core
