// Serial chains from DH parameters: FK, geometric Jacobian, damped-least-squares IK
// (kinematics.hpp, docs/kinematics.md).
#include "teleassist/rt_core/kinematics.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace teleassist::rt_core {

namespace {

// A step this small (rad or m, ∞-norm) means no joint motion reduces the error any more; far
// below any useful tolerance, far above the rounding noise of a converged DLS step.
constexpr double kStallStep = 1e-10;
// Damping of the null-space projector N = I − Jᵀ(JJᵀ + λ_N²I)⁻¹J. With the task damping λ the
// projector leaks λ²/(σ² + λ²) of the posture motion into the task, and the task step and the
// posture step settle at an error of that size; λ_N ≪ λ makes the leak negligible (1e-8/σ²)
// while N keeps its eigenvalues in [0, 1] at singularities.
constexpr double kNullSpaceDamping = 1e-4;

bool finite_isometry(const Eigen::Isometry3d& t) noexcept {
  return t.matrix().allFinite();
}

void check_joint(const Joint& j, int i) {
  const auto fail = [i](std::string_view what) {
    throw std::invalid_argument(fmt::format("SerialChain: joint {}: {}", i, what));
  };
  if (!std::isfinite(j.a_m) || !std::isfinite(j.alpha_rad) || !std::isfinite(j.d_m) ||
      !std::isfinite(j.theta_rad)) {
    fail("DH parameters must be finite");
  }
  if (!std::isfinite(j.lower) || !std::isfinite(j.upper) || !(j.lower < j.upper)) {
    fail(fmt::format("limits must be finite with lower < upper, got [{}, {}]", j.lower, j.upper));
  }
  if (!std::isfinite(j.max_velocity) || !(j.max_velocity > 0.0)) {
    fail(fmt::format("max_velocity must be finite and > 0, got {}", j.max_velocity));
  }
}

std::vector<Joint> joints_of(const config::KinematicsParameters& k) {
  std::vector<Joint> joints;
  joints.reserve(k.joints.size());
  for (const auto& j : k.joints) {
    joints.push_back(
        Joint{j.type, j.a_m, j.alpha_rad, j.d_m, j.theta_rad, j.lower, j.upper, j.max_velocity});
  }
  return joints;
}

}  // namespace

Eigen::Isometry3d to_isometry(const config::FramePlacement& placement) noexcept {
  const auto& p = placement.position_m;
  const auto& rpy = placement.rpy_rad;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  t.linear() = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

Eigen::Isometry3d dh_transform(DhConvention convention, double a_m, double alpha_rad, double d_m,
                               double theta_rad) noexcept {
  const double ct = std::cos(theta_rad);
  const double st = std::sin(theta_rad);
  const double ca = std::cos(alpha_rad);
  const double sa = std::sin(alpha_rad);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (convention == DhConvention::standard) {
    // Rz(θ) Tz(d) Tx(a) Rx(α)
    t.linear() << ct, -st * ca, st * sa,  //
        st, ct * ca, -ct * sa,            //
        0.0, sa, ca;
    t.translation() << a_m * ct, a_m * st, d_m;
  } else {
    // Rx(α) Tx(a) Rz(θ) Tz(d) (Craig)
    t.linear() << ct, -st, 0.0,  //
        st * ca, ct * ca, -sa,   //
        st * sa, ct * sa, ca;
    t.translation() << a_m, -sa * d_m, ca * d_m;
  }
  return t;
}

// ---------------------------------------------------------------------------------------------
// SerialChain

SerialChain::SerialChain(DhConvention convention, std::span<const Joint> joints,
                         const Eigen::Isometry3d& base, const Eigen::Isometry3d& tool,
                         const Eigen::Isometry3d& sensor)
    : convention_(convention), base_(base), tool_(tool), sensor_(sensor) {
  if (joints.empty() || joints.size() > static_cast<std::size_t>(kMaxJoints)) {
    throw std::invalid_argument(
        fmt::format("SerialChain: expected 1 to {} joints, got {}", kMaxJoints, joints.size()));
  }
  if (!finite_isometry(base) || !finite_isometry(tool) || !finite_isometry(sensor)) {
    throw std::invalid_argument("SerialChain: base, tool and sensor transforms must be finite");
  }
  dof_ = static_cast<int>(joints.size());
  lower_.resize(dof_);
  upper_.resize(dof_);
  max_velocity_.resize(dof_);
  for (int i = 0; i < dof_; ++i) {
    const Joint& j = joints[static_cast<std::size_t>(i)];
    check_joint(j, i);
    joints_[static_cast<std::size_t>(i)] = j;
    lower_(i) = j.lower;
    upper_(i) = j.upper;
    max_velocity_(i) = j.max_velocity;
  }
}

SerialChain::SerialChain(const config::DeviceParameters& device)
    : SerialChain(device.kinematics.convention, joints_of(device.kinematics),
                  to_isometry(device.kinematics.base), to_isometry(device.kinematics.tool),
                  to_isometry(device.sensor)) {}

bool SerialChain::within_limits(const JointVector& q) const noexcept {
  if (q.size() != dof_ || !q.allFinite()) return false;
  return (q.array() >= lower_.array()).all() && (q.array() <= upper_.array()).all();
}

void SerialChain::clamp_to_limits(JointVector& q) const noexcept {
  q = q.cwiseMax(lower_).cwiseMin(upper_);
}

// ---------------------------------------------------------------------------------------------
// FK and Jacobian

bool forward_kinematics(const SerialChain& chain, const JointVector& q,
                        KinematicsData& data) noexcept {
  const int n = chain.dof();
  if (q.size() != n || !q.allFinite()) return false;
  Eigen::Isometry3d t = chain.base();
  for (int i = 0; i < n; ++i) {
    const Joint& j = chain.joint(i);
    const auto k = static_cast<std::size_t>(i);
    const bool revolute = j.type == JointType::revolute;
    const double theta = j.theta_rad + (revolute ? q(i) : 0.0);
    const double d = j.d_m + (revolute ? 0.0 : q(i));
    if (chain.convention() == DhConvention::standard) {
      // Joint i+1 moves about z of frame i, the frame before its transform.
      data.axes[k] = t.linear().col(2);
      data.axis_points[k] = t.translation();
      t = t * dh_transform(DhConvention::standard, j.a_m, j.alpha_rad, d, theta);
    } else {
      // Craig: the joint acts about z of its own frame, after the twist and the link length.
      t = t * dh_transform(DhConvention::modified, j.a_m, j.alpha_rad, d, theta);
      data.axes[k] = t.linear().col(2);
      data.axis_points[k] = t.translation();
    }
    data.frames[k] = t;
  }
  data.tool = t * chain.tool();
  data.sensor = data.tool * chain.sensor();
  data.dof = n;
  return true;
}

void geometric_jacobian(const SerialChain& chain, const KinematicsData& data,
                        Jacobian& jacobian) noexcept {
  const int n = chain.dof();
  jacobian.resize(6, n);
  const Eigen::Vector3d p = data.tool.translation();
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Eigen::Vector3d& z = data.axes[k];
    if (chain.joint(i).type == JointType::revolute) {
      jacobian.col(i).head<3>() = z.cross(p - data.axis_points[k]);
      jacobian.col(i).tail<3>() = z;
    } else {
      jacobian.col(i).head<3>() = z;
      jacobian.col(i).tail<3>().setZero();
    }
  }
}

