// Default devices (devices.hpp): the Franka Emika Panda and the 1-DOF prismatic axis.
#include "teleassist/config/devices.hpp"

#include <numbers>

namespace teleassist::config {

DeviceParameters franka_panda() {
  constexpr double kHalfPi = std::numbers::pi / 2.0;
  DeviceParameters device;
  KinematicsParameters& k = device.kinematics;
  // Franka Control Interface documentation, "Robot and interface specifications": modified
  // (Craig) DH parameters, joint position limits and joint velocity limits of the Panda.
  k.convention = DhConvention::modified;
  using J = JointParameters;
  constexpr auto R = JointType::revolute;
  k.joints = {
      J{R, 0.0, 0.0, 0.333, 0.0, -2.8973, 2.8973, 2.175},
      J{R, 0.0, -kHalfPi, 0.0, 0.0, -1.7628, 1.7628, 2.175},
      J{R, 0.0, kHalfPi, 0.316, 0.0, -2.8973, 2.8973, 2.175},
      J{R, 0.0825, kHalfPi, 0.0, 0.0, -3.0718, -0.0698, 2.175},
      J{R, -0.0825, -kHalfPi, 0.384, 0.0, -2.8973, 2.8973, 2.61},
      J{R, 0.0, kHalfPi, 0.0, 0.0, -0.0175, 3.7525, 2.61},
      J{R, 0.088, kHalfPi, 0.0, 0.0, -2.8973, 2.8973, 2.61},
  };
  // Flange frame F: d = 0.107 m along z of frame 7 (Franka's table).
  k.tool.position_m = {0.0, 0.0, 0.107};
  // JR3 measuring plane assumed 20 mm above the flange, axes aligned with the flange.
  device.sensor.position_m = {0.0, 0.0, 0.02};
  // Franka Hand (0.73 kg, centre of mass 3 cm along the flange z axis and 1 cm against x, as in
  // Franka's default end-effector settings) plus ~0.17 kg of JR3 beyond its measuring plane,
  // both mounted on the sensor; measure your own with the tool free in several orientations.
  device.tool_load.mass_kg = 0.9;
  device.tool_load.com_m = {-0.01, 0.0, 0.04};
  // The usual "ready" posture: elbow up, flange pointing down.
  device.home = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
  device.ik.posture = device.home;
  // Flange position at home (forward kinematics, rounded to mm).
  device.workspace_reference_m = {0.307, 0.0, 0.590};
  return device;
}

DeviceParameters prismatic_x_axis() {
  constexpr double kHalfPi = std::numbers::pi / 2.0;
  DeviceParameters device;
  KinematicsParameters& k = device.kinematics;
  k.convention = DhConvention::modified;
  // A prismatic joint moves along z of its DH frame: pitch DH frame 0 by +90° so that z points
  // along base x, and pitch the tool frame back so that tool and sensor axes are the base axes.
  k.base.rpy_rad = {0.0, kHalfPi, 0.0};
  k.tool.rpy_rad = {0.0, -kHalfPi, 0.0};
  k.joints = {JointParameters{JointType::prismatic, 0.0, 0.0, 0.0, 0.0, -0.5, 0.5, 1.0}};
  // A 0.25 kg handle on the sensor; the axis is horizontal, so its weight acts along z only.
  device.tool_load.mass_kg = 0.25;
  device.tool_load.com_m = {0.0, 0.0, 0.03};
  device.home = {0.0};
  device.ik.posture = device.home;
  device.ik.posture_gain = 0.0;  // one joint, nothing to do in the null space
  device.workspace_reference_m = {0.0, 0.0, 0.0};
  return device;
}

}  // namespace teleassist::config
