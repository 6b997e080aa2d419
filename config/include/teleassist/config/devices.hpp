#pragma once
// The two devices of the teleoperator (master and slave, DESIGN §1, §4): serial kinematic chain
// from DH parameters, F/T sensor placement, tool load for gravity compensation, IK parameters,
// home posture. Plain data, SI units; ranges are checked by the `devices` section of the loader
// (section_devices.cpp) and listed in docs/configuration.md; conventions in docs/kinematics.md.
//
// Frames: base (the device's world frame, gravity is expressed in it) → `kinematics.base` → DH
// frame 0 → joints 1..n → `kinematics.tool` → tool frame (flange or TCP, the controlled frame) →
// `sensor` → F/T sensor frame (the tool load's centre of mass is given in it).

#include <array>
#include <cstddef>
#include <string_view>
#include <vector>

#include "teleassist/config/enum_names.hpp"

namespace teleassist::config {

// Largest number of joints of one chain (fixed capacity of the RT kinematics).
inline constexpr std::size_t kMaxJoints = 10;

// standard: T_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i) (Denavit–Hartenberg);
// modified: T_i = Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i) (Craig), the convention of Franka's
// published Panda table. In both, row i of the table holds the parameters of T_i.
enum class DhConvention { standard, modified };
inline constexpr EnumName<DhConvention> kDhConventionNames[] = {
    {DhConvention::standard, "standard"},
    {DhConvention::modified, "modified"},
};

enum class JointType { revolute, prismatic };
inline constexpr EnumName<JointType> kJointTypeNames[] = {
    {JointType::revolute, "revolute"},
    {JointType::prismatic, "prismatic"},
};

// A rigid transform: translation, then fixed-axis roll-pitch-yaw, R = Rz(yaw) Ry(pitch) Rx(roll)
// (the URDF convention).
struct FramePlacement {
  std::array<double, 3> position_m{0.0, 0.0, 0.0};  // each [-100, 100]
  std::array<double, 3> rpy_rad{0.0, 0.0, 0.0};     // each [-10, 10]
  friend bool operator==(const FramePlacement&, const FramePlacement&) = default;
};

// One row of the DH table. The joint variable q adds to theta_rad (revolute) or d_m (prismatic),
// so theta_rad / d_m are the joint offsets.
struct JointParameters {
  JointType type = JointType::revolute;
  double a_m = 0.0;           // link length; [-100, 100]
  double alpha_rad = 0.0;     // link twist; [-10, 10]
  double d_m = 0.0;           // link offset; [-100, 100]
  double theta_rad = 0.0;     // joint angle offset; [-10, 10]
  double lower = -1.0;        // joint limit, rad (revolute) or m (prismatic); [-100, 100], < upper
  double upper = 1.0;         // joint limit, rad or m; [-100, 100]
  double max_velocity = 1.0;  // rad/s or m/s; (0, 100]
  friend bool operator==(const JointParameters&, const JointParameters&) = default;
};

struct KinematicsParameters {
  DhConvention convention = DhConvention::modified;
  FramePlacement base;                  // DH frame 0 in the device's base frame
  FramePlacement tool;                  // tool frame in the frame of the last joint
  std::vector<JointParameters> joints;  // 1 to kMaxJoints
  friend bool operator==(const KinematicsParameters&, const KinematicsParameters&) = default;
};

// Mass carried by the F/T sensor (gripper and the part of the sensor beyond its measuring
// plane); its weight is removed from the readings before use (DESIGN §3.2).
struct ToolLoadParameters {
  double mass_kg = 0.0;                        // [0, 1000]
  std::array<double, 3> com_m{0.0, 0.0, 0.0};  // centre of mass in the sensor frame; [-100, 100]
  friend bool operator==(const ToolLoadParameters&, const ToolLoadParameters&) = default;
};

// Damped-least-squares IK (docs/kinematics.md): Δq = Jᵀ(JJᵀ + λ²I)⁻¹e + N·k·(q_posture − q).
struct IkParameters {
  double damping = 0.01;        // λ (m or rad, like the task error); (0, 10]
  int max_iterations = 100;     // per solve; [1, 10000]
  double tolerance_m = 1e-5;    // position error to stop; (0, 1]
  double tolerance_rad = 1e-4;  // orientation error to stop; (0, 1]
  double max_step = 0.2;        // largest joint change per iteration, rad or m; (0, 10]
  // k of the null-space posture term, applied once per solve: in the 1 kHz loop a first-order
  // pull toward the posture with a time constant of 1/(k·1000) s (1 s); [0, 1].
  double posture_gain = 0.001;
  std::vector<double> posture;  // per joint, within the joint limits
  friend bool operator==(const IkParameters&, const IkParameters&) = default;
};

struct DeviceParameters {
  KinematicsParameters kinematics;
  FramePlacement sensor;  // F/T sensor frame in the tool frame
  ToolLoadParameters tool_load;
  IkParameters ik;
  std::vector<double> home;  // per joint, within the joint limits
  // Origin of |x_m| for the feature extraction (DESIGN §3.4), in the base frame.
  std::array<double, 3> workspace_reference_m{0.0, 0.0, 0.0};  // each [-100, 100]
  friend bool operator==(const DeviceParameters&, const DeviceParameters&) = default;
};

// Franka Emika Panda, modified DH from Franka's documentation (docs/kinematics.md), with the
// flange (d = 0.107 m) as tool frame, a JR3 at the flange and a 0.73 kg Franka Hand.
DeviceParameters franka_panda();
// One prismatic joint along the base x axis, ±0.5 m, 1 m/s (the 1-DOF sliding object [OIR]).
DeviceParameters prismatic_x_axis();

struct DevicesParameters {
  DeviceParameters master = franka_panda();
  DeviceParameters slave = franka_panda();
  // In each device's base frame; m/s².
  std::array<double, 3> gravity_m_per_s2{0.0, 0.0, -9.81};  // each [-100, 100]
  friend bool operator==(const DevicesParameters&, const DevicesParameters&) = default;
};

[[nodiscard]] constexpr std::string_view to_string(DhConvention v) noexcept {
  return enum_name<DhConvention>(kDhConventionNames, v);
}
[[nodiscard]] constexpr std::string_view to_string(JointType v) noexcept {
  return enum_name<JointType>(kJointTypeNames, v);
}

}  // namespace teleassist::config
