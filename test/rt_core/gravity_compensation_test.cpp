// Gravity compensation of F/T readings: synthesised readings of a known tool load at many
// sensor orientations compensate to zero, an external wrench comes back exactly, the bias is
// removed and can be recovered from an unloaded reading, wrenches re-expressed in the base frame.
#include "teleassist/rt_core/gravity_compensation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "kinematics_test_support.hpp"
#include "teleassist/config/devices.hpp"
#include "teleassist/rt_core/kinematics.hpp"

namespace teleassist::rt_core {
namespace {

constexpr double kG = 9.81;

Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

// The reading of a sensor carrying `mass` at `com` (sensor frame), oriented R in the base frame,
// written out component by component: the weight (0, 0, −m g) in base axes is rotated into the
// sensor axes, its moment about the sensor origin is r × F.
Wrench synthesised_reading(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& r) {
  const Eigen::Vector3d weight_base(0.0, 0.0, -mass * kG);
  Eigen::Vector3d f;
  for (int i = 0; i < 3; ++i)
    f(i) =
        r(0, i) * weight_base(0) + r(1, i) * weight_base(1) + r(2, i) * weight_base(2);  // (Rᵀ w)_i
  const Eigen::Vector3d m(com.y() * f.z() - com.z() * f.y(), com.z() * f.x() - com.x() * f.z(),
                          com.x() * f.y() - com.y() * f.x());
  Wrench w;
  w << f, m;
  return w;
}

std::vector<Eigen::Matrix3d> orientations() {
  std::vector<Eigen::Matrix3d> rs;
  rs.push_back(Eigen::Matrix3d::Identity());
  // Upside down, on each side, and tilted.
  rs.push_back(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix());
  rs.push_back(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix());
  rs.push_back(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix());
  rs.push_back(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix());
  std::mt19937_64 rng(31);
  for (int i = 0; i < 50; ++i) rs.push_back(random_rotation(rng));
  return rs;
}

TEST(GravityCompensation, ToolHangingBelowTheSensorReadsItsWeight) {
  // Sensor upright (axes = base axes), 2 kg with the centre of mass 0.1 m along sensor x: the
  // sensor reads 2·9.81 N downward and the moment r × F = (0.1, 0, 0) × (0, 0, −19.62) =
  // (0, 1.962, 0).
  const GravityCompensation g(2.0, Eigen::Vector3d(0.1, 0.0, 0.0));
  const Wrench w = g.load_wrench(Eigen::Matrix3d::Identity());
  Wrench expected;
  expected << 0.0, 0.0, -19.62, 0.0, 1.962, 0.0;
  EXPECT_LT((w - expected).norm(), 1e-12) << w.transpose();
}

TEST(GravityCompensation, KnownToolLoadCompensatesToZeroAtEveryOrientation) {
  const double mass = 0.9;
  const Eigen::Vector3d com(-0.01, 0.02, 0.04);
  const GravityCompensation g(mass, com);
  for (const auto& r : orientations()) {
    const Wrench reading = synthesised_reading(mass, com, r);
    EXPECT_LT(g.compensate(reading, r).norm(), 1e-12) << r;
    EXPECT_LT((g.load_wrench(r) - reading).norm(), 1e-12);
  }
}

TEST(GravityCompensation, ExternalWrenchComesBackExactly) {
  const double mass = 1.3;
  const Eigen::Vector3d com(0.05, -0.02, 0.08);
  Wrench bias;
  bias << 0.5, -1.0, 2.0, 0.01, -0.02, 0.03;
  const GravityCompensation g(mass, com, Eigen::Vector3d(0, 0, -kG), bias);
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  for (const auto& r : orientations()) {
    Wrench external;
    for (int i = 0; i < 6; ++i) external(i) = u(rng);
    const Wrench reading = synthesised_reading(mass, com, r) + external + bias;
    EXPECT_LT((g.compensate(reading, r) - external).norm(), 1e-12);
  }
}

TEST(GravityCompensation, OrientationFromPandaForwardKinematics) {
  // The chain the controller uses: the sensor orientation comes from FK, the reading is made
  // from the independently multiplied DH product.
  const config::DeviceParameters device = config::franka_panda();
  const SerialChain chain(device);
  const GravityCompensation g(device.tool_load, config::DevicesParameters{}.gravity_m_per_s2);
  const Eigen::Vector3d com(device.tool_load.com_m[0], device.tool_load.com_m[1],
                            device.tool_load.com_m[2]);
  std::mt19937_64 rng(33);
  KinematicsData data;
  for (int trial = 0; trial < 30; ++trial) {
    const JointVector q = test::random_within_limits(chain, rng);
    ASSERT_TRUE(forward_kinematics(chain, q, data));
    const Eigen::Matrix3d r = (test::reference_tool_pose(chain, q) * chain.sensor()).linear();
    const Wrench reading = synthesised_reading(device.tool_load.mass_kg, com, r);
    EXPECT_LT(g.compensate(reading, data.sensor.linear()).norm(), 1e-10);
  }
}

TEST(GravityCompensation, ConfigurableGravityVector) {
  // A wall-mounted base: gravity along base −x.
  const GravityCompensation g(1.0, Eigen::Vector3d(0, 0, 0.1), Eigen::Vector3d(-kG, 0, 0));
  const Wrench w = g.load_wrench(Eigen::Matrix3d::Identity());
  Wrench expected;
  // F = (−9.81, 0, 0), M = (0, 0, 0.1) × F = (0, −0.981, 0).
  expected << -kG, 0, 0, 0, -0.981, 0;
  EXPECT_LT((w - expected).norm(), 1e-12) << w.transpose();
}

TEST(GravityCompensation, BiasFromAnUnloadedReading) {
  // A JR3 zeroed with the tool attached at orientation R0 reads −w_load(R0) + w_load(R) later;
  // taking the bias from an unloaded reading at R0 recovers it.
  const double mass = 0.9;
  const Eigen::Vector3d com(-0.01, 0.0, 0.04);
  GravityCompensation g(mass, com);
  const Eigen::Matrix3d r0 = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Wrench zeroed_offset = -synthesised_reading(mass, com, r0);
  ASSERT_TRUE(g.set_bias_from_unloaded(Wrench::Zero(), r0));
  EXPECT_LT((g.bias() - zeroed_offset).norm(), 1e-12);
  for (const auto& r : orientations()) {
    const Wrench reading = synthesised_reading(mass, com, r) + zeroed_offset;
    EXPECT_LT(g.compensate(reading, r).norm(), 1e-12);
  }
  Wrench nan = Wrench::Zero();
  nan(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(g.set_bias_from_unloaded(nan, r0));
  EXPECT_LT((g.bias() - zeroed_offset).norm(), 1e-12);  // kept
  Wrench bias;
  bias << 1, 2, 3, 4, 5, 6;
  g.set_bias(bias);
  EXPECT_EQ(g.bias(), bias);
  EXPECT_EQ(g.compensate(bias, Eigen::Matrix3d::Identity()),
            -g.load_wrench(Eigen::Matrix3d::Identity()));
}

TEST(GravityCompensation, WrenchInBaseFrame) {
  // Sensor yawed by 90° (sensor x = base y), 0.5 m above the base origin.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0, 0, 0.5);
  Wrench w;
  w << 10, 0, 0, 0, 0, 1;  // 10 N along sensor x, 1 N·m about sensor z
  const Wrench base = wrench_in_base(w, pose.linear());
  Wrench expected;
  expected << 0, 10, 0, 0, 0, 1;
  EXPECT_LT((base - expected).norm(), 1e-12) << base.transpose();
  // About the base origin: m = m_o + (o − p) × f = (0, 0, 1) + (0, 0, 0.5) × (0, 10, 0)
  //                                             = (0, 0, 1) + (−5, 0, 0).
  const Wrench about_origin = wrench_in_base(w, pose, Eigen::Vector3d::Zero());
  expected << 0, 10, 0, -5, 0, 1;
  EXPECT_LT((about_origin - expected).norm(), 1e-12) << about_origin.transpose();
}

TEST(GravityCompensation, RejectsBadParameters) {
  EXPECT_THROW(GravityCompensation(-0.1, Eigen::Vector3d::Zero()), std::invalid_argument);
  EXPECT_THROW(
      GravityCompensation(std::numeric_limits<double>::quiet_NaN(), Eigen::Vector3d::Zero()),
      std::invalid_argument);
  EXPECT_THROW(
      GravityCompensation(1.0, Eigen::Vector3d(0, std::numeric_limits<double>::infinity(), 0)),
      std::invalid_argument);
  EXPECT_NO_THROW(GravityCompensation(0.0, Eigen::Vector3d::Zero()));
}

}  // namespace
}  // namespace teleassist::rt_core
