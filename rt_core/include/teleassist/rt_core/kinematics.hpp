#pragma once
// Serial kinematic chains from DH parameters [DESIGN §4]: forward kinematics, geometric
// Jacobian, damped-least-squares inverse kinematics (docs/kinematics.md).
//
// Pinocchio style: a const model (SerialChain) and a preallocated workspace (KinematicsData);
// the algorithms take both and allocate nothing. Every vector and matrix has a fixed capacity
// of kMaxJoints columns, so resizing within it never touches the heap.
//
// Frames: base (the device's world frame) → base transform → DH frame 0 → joints 1..n → tool
// transform → tool frame (flange or TCP) → sensor transform → F/T sensor frame.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <span>
#include <string_view>

#include "teleassist/config/devices.hpp"

namespace teleassist::rt_core {

using config::DhConvention;
using config::JointType;

inline constexpr int kMaxJoints = static_cast<int>(config::kMaxJoints);

// Joint positions (rad or m per joint), velocities, limits: at most kMaxJoints entries.
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxJoints, 1>;
// Geometric Jacobian: rows 0–2 linear velocity of the tool origin, rows 3–5 angular velocity,
// both in the base frame; one column per joint.
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxJoints>;

// The rigid transform of a config placement: translation, then R = Rz(yaw) Ry(pitch) Rx(roll).
[[nodiscard]] Eigen::Isometry3d to_isometry(const config::FramePlacement& placement) noexcept;

// One DH row evaluated at the joint variable already added to theta (revolute) or d
// (prismatic); see config::DhConvention for the two products.
[[nodiscard]] Eigen::Isometry3d dh_transform(DhConvention convention, double a_m, double alpha_rad,
                                             double d_m, double theta_rad) noexcept;

struct Joint {
  JointType type = JointType::revolute;
  double a_m = 0.0;
  double alpha_rad = 0.0;
  double d_m = 0.0;           // offset; the joint variable adds to it for prismatic joints
  double theta_rad = 0.0;     // offset; the joint variable adds to it for revolute joints
  double lower = -1.0;        // rad or m
  double upper = 1.0;         // rad or m
  double max_velocity = 1.0;  // rad/s or m/s
};

// The const model of one device: DH table, joint limits, base, tool and sensor transforms.
class SerialChain {
 public:
  // Non-RT. Throws std::invalid_argument on 0 or more than kMaxJoints joints, lower ≥ upper,
  // a non-positive velocity limit or a non-finite number.
  SerialChain(DhConvention convention, std::span<const Joint> joints,
              const Eigen::Isometry3d& base = Eigen::Isometry3d::Identity(),
              const Eigen::Isometry3d& tool = Eigen::Isometry3d::Identity(),
              const Eigen::Isometry3d& sensor = Eigen::Isometry3d::Identity());
  // From the `devices` config section (kinematics and sensor placement).
  explicit SerialChain(const config::DeviceParameters& device);

  [[nodiscard]] int dof() const noexcept { return dof_; }
  [[nodiscard]] DhConvention convention() const noexcept { return convention_; }
  [[nodiscard]] const Joint& joint(int i) const noexcept {
    return joints_[static_cast<std::size_t>(i)];
  }
  [[nodiscard]] const Eigen::Isometry3d& base() const noexcept { return base_; }
  [[nodiscard]] const Eigen::Isometry3d& tool() const noexcept { return tool_; }
  [[nodiscard]] const Eigen::Isometry3d& sensor() const noexcept { return sensor_; }
  [[nodiscard]] const JointVector& lower_limits() const noexcept { return lower_; }
  [[nodiscard]] const JointVector& upper_limits() const noexcept { return upper_; }
  [[nodiscard]] const JointVector& max_velocities() const noexcept { return max_velocity_; }

  // Whether q has dof() finite entries within [lower, upper]. RT-safe.
  [[nodiscard]] bool within_limits(const JointVector& q) const noexcept;
  // Clamps each entry of q (of size dof()) into its limits. RT-safe.
  void clamp_to_limits(JointVector& q) const noexcept;

