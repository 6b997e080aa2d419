// The `devices` section: shipped values, defaults, overriding, round trip, every error path.
#include "teleassist/config/devices.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "config_test_support.hpp"
#include "teleassist/config/loader.hpp"

namespace teleassist::config {
namespace {

using test::shipped_config;
using test::TempDir;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::vector<std::string> inline_errors(const std::string& text) {
  try {
    (void)load_configuration_from_string(text, "inline.yaml");
  } catch (const ConfigErrors& e) {
    std::vector<std::string> out;
    for (const auto& error : e.errors()) out.emplace_back(error.what());
    return out;
  }
  return {};
}

Configuration load_inline(const std::string& text) {
  return load_configuration_from_string(text, "inline.yaml");
}

constexpr char kHead[] = "scenario: {name: hard_drive}\n";

TEST(ConfigDevices, DefaultIsThePandaPair) {
  const Configuration c;
  EXPECT_EQ(c.devices.master, franka_panda());
  EXPECT_EQ(c.devices.slave, franka_panda());
  EXPECT_EQ(c.devices.gravity_m_per_s2, (std::array<double, 3>{0.0, 0.0, -9.81}));
  // A file without the section gets it.
  EXPECT_EQ(load_inline(kHead).devices, DevicesParameters{});
}

TEST(ConfigDevices, HardDriveShipsTwoPandas) {
  const Configuration c = load_configuration(shipped_config("hard_drive.yaml"));
  // The file spells out the built-in default exactly (π/2 written to 17 digits).
  EXPECT_EQ(c.devices, DevicesParameters{});
  const DeviceParameters& m = c.devices.master;
  EXPECT_EQ(m.kinematics.convention, DhConvention::modified);
  ASSERT_EQ(m.kinematics.joints.size(), 7u);
  const std::vector<double> a = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const std::vector<double> d = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const std::vector<double> lower = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  const std::vector<double> upper = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  const std::vector<double> velocity = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
  for (std::size_t i = 0; i < 7; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(m.kinematics.joints[i].type, JointType::revolute);
    EXPECT_EQ(m.kinematics.joints[i].a_m, a[i]);
    EXPECT_EQ(m.kinematics.joints[i].d_m, d[i]);
    EXPECT_EQ(m.kinematics.joints[i].lower, lower[i]);
    EXPECT_EQ(m.kinematics.joints[i].upper, upper[i]);
    EXPECT_EQ(m.kinematics.joints[i].max_velocity, velocity[i]);
  }
  EXPECT_EQ(m.kinematics.tool.position_m, (std::array<double, 3>{0, 0, 0.107}));
  EXPECT_EQ(m.home, (std::vector<double>{0, -0.785, 0, -2.356, 0, 1.571, 0.785}));
  EXPECT_EQ(c.devices.slave, m);
}

TEST(ConfigDevices, SlidingObjectShipsOnePrismaticAxis) {
  const Configuration c = load_configuration(shipped_config("sliding_object_1dof.yaml"));
  EXPECT_EQ(c.devices.master, prismatic_x_axis());
  EXPECT_EQ(c.devices.slave, prismatic_x_axis());
  const JointParameters& j = c.devices.master.kinematics.joints.at(0);
  EXPECT_EQ(c.devices.master.kinematics.joints.size(), 1u);
  EXPECT_EQ(j.type, JointType::prismatic);
  EXPECT_EQ(j.lower, -0.5);
  EXPECT_EQ(j.upper, 0.5);
  EXPECT_EQ(j.max_velocity, 1.0);
}

TEST(ConfigDevices, KeysOverrideTheDefaultDevice) {
  const Configuration c = load_inline(std::string(kHead) +
                                      "devices:\n"
                                      "  slave:\n"
                                      "    tool_load: {mass_kg: 2.5}\n"
                                      "    ik: {damping: 0.05}\n"
                                      "  gravity_m_per_s2: [-9.81, 0, 0]\n");
  EXPECT_EQ(c.devices.master, franka_panda());
  EXPECT_EQ(c.devices.slave.tool_load.mass_kg, 2.5);
  EXPECT_EQ(c.devices.slave.tool_load.com_m, franka_panda().tool_load.com_m);
  EXPECT_EQ(c.devices.slave.ik.damping, 0.05);
  EXPECT_EQ(c.devices.slave.kinematics, franka_panda().kinematics);
  EXPECT_EQ(c.devices.gravity_m_per_s2, (std::array<double, 3>{-9.81, 0, 0}));
}

TEST(ConfigDevices, NewJointsResetHomeAndPostureToTheNearestToZero) {
  const Configuration c = load_inline(std::string(kHead) +
                                      "devices:\n"
                                      "  master:\n"
                                      "    kinematics:\n"
                                      "      convention: standard\n"
                                      "      joints:\n"
                                      "        - {type: revolute, a_m: 0.5, lower: 0.2, upper: 1, "
                                      "max_velocity: 1}\n"
                                      "        - {type: prismatic, lower: -0.3, upper: 0.3, "
                                      "max_velocity: 0.5}\n");
  const DeviceParameters& m = c.devices.master;
  EXPECT_EQ(m.kinematics.convention, DhConvention::standard);
  ASSERT_EQ(m.kinematics.joints.size(), 2u);
  EXPECT_EQ(m.kinematics.joints[0].a_m, 0.5);
  EXPECT_EQ(m.kinematics.joints[1].type, JointType::prismatic);
  EXPECT_EQ(m.kinematics.joints[1].d_m, 0.0);  // DH entries default to 0
  EXPECT_EQ(m.home, (std::vector<double>{0.2, 0.0}));
  EXPECT_EQ(m.ik.posture, m.home);
  // A home given without a posture is also the posture.
  const Configuration h =
      load_inline(std::string(kHead) + "devices: {slave: {home: [0.1, -0.5, 0, -2, 0, 1.5, 0]}}\n");
  EXPECT_EQ(h.devices.slave.home, (std::vector<double>{0.1, -0.5, 0, -2, 0, 1.5, 0}));
  EXPECT_EQ(h.devices.slave.ik.posture, h.devices.slave.home);
}

TEST(ConfigDevices, ToYamlRoundTripsNonDefaultDevices) {
  Configuration c;
  DeviceParameters& m = c.devices.master;
  m.kinematics.convention = DhConvention::standard;
  m.kinematics.base = {{0.1, -0.2, 0.30000000000000004}, {0.0, 0.5, -1.0}};
  m.kinematics.tool = {{0.0, 0.0, 0.2}, {3.0, 0.0, 0.0}};
  m.kinematics.joints = {
      {JointType::revolute, 0.1, 1.0 / 3.0, 0.2, -0.5, -3.0, 3.0, 1.5},
      {JointType::prismatic, 0.0, 0.0, 0.1, 0.0, -0.25, 0.75, 0.3},
  };
  m.sensor = {{0.0, 0.0, 0.05}, {0.0, 0.0, 0.7853981633974483}};
  m.tool_load = {1.25, {0.01, -0.02, 0.03}};
  m.ik = {0.1, 7, 1e-3, 2e-3, 0.5, 0.25, {0.5, 0.1}};
  m.home = {-1.0, 0.7};
  m.workspace_reference_m = {0.5, 0.25, -0.125};
  c.devices.slave = prismatic_x_axis();
  c.devices.gravity_m_per_s2 = {0.0, -9.80665, 0.0};
  TempDir dir;
  const std::string text = to_yaml(c);
  Configuration reloaded;
  try {
    reloaded = load_configuration(dir.write("resolved.yaml", text));
  } catch (const ConfigErrors& e) {
    FAIL() << e.what() << "\n" << text;
  }
  EXPECT_EQ(reloaded.devices, c.devices) << text;
  EXPECT_EQ(to_yaml(reloaded), text);
}

// --- errors: each names the file, the key path and what was expected -------------------------

TEST(ConfigDevices, JointCountIsOneToTen) {
  EXPECT_THAT(inline_errors(std::string(kHead) + "devices: {master: {kinematics: {joints: []}}}\n"),
              ElementsAre("inline.yaml:2:41: devices.master.kinematics.joints: expected a "
                          "sequence of 1 to 10 elements, got a sequence of 0 elements"));
  std::string eleven = "[";
  for (int i = 0; i < 11; ++i) {
    eleven += std::string(i ? ", " : "") + "{type: revolute, lower: -1, upper: 1, max_velocity: 1}";
  }
  eleven += "]";
  EXPECT_THAT(inline_errors(std::string(kHead) +
                            "devices: {master: {kinematics: {joints: " + eleven + "}}}\n"),
              ElementsAre(HasSubstr("devices.master.kinematics.joints: expected a sequence of 1 "
                                    "to 10 elements, got a sequence of 11 elements")));
}

TEST(ConfigDevices, JointFieldsAreCheckedAndLimitsRequired) {
  EXPECT_THAT(
      inline_errors(std::string(kHead) +
                    "devices:\n"
                    "  master:\n"
                    "    kinematics:\n"
                    "      joints:\n"
                    "        - {type: spherical, lower: -1, upper: 1, max_velocity: 1}\n"
                    "        - {type: revolute, a_m: .nan, alpha_rad: 20, lower: 1, upper: 1, "
                    "max_velocity: 0}\n"
                    "        - {type: revolute, upper: 1, max_velocity: 1, offset: 0}\n"
                    "        - [1, 2]\n"),
      ElementsAre(
          "inline.yaml:6:18: devices.master.kinematics.joints[0].type: expected revolute or "
          "prismatic, got 'spherical'",
          "inline.yaml:7:33: devices.master.kinematics.joints[1].a_m: expected a number in "
          "[-100, 100], got .nan",
          "inline.yaml:7:50: devices.master.kinematics.joints[1].alpha_rad: expected a number in "
          "[-10, 10], got 20",
          "inline.yaml:7:88: devices.master.kinematics.joints[1].max_velocity: expected a number "
          "in (0, 100], got 0",
          "inline.yaml:7:71: devices.master.kinematics.joints[1].upper: expected a number > lower "
          "(1), got 1",
          "inline.yaml:8:11: devices.master.kinematics.joints[2].lower: expected a number in "
          "[-100, 100], got nothing (required key is missing)",
          "inline.yaml:8:55: devices.master.kinematics.joints[2].offset: expected one of the keys "
          "type, a_m, alpha_rad, d_m, theta_rad, lower, upper, max_velocity, got unknown key "
          "'offset'",
          "inline.yaml:9:11: devices.master.kinematics.joints[3]: expected a map, got a sequence "
          "of 2 elements"));
}

TEST(ConfigDevices, ConventionAndPlacementsAreChecked) {
  EXPECT_THAT(inline_errors(std::string(kHead) +
                            "devices:\n"
                            "  slave:\n"
                            "    kinematics: {convention: craig, base: {position_m: [0, 0]}, "
                            "tool: {rpy_rad: [0, 0, .inf]}}\n"
                            "    sensor: {position: [0, 0, 0]}\n"),
              ElementsAre("inline.yaml:4:30: devices.slave.kinematics.convention: expected "
                          "standard or modified, got 'craig'",
                          "inline.yaml:4:56: devices.slave.kinematics.base.position_m: expected a "
                          "sequence of 3 numbers each in [-100, 100], got a sequence of 2 "
                          "elements",
                          "inline.yaml:4:88: devices.slave.kinematics.tool.rpy_rad[2]: expected a "
                          "number in [-10, 10], got .inf",
                          "inline.yaml:5:14: devices.slave.sensor.position: expected one of the "
                          "keys position_m, rpy_rad, got unknown key 'position' (did you mean "
                          "'position_m'?)"));
}

TEST(ConfigDevices, PerJointListsMatchTheJointCountAndLimits) {
  EXPECT_THAT(
      inline_errors(std::string(kHead) +
                    "devices:\n"
                    "  master:\n"
                    "    home: [0, 0, 0]\n"
                    "    ik: {posture: [0, -0.785, 0, 0.5, 0, 1.571, 0.785]}\n"),
      ElementsAre("inline.yaml:5:34: devices.master.ik.posture[3]: expected a number in [-3.0718, "
                  "-0.0698] (the limits of joint 3), got 0.5",
                  "inline.yaml:4:11: devices.master.home: expected a sequence of 7 numbers each "
                  "in [-100, 100], got a sequence of 3 elements"));
  // With a new chain of one joint, the lists must have one entry.
  EXPECT_THAT(inline_errors(std::string(kHead) +
                            "devices:\n"
                            "  master:\n"
                            "    kinematics: {joints: [{type: prismatic, lower: -0.5, upper: 0.5, "
                            "max_velocity: 1}]}\n"
                            "    home: [0.7]\n"
                            "    ik: {posture: [0, 0]}\n"),
              ElementsAre("inline.yaml:6:19: devices.master.ik.posture: expected a sequence of 1 "
                          "numbers each in [-100, 100], got a sequence of 2 elements",
                          "inline.yaml:5:12: devices.master.home[0]: expected a number in [-0.5, "
                          "0.5] (the limits of joint 0), got 0.7"));
}

TEST(ConfigDevices, BadJointsSuppressThePerJointChecks) {
  // The chain is unusable, so home and posture cannot be checked against it: only the joint's
  // own error is reported.
  EXPECT_THAT(inline_errors(std::string(kHead) +
                            "devices:\n"
                            "  master:\n"
                            "    kinematics: {joints: [{type: revolute, lower: 2, upper: 1, "
                            "max_velocity: 1}]}\n"
                            "    home: [5, 5]\n"
                            "    ik: {posture: [5]}\n"),
              ElementsAre("inline.yaml:4:61: devices.master.kinematics.joints[0].upper: expected "
                          "a number > lower (2), got 1"));
}

TEST(ConfigDevices, ToolLoadIkAndGravityRanges) {
  EXPECT_THAT(
      inline_errors(std::string(kHead) +
                    "devices:\n"
                    "  master:\n"
                    "    tool_load: {mass_kg: -1, com_m: [0, 0, 200]}\n"
                    "    ik: {damping: 0, max_iterations: 0, tolerance_m: 0, tolerance_rad: 2, "
                    "max_step: -1, posture_gain: 1.5}\n"
                    "    workspace_reference_m: [0, 0]\n"
                    "  gravity_m_per_s2: [0, 0, 1000]\n"
                    "  tripod: {}\n"),
      ElementsAre(
          "inline.yaml:4:26: devices.master.tool_load.mass_kg: expected a number in [0, 1000], "
          "got -1",
          "inline.yaml:4:44: devices.master.tool_load.com_m[2]: expected a number in [-100, 100], "
          "got 200",
          "inline.yaml:5:19: devices.master.ik.damping: expected a number in (0, 10], got 0",
          "inline.yaml:5:38: devices.master.ik.max_iterations: expected an integer in [1, 10000], "
          "got 0",
          "inline.yaml:5:54: devices.master.ik.tolerance_m: expected a number in (0, 1], got 0",
          "inline.yaml:5:72: devices.master.ik.tolerance_rad: expected a number in (0, 1], got 2",
          "inline.yaml:5:85: devices.master.ik.max_step: expected a number in (0, 10], got -1",
          "inline.yaml:5:103: devices.master.ik.posture_gain: expected a number in [0, 1], got "
          "1.5",
          "inline.yaml:6:28: devices.master.workspace_reference_m: expected a sequence of 3 "
          "numbers each in [-100, 100], got a sequence of 2 elements",
          "inline.yaml:7:28: devices.gravity_m_per_s2[2]: expected a number in [-100, 100], got "
          "1000",
          "inline.yaml:8:3: devices.tripod: expected one of the keys master, slave, "
          "gravity_m_per_s2, got unknown key 'tripod'"));
}

TEST(ConfigDevices, ErrorInAFileNamesTheFileLineAndColumn) {
  TempDir dir;
  const auto file = dir.write(
      "bad.yaml", std::string(kHead) + "devices:\n  master:\n    home: [9, 0, 0, -1, 0, 1, 0]\n");
  const ConfigErrors errors = test::load_errors(file);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(std::string(errors.errors()[0].what()),
            file.string() +
                ":4:12: devices.master.home[0]: expected a number in [-2.8973, 2.8973] (the "
                "limits of joint 0), got 9");
}

}  // namespace
}  // namespace teleassist::config
