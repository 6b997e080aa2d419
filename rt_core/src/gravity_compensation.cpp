// Gravity compensation of F/T readings (gravity_compensation.hpp).
#include "teleassist/rt_core/gravity_compensation.hpp"

#include <cmath>
#include <stdexcept>

namespace teleassist::rt_core {

GravityCompensation::GravityCompensation(double mass_kg, const Eigen::Vector3d& com_sensor_m,
                                         const Eigen::Vector3d& gravity_base_m_per_s2,
                                         const Wrench& bias)
    : mass_kg_(mass_kg), com_m_(com_sensor_m), gravity_(gravity_base_m_per_s2), bias_(bias) {
  if (!std::isfinite(mass_kg) || mass_kg < 0.0) {
    throw std::invalid_argument("GravityCompensation: mass must be finite and >= 0");
  }
  if (!com_sensor_m.allFinite() || !gravity_base_m_per_s2.allFinite() || !bias.allFinite()) {
    throw std::invalid_argument(
        "GravityCompensation: centre of mass, gravity and bias must be finite");
  }
}

GravityCompensation::GravityCompensation(const config::ToolLoadParameters& load,
                                         const std::array<double, 3>& gravity_base_m_per_s2)
    : GravityCompensation(load.mass_kg,
                          Eigen::Vector3d(load.com_m[0], load.com_m[1], load.com_m[2]),
                          Eigen::Vector3d(gravity_base_m_per_s2[0], gravity_base_m_per_s2[1],
                                          gravity_base_m_per_s2[2])) {}

Wrench GravityCompensation::load_wrench(const Eigen::Matrix3d& sensor_orientation) const noexcept {
  // The weight m·g expressed in the sensor axes, and its moment about the sensor origin.
  const Eigen::Vector3d force = mass_kg_ * (sensor_orientation.transpose() * gravity_);
  Wrench w;
  w.head<3>() = force;
  w.tail<3>() = com_m_.cross(force);
  return w;
}

Wrench GravityCompensation::compensate(const Wrench& measured,
                                       const Eigen::Matrix3d& sensor_orientation) const noexcept {
  return measured - bias_ - load_wrench(sensor_orientation);
}

bool GravityCompensation::set_bias_from_unloaded(
    const Wrench& measured, const Eigen::Matrix3d& sensor_orientation) noexcept {
  if (!measured.allFinite() || !sensor_orientation.allFinite()) return false;
  bias_ = measured - load_wrench(sensor_orientation);
  return true;
}

Wrench wrench_in_base(const Wrench& sensor_wrench,
                      const Eigen::Matrix3d& sensor_orientation) noexcept {
  Wrench w;
  w.head<3>() = sensor_orientation * sensor_wrench.head<3>();
  w.tail<3>() = sensor_orientation * sensor_wrench.tail<3>();
  return w;
}

Wrench wrench_in_base(const Wrench& sensor_wrench, const Eigen::Isometry3d& sensor_pose,
                      const Eigen::Vector3d& point_base) noexcept {
  Wrench w = wrench_in_base(sensor_wrench, sensor_pose.linear());
  w.tail<3>() += (sensor_pose.translation() - point_base).cross(w.head<3>());
  return w;
}

}  // namespace teleassist::rt_core
