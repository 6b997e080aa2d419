#pragma once
// A trivial plant around ControlCycle for the tests: the drives follow their targets exactly
// (position = last target, velocity = its difference quotient), the JR3s read the tool weight
// plus a scripted external force (human force on the master's tool, environment force on the
// slave's tool), everything fresh, deadman held, no faults. Tests edit `in` between cycles to
// script labels, grasp and faults. Allocation-free after construction.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "teleassist/config/loader.hpp"
#include "teleassist/rt_core/control_cycle.hpp"
#include "teleassist/rt_core/gravity_compensation.hpp"
#include "teleassist/rt_core/kinematics.hpp"

namespace teleassist::rt_core::test_support {

inline config::Configuration load_config(const std::string& name) {
  return config::load_configuration(std::string(TELEASSIST_SOURCE_DIR) + "/config/" + name);
}

// config/hard_drive.yaml with a workspace box that contains the home pose. The shipped file (and
// the safety defaults it repeats) has a box of ±0.5 m around the base origin, but the Panda's
// flange at home is at (0.307, 0, 0.59): the supervisor would stop at start-up with `workspace`
// (reported, not fixed here: the shipped file must equal the defaults, a config-module decision).
inline config::Configuration hard_drive_config() {
  config::Configuration c = load_config("hard_drive.yaml");
  for (config::WorkspaceParameters* w : {&c.safety.master_workspace, &c.safety.slave_workspace}) {
    w->center_m = {0.4, 0.0, 0.5};
    w->half_extent_m = {0.4, 0.5, 0.45};
  }
  return c;
}

class TrivialPlant {
 public:
  explicit TrivialPlant(const config::Configuration& c)
      : period_ns_(static_cast<std::int64_t>(std::llround(1e9 * c.scenario.sample_period_s()))),
        period_s_(c.scenario.sample_period_s()),
        chains_{SerialChain(c.devices.master), SerialChain(c.devices.slave)},
        loads_{GravityCompensation(c.devices.master.tool_load, c.devices.gravity_m_per_s2),
               GravityCompensation(c.devices.slave.tool_load, c.devices.gravity_m_per_s2)} {
    const std::array<const config::DeviceParameters*, 2> devices{&c.devices.master,
                                                                 &c.devices.slave};
    for (std::size_t d = 0; d < 2; ++d) {
      const int n = chains_[d].dof();
      q_[d] = JointVector::Zero(n);
      for (int j = 0; j < n; ++j) q_[d][j] = devices[d]->home[static_cast<std::size_t>(j)];
      qd_[d] = JointVector::Zero(n);
    }
    in.operator_input.deadman_held = true;
    in.label.status = LabelStatus::fresh;
    fill();
  }

  // Fills `in` from the plant state and the scripted forces (call before every step).
  void fill() noexcept {
    in.time_ns = time_ns_;
    for (std::size_t d = 0; d < 2; ++d) {
      DeviceInput& dev = in.devices[d];
      for (int j = 0; j < chains_[d].dof(); ++j) {
        DriveInput& drive = dev.drives[static_cast<std::size_t>(j)];
        drive.position = q_[d][j];
        drive.velocity = qd_[d][j];
        drive.fresh = !drives_silent[d];
      }
      if (d == 0 && nan_master_joint) {
        dev.drives[static_cast<std::size_t>(std::min(3, chains_[0].dof() - 1))].position =
            std::nan("");
      }
      (void)forward_kinematics(chains_[d], q_[d], data_[d]);
      const Eigen::Matrix3d r = data_[d].sensor.linear();
      const Eigen::Vector3d external = d == 0 ? human_force : environment_force_on_tool;
      Wrench w = loads_[d].load_wrench(r);
      w.head<3>() += r.transpose() * external;  // applied at the sensor origin: no moment
      for (std::size_t k = 0; k < 6; ++k) dev.wrench[k] = w[static_cast<Eigen::Index>(k)];
      if (jr3_silent[d]) {
        dev.wrench_fresh = false;
        ++dev.wrench_cycles_since_fresh;
      } else {
        dev.wrench_fresh = true;
        dev.wrench_cycles_since_fresh = 0;
      }
    }
  }

  // The drives follow the targets exactly when they are valid and enabled (or ramping).
  void apply(const CycleOutputs& o) noexcept {
    for (std::size_t d = 0; d < 2; ++d) {
      for (int j = 0; j < chains_[d].dof(); ++j) {
        const double target = o.devices[d].joint_targets[static_cast<std::size_t>(j)];
        const double next = o.targets_valid ? target : q_[d][j];
        qd_[d][j] = (next - q_[d][j]) / period_s_;
        q_[d][j] = next;
      }
    }
    time_ns_ += period_ns_;
  }

  // fill → step → apply.
  const CycleOutputs& cycle(ControlCycle& c) noexcept {
    fill();
    c.step(in, out);
    apply(out);
    return out;
  }
  void run(ControlCycle& c, int cycles) noexcept {
    for (int k = 0; k < cycles; ++k) (void)cycle(c);
  }

  // An operator pursuing a reference: 40 N/m towards a 5 cm circle in the horizontal plane with
  // a 3 cm vertical wave around start_reference (the plant's master position along its axis for
  // a 1-DOF device), capped at 15 N.
  [[nodiscard]] Eigen::Vector3d operator_force(double t) const noexcept {
    const Eigen::Vector3d reference =
        start_reference + Eigen::Vector3d(0.05 * std::sin(1.3 * t),
                                          0.05 * (1.0 - std::cos(1.3 * t)),
                                          0.03 * std::sin(0.7 * t));
    Eigen::Vector3d f = 40.0 * (reference - position(0));
    if (f.norm() > 15.0) f *= 15.0 / f.norm();
    return f;
  }

  [[nodiscard]] const JointVector& q(std::size_t d) const noexcept { return q_[d]; }
  // Tool origin of the plant's device d (FK of the last filled state).
  [[nodiscard]] Eigen::Vector3d position(std::size_t d) const noexcept {
    return data_[d].tool.translation();
  }

  CycleInputs in;
  CycleOutputs out;
  Eigen::Vector3d human_force = Eigen::Vector3d::Zero();                // on the master's tool
  Eigen::Vector3d environment_force_on_tool = Eigen::Vector3d::Zero();  // on the slave's tool
  std::array<bool, 2> jr3_silent{false, false};
  Eigen::Vector3d start_reference = Eigen::Vector3d::Zero();  // for operator_force()
  std::array<bool, 2> drives_silent{false, false};  // no TPDO from any drive of the device
  bool nan_master_joint = false;                    // master joint 4 reads NaN

 private:
  std::int64_t period_ns_;
  double period_s_;
  std::int64_t time_ns_ = 0;
  std::array<SerialChain, 2> chains_;
  std::array<GravityCompensation, 2> loads_;
  std::array<KinematicsData, 2> data_{};
  std::array<JointVector, 2> q_;
  std::array<JointVector, 2> qd_;
};

inline Eigen::Vector3d vec(const Vec3& v) {
  return {v[0], v[1], v[2]};
}

}  // namespace teleassist::rt_core::test_support
