#pragma once
// Shared by the kinematics and gravity tests: chains written out independently of the library
// (elementary rotations and translations multiplied in the order of each DH convention), random
// configurations and random chains.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <numbers>
#include <random>
#include <vector>

#include "teleassist/config/devices.hpp"
#include "teleassist/rt_core/kinematics.hpp"

namespace teleassist::rt_core::test {

inline Eigen::Isometry3d rot_x(double angle) {
  return Eigen::Isometry3d(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()));
}
inline Eigen::Isometry3d rot_z(double angle) {
  return Eigen::Isometry3d(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
}
inline Eigen::Isometry3d trans_x(double distance) {
  return Eigen::Isometry3d(Eigen::Translation3d(distance, 0.0, 0.0));
}
inline Eigen::Isometry3d trans_z(double distance) {
  return Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, distance));
}

// The tool frame of `chain` at q as the product of elementary transforms (independent of
// rt_core::dh_transform and forward_kinematics).
inline Eigen::Isometry3d reference_tool_pose(const SerialChain& chain, const JointVector& q) {
  Eigen::Isometry3d t = chain.base();
  for (int i = 0; i < chain.dof(); ++i) {
    const Joint& j = chain.joint(i);
    const bool revolute = j.type == JointType::revolute;
    const double theta = j.theta_rad + (revolute ? q(i) : 0.0);
    const double d = j.d_m + (revolute ? 0.0 : q(i));
    if (chain.convention() == DhConvention::standard) {
      t = t * rot_z(theta) * trans_z(d) * trans_x(j.a_m) * rot_x(j.alpha_rad);
    } else {
      t = t * rot_x(j.alpha_rad) * trans_x(j.a_m) * rot_z(theta) * trans_z(d);
    }
  }
  return t * chain.tool();
}

inline JointVector random_within_limits(const SerialChain& chain, std::mt19937_64& rng,
                                        double margin = 0.0) {
  JointVector q(chain.dof());
  for (int i = 0; i < chain.dof(); ++i) {
    const double lo = chain.lower_limits()(i);
    const double hi = chain.upper_limits()(i);
    const double m = margin * (hi - lo);
    q(i) = std::uniform_real_distribution<double>(lo + m, hi - m)(rng);
  }
  return q;
}

inline Eigen::Isometry3d random_placement(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  config::FramePlacement p;
  p.position_m = {0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)};
  p.rpy_rad = {3.0 * u(rng), 1.5 * u(rng), 3.0 * u(rng)};
  return to_isometry(p);
}

// A random chain of `dof` joints (every `prismatic_every`-th one prismatic, 0 = none) with
// random DH parameters, offsets, base, tool and sensor transforms.
inline SerialChain random_chain(DhConvention convention, int dof, int prismatic_every,
                                std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Joint> joints;
  for (int i = 0; i < dof; ++i) {
    Joint j;
    j.type = prismatic_every > 0 && i % prismatic_every == prismatic_every - 1
                 ? JointType::prismatic
                 : JointType::revolute;
    j.a_m = 0.4 * u(rng);
    j.alpha_rad = std::numbers::pi * u(rng);
    j.d_m = 0.4 * u(rng);
    j.theta_rad = std::numbers::pi * u(rng);
    j.lower = j.type == JointType::revolute ? -2.5 : -0.3;
    j.upper = j.type == JointType::revolute ? 2.5 : 0.3;
    j.max_velocity = 1.0;
    joints.push_back(j);
  }
  return SerialChain(convention, joints, random_placement(rng), random_placement(rng),
                     random_placement(rng));
}

inline SerialChain panda() {
  return SerialChain(config::franka_panda());
}

inline JointVector panda_home() {
  const auto home = config::franka_panda().home;
  return Eigen::Map<const Eigen::VectorXd>(home.data(), static_cast<Eigen::Index>(home.size()));
}

}  // namespace teleassist::rt_core::test