 private:
  DhConvention convention_;
  int dof_ = 0;
  std::array<Joint, kMaxJoints> joints_{};
  Eigen::Isometry3d base_;
  Eigen::Isometry3d tool_;
  Eigen::Isometry3d sensor_;
  JointVector lower_;
  JointVector upper_;
  JointVector max_velocity_;
};

// Workspace of the kinematics algorithms; results of the last forward_kinematics().
struct KinematicsData {
  // frames[i]: DH frame i+1 (after joint i+1) in the base frame, i < dof.
  std::array<Eigen::Isometry3d, kMaxJoints> frames;
  // Axis (unit) and a point on the axis of joint i in the base frame, for the Jacobian.
  std::array<Eigen::Vector3d, kMaxJoints> axes;
  std::array<Eigen::Vector3d, kMaxJoints> axis_points;
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();    // tool frame in the base frame
  Eigen::Isometry3d sensor = Eigen::Isometry3d::Identity();  // F/T sensor frame in the base frame
  int dof = 0;  // of the chain the data was computed for; 0 = not computed
};

// Forward kinematics at q. RT-safe (noexcept, no allocation). Returns false and leaves `data`
// unchanged when q does not have chain.dof() finite entries.
[[nodiscard]] bool forward_kinematics(const SerialChain& chain, const JointVector& q,
                                      KinematicsData& data) noexcept;

// Geometric Jacobian of the tool origin from the frames of the last forward_kinematics()
// (which must have succeeded for this chain). RT-safe; resizes J to 6 × dof within capacity.
void geometric_jacobian(const SerialChain& chain, const KinematicsData& data,
                        Jacobian& jacobian) noexcept;

// Orientation error as a rotation vector in the base frame: the rotation that takes `current`
// to `target`, log(R_target R_currentᵀ). RT-safe.
[[nodiscard]] Eigen::Vector3d orientation_error(const Eigen::Matrix3d& target,
                                                const Eigen::Matrix3d& current) noexcept;

// ---------------------------------------------------------------------------------------------
// Damped-least-squares inverse kinematics

enum class IkTask {
  pose,      // position and orientation of the tool frame (6 task rows)
  position,  // position of the tool origin only (3 rows), for 1-DOF or under-actuated chains
};

enum class IkStatus {
  converged,       // error within tolerance_m and tolerance_rad
  max_iterations,  // iteration budget used up before the tolerance was met
  joint_limit,     // not converged: reducing the error further needs joints beyond their limits
  unreachable,     // not converged: no joint motion reduces the error (target outside the
                   // reachable set, e.g. off the axis of a 1-DOF device, or a singularity)
  invalid_input,   // seed of the wrong size or non-finite seed/target; q is left unchanged
};
[[nodiscard]] std::string_view to_string(IkStatus status) noexcept;

struct IkResult {
  IkStatus status = IkStatus::invalid_input;
  int iterations = 0;                  // steps taken
  double position_error_m = 0.0;       // at the returned q
  double orientation_error_rad = 0.0;  // at the returned q (0 for IkTask::position)
};

struct IkSettings {
  double damping = 0.01;  // λ
  int max_iterations = 100;
  double tolerance_m = 1e-5;
  double tolerance_rad = 1e-4;
  double max_step = 0.2;        // ‖Δq‖∞ per iteration, rad or m
  double posture_gain = 0.001;  // k, applied once per solve()
  JointVector posture;          // size dof; empty = the middle of the joint limits
};

// Δq = J⁺e + N·k·(q_posture − q), J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ (Wampler's damped least squares),
// N = I − Jᵀ(JJᵀ + λ_N²I)⁻¹J with λ_N = 1e-4 ≪ λ (Nakamura & Hanafusa's null-space term, used
// only when the chain is redundant for the task, and only in the first iteration of a solve, so
// that it is a slow pull across control cycles and does not keep the task from converging).
// Joints at a limit that the step would push further are locked (their Jacobian column
// removed) and the step recomputed; the step is scaled to ‖Δq‖∞ ≤ max_step and q clamped into
// the limits. Owns its workspace; one solver per chain and thread.
class DlsIkSolver {
 public:
  // Non-RT. Throws std::invalid_argument on a non-positive damping, tolerance or step, fewer
  // than 1 iteration, a posture gain outside [0, 1] or a posture of the wrong size / outside the
  // limits. `chain` must outlive the solver.
  DlsIkSolver(const SerialChain& chain, const IkSettings& settings);
  DlsIkSolver(const SerialChain& chain, const config::IkParameters& parameters);

  // Solves for the tool frame pose `target` (base frame) starting from `seed`; writes q (size
  // dof, within the limits). With the posture term active it takes at least one step, so the
  // posture acts on every call even when the seed already meets the tolerance. RT-safe:
  // noexcept, no allocation.
  IkResult solve(const Eigen::Isometry3d& target, IkTask task, const JointVector& seed,
                 JointVector& q) noexcept;

  [[nodiscard]] const SerialChain& chain() const noexcept { return *chain_; }
  [[nodiscard]] const IkSettings& settings() const noexcept { return settings_; }
  // The workspace after the last solve: FK at the returned q.
  [[nodiscard]] const KinematicsData& data() const noexcept { return data_; }

 private:
  const SerialChain* chain_;
  IkSettings settings_;
  KinematicsData data_;
  Jacobian jacobian_;
  JointVector step_;
  JointVector posture_step_;
  std::array<bool, kMaxJoints> locked_{};
};

}  // namespace teleassist::rt_core
