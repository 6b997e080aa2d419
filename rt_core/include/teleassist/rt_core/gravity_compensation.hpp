#pragma once
// Gravity compensation of F/T sensor readings [DESIGN §3.2, §4]: removes the sensor bias, the
// weight of the tool load (gripper and the part of the sensor beyond its measuring plane) and
// the moment of that weight about the sensor origin, so that what remains is the wrench the
// operator or the environment applies to the tool (docs/kinematics.md).
//
// Model, in the sensor frame S with orientation R = R_base_S from forward kinematics:
//   w_measured = w_external + w_load(R) + bias
//   w_load(R)  = (F, c × F),  F = m · Rᵀ g   (g in the base frame, c the centre of mass in S)
// The sensor reads the force the tool exerts on it, so a tool hanging below it in free space
// reads +m·g (downwards in the base frame).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "teleassist/config/devices.hpp"

namespace teleassist::rt_core {

// Force (N, rows 0–2) then moment (N·m, rows 3–5).
using Wrench = Eigen::Matrix<double, 6, 1>;

class GravityCompensation {
 public:
  // Non-RT. Throws std::invalid_argument on a negative or non-finite mass, or a non-finite
  // centre of mass, gravity or bias.
  GravityCompensation(double mass_kg, const Eigen::Vector3d& com_sensor_m,
                      const Eigen::Vector3d& gravity_base_m_per_s2 = Eigen::Vector3d(0.0, 0.0,
                                                                                     -9.81),
                      const Wrench& bias = Wrench::Zero());
  // From the `devices` config section (tool_load of one device and the shared gravity vector).
  GravityCompensation(const config::ToolLoadParameters& load,
                      const std::array<double, 3>& gravity_base_m_per_s2);

  // The reading the tool load alone produces at sensor orientation R (base ← sensor). RT-safe.
  [[nodiscard]] Wrench load_wrench(const Eigen::Matrix3d& sensor_orientation) const noexcept;
  // w_measured − bias − w_load(R), in the sensor frame. RT-safe.
  [[nodiscard]] Wrench compensate(const Wrench& measured,
                                  const Eigen::Matrix3d& sensor_orientation) const noexcept;

  // The offset to subtract from every reading. RT-safe.
  void set_bias(const Wrench& bias) noexcept { bias_ = bias; }
  // Takes the bias from a reading with no external load at orientation R: bias = w − w_load(R).
  // (A sensor zeroed with the tool attached reads −w_load at the zeroing pose; this recovers
  // it.) Returns false and keeps the bias when the reading is not finite. RT-safe.
  bool set_bias_from_unloaded(const Wrench& measured,
                              const Eigen::Matrix3d& sensor_orientation) noexcept;

  [[nodiscard]] const Wrench& bias() const noexcept { return bias_; }
  [[nodiscard]] double mass_kg() const noexcept { return mass_kg_; }
  [[nodiscard]] const Eigen::Vector3d& com_sensor_m() const noexcept { return com_m_; }
  [[nodiscard]] const Eigen::Vector3d& gravity_base_m_per_s2() const noexcept { return gravity_; }

 private:
  double mass_kg_;
  Eigen::Vector3d com_m_;
  Eigen::Vector3d gravity_;
  Wrench bias_;
};

// A sensor-frame wrench with its axes rotated into the base frame; the moment stays about the
// sensor origin. RT-safe.
[[nodiscard]] Wrench wrench_in_base(const Wrench& sensor_wrench,
                                    const Eigen::Matrix3d& sensor_orientation) noexcept;
// The same wrench in base axes with the moment taken about `point_base` (e.g. the tool
// origin): m_p = m_o + (o − p) × f, o the sensor origin. RT-safe.
[[nodiscard]] Wrench wrench_in_base(const Wrench& sensor_wrench,
                                    const Eigen::Isometry3d& sensor_pose,
                                    const Eigen::Vector3d& point_base) noexcept;

}  // namespace teleassist::rt_core