Eigen::Vector3d orientation_error(const Eigen::Matrix3d& target,
                                  const Eigen::Matrix3d& current) noexcept {
  const Eigen::AngleAxisd error(target * current.transpose());
  return error.angle() * error.axis();
}

// ---------------------------------------------------------------------------------------------
// DLS IK

std::string_view to_string(IkStatus status) noexcept {
  switch (status) {
    case IkStatus::converged:
      return "converged";
    case IkStatus::max_iterations:
      return "max_iterations";
    case IkStatus::joint_limit:
      return "joint_limit";
    case IkStatus::unreachable:
      return "unreachable";
    case IkStatus::invalid_input:
      return "invalid_input";
  }
  return "unknown";
}

namespace {

IkSettings settings_of(const SerialChain& chain, const config::IkParameters& p) {
  IkSettings s;
  s.damping = p.damping;
  s.max_iterations = p.max_iterations;
  s.tolerance_m = p.tolerance_m;
  s.tolerance_rad = p.tolerance_rad;
  s.max_step = p.max_step;
  s.posture_gain = p.posture_gain;
  if (!p.posture.empty()) {
    if (p.posture.size() != static_cast<std::size_t>(chain.dof())) {
      throw std::invalid_argument(fmt::format("DlsIkSolver: posture has {} entries, the chain {}",
                                              p.posture.size(), chain.dof()));
    }
    s.posture = Eigen::Map<const Eigen::VectorXd>(p.posture.data(), chain.dof());
  }
  return s;
}

bool positive_finite(double v) noexcept {
  return std::isfinite(v) && v > 0.0;
}

}  // namespace

DlsIkSolver::DlsIkSolver(const SerialChain& chain, const IkSettings& settings)
    : chain_(&chain), settings_(settings) {
  const auto fail = [](std::string_view what) {
    throw std::invalid_argument(fmt::format("DlsIkSolver: {}", what));
  };
  if (!positive_finite(settings.damping)) fail("damping must be finite and > 0");
  if (settings.max_iterations < 1) fail("max_iterations must be >= 1");
  if (!positive_finite(settings.tolerance_m) || !positive_finite(settings.tolerance_rad)) {
    fail("tolerances must be finite and > 0");
  }
  if (!positive_finite(settings.max_step)) fail("max_step must be finite and > 0");
  if (!(settings.posture_gain >= 0.0 && settings.posture_gain <= 1.0)) {
    fail("posture_gain must be in [0, 1]");
  }
  if (settings_.posture.size() == 0) {
    settings_.posture = 0.5 * (chain.lower_limits() + chain.upper_limits());
  } else if (!chain.within_limits(settings_.posture)) {
    fail(fmt::format("posture must have {} finite entries within the joint limits", chain.dof()));
  }
  jacobian_.resize(6, chain.dof());
  step_.resize(chain.dof());
  posture_step_.resize(chain.dof());
}

