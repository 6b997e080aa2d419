// Every shipped configuration starts inside its safety workspace: the tool of each device at its
// home posture (forward kinematics) lies in the configured box or sphere, so the supervisor does
// not latch a `workspace` stop on the first cycle.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <string>

#include "teleassist/config/loader.hpp"
#include "teleassist/rt_core/kinematics.hpp"

namespace teleassist::rt_core {
namespace {

bool inside(const config::WorkspaceParameters& w, const Eigen::Vector3d& p) {
  const Eigen::Vector3d c(w.center_m[0], w.center_m[1], w.center_m[2]);
  if (w.shape == config::WorkspaceShape::sphere) return (p - c).norm() <= w.radius_m;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(p[i] - c[i]) > w.half_extent_m[static_cast<std::size_t>(i)]) return false;
  }
  return true;
}

class ShippedWorkspace : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedWorkspace, HomePosesAreInsideTheWorkspace) {
  const auto c =
      config::load_configuration(std::string(TELEASSIST_SOURCE_DIR) + "/config/" + GetParam());
  const struct {
    const char* name;
    const config::DeviceParameters& device;
    const config::WorkspaceParameters& workspace;
  } devices[] = {{"master", c.devices.master, c.safety.master_workspace},
                 {"slave", c.devices.slave, c.safety.slave_workspace}};
  for (const auto& d : devices) {
    const SerialChain chain(d.device);
    JointVector q(static_cast<Eigen::Index>(d.device.home.size()));
    for (std::size_t i = 0; i < d.device.home.size(); ++i) {
      q[static_cast<Eigen::Index>(i)] = d.device.home[i];
    }
    KinematicsData data;
    ASSERT_TRUE(forward_kinematics(chain, q, data)) << d.name;
    const Eigen::Vector3d p = data.tool.translation();
    EXPECT_TRUE(inside(d.workspace, p)) << GetParam() << ": " << d.name << " tool at home ("
                                        << p.transpose() << ") is outside the safety workspace";
  }
}

INSTANTIATE_TEST_SUITE_P(Configs, ShippedWorkspace,
                         ::testing::Values("hard_drive.yaml", "sliding_object_1dof.yaml"));

}  // namespace
}  // namespace teleassist::rt_core