DlsIkSolver::DlsIkSolver(const SerialChain& chain, const config::IkParameters& parameters)
    : DlsIkSolver(chain, settings_of(chain, parameters)) {}

IkResult DlsIkSolver::solve(const Eigen::Isometry3d& target, IkTask task, const JointVector& seed,
                            JointVector& q) noexcept {
  const SerialChain& chain = *chain_;
  const int n = chain.dof();
  IkResult result;
  if (seed.size() != n || !seed.allFinite() || !finite_isometry(target)) return result;

  const bool pose = task == IkTask::pose;
  // The null-space term only exists when the chain has more joints than task rows.
  const bool use_posture = settings_.posture_gain > 0.0 && n > (pose ? 6 : 3);
  const double lambda2 = settings_.damping * settings_.damping;
  const JointVector& lower = chain.lower_limits();
  const JointVector& upper = chain.upper_limits();

  q = seed;
  chain.clamp_to_limits(q);
  bool any_locked = false;
  for (int iteration = 0;; ++iteration) {
    (void)forward_kinematics(chain, q, data_);  // q has the chain's size and is finite
    Eigen::Matrix<double, 6, 1> error;
    error.head<3>() = target.translation() - data_.tool.translation();
    if (pose) {
      error.tail<3>() = orientation_error(target.linear(), data_.tool.linear());
    } else {
      error.tail<3>().setZero();
    }
    result.iterations = iteration;
    result.position_error_m = error.head<3>().norm();
    result.orientation_error_rad = error.tail<3>().norm();
    const bool converged = result.position_error_m <= settings_.tolerance_m &&
                           result.orientation_error_rad <= settings_.tolerance_rad;
    if (converged && (iteration > 0 || !use_posture)) {
      result.status = IkStatus::converged;
      return result;
    }
    if (iteration == settings_.max_iterations) {
      result.status = any_locked ? IkStatus::joint_limit : IkStatus::max_iterations;
      return result;
    }

    geometric_jacobian(chain, data_, jacobian_);
    if (!pose) jacobian_.bottomRows<3>().setZero();  // A keeps λ²I there, so y_rot = 0
    // Lock the joints the step would push beyond a limit and recompute without them, until
    // the set stops growing (at most n rounds).
    locked_.fill(false);
    any_locked = false;
    for (int round = 0; round <= n; ++round) {
      const Eigen::Matrix<double, 6, 6> a =
          jacobian_ * jacobian_.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
      const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(a);
      step_.noalias() = jacobian_.transpose() * llt.solve(error);
      // The posture term acts in the first iteration only: a null-space move changes the task
      // error at second order, so repeating it would keep the task from converging; over
      // successive control cycles it is a first-order pull toward the posture.
      if (use_posture && iteration == 0) {
        const Eigen::Matrix<double, 6, 6> a_null =
            a + (kNullSpaceDamping * kNullSpaceDamping - lambda2) *
                    Eigen::Matrix<double, 6, 6>::Identity();
        const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt_null(a_null);
        posture_step_ = settings_.posture_gain * (settings_.posture - q);
        for (int i = 0; i < n; ++i) {
          if (locked_[static_cast<std::size_t>(i)]) posture_step_(i) = 0.0;
        }
        // (I − J⁺J)·z: the posture motion that leaves the task unchanged.
        const Eigen::Matrix<double, 6, 1> jz = jacobian_ * posture_step_;
        step_ += posture_step_;
        step_.noalias() -= jacobian_.transpose() * llt_null.solve(jz);
      }
      const double largest = step_.cwiseAbs().maxCoeff();
      if (largest > settings_.max_step) step_ *= settings_.max_step / largest;

      bool new_lock = false;
      for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (locked_[k]) continue;
        if ((q(i) <= lower(i) && step_(i) < 0.0) || (q(i) >= upper(i) && step_(i) > 0.0)) {
          locked_[k] = true;
          new_lock = true;
          jacobian_.col(i).setZero();
        }
      }
      if (!new_lock) break;
      any_locked = true;
      step_.setZero();  // recomputed in the next round
    }

    if (step_.cwiseAbs().maxCoeff() < kStallStep) {
      result.status = converged    ? IkStatus::converged
                      : any_locked ? IkStatus::joint_limit
                                   : IkStatus::unreachable;
      return result;
    }
    q += step_;
    chain.clamp_to_limits(q);
  }
}

}  // namespace teleassist::rt_core
