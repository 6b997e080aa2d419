#include "teleassist/rt_core/admittance.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace teleassist::rt_core {

namespace {

// φ1(z) = (e^z − 1)/z, φ2(z) = (e^z − 1 − z)/z²; the series below |z| = 1e-3 is accurate to
// ~1e-15 and avoids the cancellation of the closed forms (z = 0 is the pure mass, D = 0).
double phi1(double z) noexcept {
  if (std::abs(z) < 1e-3) return 1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0));
  return std::expm1(z) / z;
}
double phi2(double z) noexcept {
  if (std::abs(z) < 1e-3) return 0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z / 120.0));
  return (std::expm1(z) - z) / (z * z);
}

bool all_finite(const Eigen::Vector3d& v) noexcept {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

bool valid_parameters(const Eigen::Vector3d& mass, const Eigen::Vector3d& damping) noexcept {
  return all_finite(mass) && all_finite(damping) && (mass.array() > 0.0).all() &&
         (damping.array() >= 0.0).all();
}

}  // namespace

MassDamperStep MassDamperStep::compute(double mass_kg, double damping_ns_per_m,
                                       double period_s) noexcept {
  const double z = -period_s * damping_ns_per_m / mass_kg;
  const double p1 = phi1(z);
  return {std::exp(z), period_s / mass_kg * p1, period_s * p1,
          period_s * period_s / mass_kg * phi2(z)};
}

// ---------------------------------------------------------------------------------------------

TranslationalAdmittance::TranslationalAdmittance(double period_s) noexcept : period_s_(period_s) {}

void TranslationalAdmittance::reset(const Eigen::Vector3d& position_m,
                                    const Eigen::Vector3d& velocity_m_per_s) noexcept {
  position_ = position_m;
  velocity_ = velocity_m_per_s;
  acceleration_.setZero();
}

bool TranslationalAdmittance::step(const Eigen::Vector3d& force_n, const Eigen::Vector3d& mass_kg,
                                   const Eigen::Vector3d& damping_ns_per_m) noexcept {
  if (!all_finite(force_n) || !valid_parameters(mass_kg, damping_ns_per_m)) return false;
  for (Eigen::Index i = 0; i < 3; ++i) {
    auto& k = coefficients_[i];
    // Blending changes M and D every cycle; recompute only what changed (two exp per axis).
    if (mass_kg[i] != mass_[i] || damping_ns_per_m[i] != damping_[i]) {
      k = MassDamperStep::compute(mass_kg[i], damping_ns_per_m[i], period_s_);
      mass_[i] = mass_kg[i];
      damping_[i] = damping_ns_per_m[i];
    }
    const double v = velocity_[i];
    const double f = force_n[i];
    position_[i] += k.c1 * v + k.c2 * f;
    velocity_[i] = k.a * v + k.g1 * f;
    acceleration_[i] = (f - damping_ns_per_m[i] * velocity_[i]) / mass_kg[i];
  }
  return true;
}

bool TranslationalAdmittance::limit_speed(const Eigen::Vector3d& position_before,
                                          const Eigen::Vector3d& velocity_before,
                                          const Eigen::Vector3d& scale, double speed_before,
                                          double max_speed, double max_rate) noexcept {
  const double speed = scale.cwiseProduct(velocity_).norm();
  const double bound = std::min(max_speed, speed_before + max_rate * period_s_);
  if (!(speed > bound)) return false;
  velocity_ *= bound / speed;
  position_ = position_before + 0.5 * period_s_ * (velocity_before + velocity_);
  acceleration_ = (velocity_ - velocity_before) / period_s_;
  return true;
}

bool TranslationalAdmittance::limit_approach(const Eigen::Vector3d& position_before,
                                             const Eigen::Vector3d& velocity_before,
                                             const Eigen::Vector3d& scale,
                                             const Eigen::Vector3d& direction,
                                             double max_approach_speed) noexcept {
  const double approach = scale.cwiseProduct(velocity_).dot(direction);
  if (!(approach > max_approach_speed)) return false;
  // ẋ ← ẋ − k n with (s ⊙ (ẋ − k n))·n = max: k = excess / Σ sᵢ nᵢ² (s > 0, |n| = 1). For s = 1
  // this removes kinetic energy only: |ẋ − k n|² = |ẋ|² − k (2 ẋ·n − k), 0 < k ≤ ẋ·n.
  const double gain = scale.cwiseProduct(direction).dot(direction);
  if (!(gain > 0.0)) return false;
  velocity_ -= ((approach - max_approach_speed) / gain) * direction;
  position_ = position_before + 0.5 * period_s_ * (velocity_before + velocity_);
  acceleration_ = (velocity_ - velocity_before) / period_s_;
  return true;
}

// ---------------------------------------------------------------------------------------------

RotationalAdmittance::RotationalAdmittance(const config::RotationalAdmittanceParameters& p,
                                           double period_s) noexcept
    : period_s_(period_s),
      mass_(p.mass_kgm2),
      damping_(p.damping_nms_per_rad),
      stiffness_(p.stiffness_nm_per_rad),
      denominator_(p.mass_kgm2 + period_s * p.damping_nms_per_rad +
                   period_s * period_s * p.stiffness_nm_per_rad) {}

void RotationalAdmittance::reset(const Eigen::Quaterniond& reference,
                                 const Eigen::Quaterniond& orientation,
                                 const Eigen::Vector3d& angular_velocity) noexcept {
  reference_ = reference.normalized();
  orientation_ = orientation.normalized();
  omega_ = angular_velocity;
}

bool RotationalAdmittance::step(const Eigen::Vector3d& torque_nm) noexcept {
  if (!all_finite(torque_nm)) return false;
  // Error quaternion q_e = q q_refᶜ (world frame), on the short way round (η ≥ 0).
  Eigen::Quaterniond error = orientation_ * reference_.conjugate();
  if (error.w() < 0.0) error.coeffs() = -error.coeffs();
  // THMS eq. 15 with scalar K_o: K_o' ε = 2 Eᵀ(q_e) K_o ε = 2 K_o η ε (Eᵀ ε = η ε).
  const Eigen::Vector3d spring = -2.0 * stiffness_ * error.w() * error.vec();
  // Linearly implicit Euler: damping and the spring's increment (stiffness K_o near the
  // reference) taken at the end of the step,
  //   (M + hD + h²K) ω' = M ω + h (τ + τ_spring(q)),
  // which is backward Euler for the linearised system: z = 1/(1 − hλ), |z| < 1 for every
  // M > 0, D ≥ 0, K > 0 and every h (docs/control.md).
  omega_ = (mass_ * omega_ + period_s_ * (torque_nm + spring)) / denominator_;
  // q' = exp(h ω' / 2) ⊗ q, the exact rotation by h ω' (stays a unit quaternion).
  const Eigen::Vector3d rotation = period_s_ * omega_;
  const double angle = rotation.norm();
  if (angle > 0.0) {
    orientation_ = Eigen::Quaterniond(Eigen::AngleAxisd(angle, rotation / angle)) * orientation_;
    orientation_.normalize();
  }
  return true;
}

Eigen::Vector3d RotationalAdmittance::orientation_error() const noexcept {
  Eigen::Quaterniond error = orientation_ * reference_.conjugate();
  if (error.w() < 0.0) error.coeffs() = -error.coeffs();
  const double s = error.vec().norm();
  if (s == 0.0) return Eigen::Vector3d::Zero();
  return (2.0 * std::atan2(s, error.w()) / s) * error.vec();
}

void PassivityObserver::step(const Eigen::Vector3d& human_force_n,
                             const Eigen::Vector3d& master_velocity_m_per_s,
                             const Eigen::Vector3d& environment_force_n,
                             const Eigen::Vector3d& slave_velocity_m_per_s,
                             const Eigen::Vector3d& port_scale) noexcept {
  const double into_master = human_force_n.dot(master_velocity_m_per_s);
  const double out_of_slave = environment_force_n.dot(slave_velocity_m_per_s);
  double scaled_out_of_slave = 0.0;
  for (Eigen::Index i = 0; i < 3; ++i) {
    const double s = port_scale[i];
    const double power = environment_force_n[i] * slave_velocity_m_per_s[i];
    scaled_out_of_slave += std::isfinite(s) && s > 0.0 ? power / s : power;
  }
  // A non-finite sample (a sensor fault the supervisor stops on) must not poison the sums.
  if (std::isfinite(into_master)) master_port_energy_j_ += period_s_ * into_master;
  if (std::isfinite(out_of_slave)) slave_port_energy_j_ += period_s_ * out_of_slave;
  if (std::isfinite(scaled_out_of_slave)) {
    scaled_slave_port_energy_j_ += period_s_ * scaled_out_of_slave;
  }
}

// ---------------------------------------------------------------------------------------------

double CommandShaping::max_approach_speed(double contact_force_n) const noexcept {
  if (!(contact_force_n > contact_soft_force_n)) return max_speed_m_per_s;
  if (!(contact_force_n < contact_firm_force_n)) return 0.0;
  // Linear from the speed limit at the soft force to 0 at the firm one.
  const double share =
      (contact_firm_force_n - contact_force_n) / (contact_firm_force_n - contact_soft_force_n);
  return share * max_speed_m_per_s;  // (an unbounded speed stays unbounded up to the firm force)
}

// ---------------------------------------------------------------------------------------------

BreakAwayHold::BreakAwayHold(const CommandShaping& shaping, double period_s) noexcept
    : shaping_(shaping),
      period_s_(period_s),
      smoothing_(shaping.release_time_constant_s > 0.0
                     ? -std::expm1(-period_s / shaping.release_time_constant_s)
                     : 1.0) {}

void BreakAwayHold::reset() noexcept {
  started_ = false;
  holding_ = false;
  releasing_ = false;
  since_release_s_ = 0.0;
  low_passed_force_n_.setZero();
}

double BreakAwayHold::step(const Eigen::Vector3d& environment_force_n) noexcept {
  if (all_finite(environment_force_n)) {
    if (!started_) {
      low_passed_force_n_ = environment_force_n;
      started_ = true;
    }
    // The released force: what the contact carried a moment ago and no longer does. Only an
    // unloading counts (|f_e| falling); a rising force (an impact) is the contact shaping's.
    const Eigen::Vector3d released = low_passed_force_n_ - environment_force_n;
    const double released_n = released.norm();
    const bool releasing = released_n >= shaping_.release_force_n &&
                           environment_force_n.norm() < low_passed_force_n_.norm();
    if (releasing) {
      if (!releasing_) ++releases_;
      direction_ = released / released_n;
      holding_ = true;
      since_release_s_ = 0.0;
    } else if (holding_) {
      since_release_s_ += period_s_;
    }
    releasing_ = releasing;
    // y' = y + α (u − y), exact for u held over the period.
    low_passed_force_n_ += smoothing_ * (environment_force_n - low_passed_force_n_);
  } else if (holding_) {
    since_release_s_ += period_s_;
  }
  if (!holding_) return shaping_.max_speed_m_per_s;
  if (since_release_s_ < shaping_.release_hold_s) return shaping_.release_speed_m_per_s;
  const double ramped = since_release_s_ - shaping_.release_hold_s;
  if (!(ramped < shaping_.release_ramp_s)) {
    holding_ = false;
    return shaping_.max_speed_m_per_s;
  }
  const double w = 0.5 * (1.0 - std::cos(std::numbers::pi * ramped / shaping_.release_ramp_s));
  if (!(w > 0.0)) return shaping_.release_speed_m_per_s;  // (an unbounded max_speed: no ∞ · 0)
  return shaping_.release_speed_m_per_s +
         w * (shaping_.max_speed_m_per_s - shaping_.release_speed_m_per_s);
}

// ---------------------------------------------------------------------------------------------

BilateralAdmittance::BilateralAdmittance(const config::AdmittanceParameters& p, double period_s,
                                         const CommandShaping& shaping) noexcept
    : nominal_mass_(p.mass_kg[0], p.mass_kg[1], p.mass_kg[2]),
      nominal_damping_(p.damping_ns_per_m[0], p.damping_ns_per_m[1], p.damping_ns_per_m[2]),
      shaping_(shaping),
      master_(period_s),
      slave_(period_s),
      nominal_(period_s),
      break_away_(shaping, period_s) {}

void BilateralAdmittance::reset(const Eigen::Vector3d& master_position_m,
                                const Eigen::Vector3d& slave_position_m) noexcept {
  master_.reset(master_position_m);
  slave_.reset(slave_position_m);
  nominal_.reset(slave_position_m);
  break_away_.reset();
  slave_offset_.setZero();
  slave_command_velocity_.setZero();
}

bool BilateralAdmittance::step(const Eigen::Vector3d& human_force_n,
                               const Eigen::Vector3d& environment_force_n,
                               const AssistanceTerms& terms) noexcept {
  const Eigen::Vector3d master_mass = nominal_mass_ + terms.master_added_mass_kg;
  const Eigen::Vector3d master_damping = nominal_damping_ + terms.master_added_damping_ns_per_m;
  const Eigen::Vector3d slave_mass = nominal_mass_ + terms.slave_added_mass_kg;
  const Eigen::Vector3d slave_damping = nominal_damping_ + terms.slave_added_damping_ns_per_m;
  // Validate everything first so that either all three admittances step or none does.
  if (!all_finite(human_force_n) || !all_finite(environment_force_n) ||
      !all_finite(terms.force_n) || !all_finite(terms.slave_velocity_scale) ||
      !valid_parameters(master_mass, master_damping) ||
      !valid_parameters(slave_mass, slave_damping)) {
    return false;
  }
  const Eigen::Vector3d human = human_force_n - environment_force_n;
  const Eigen::Vector3d assisted = human + terms.force_n;
  const Eigen::Vector3d master_position_before = master_.position();
  const Eigen::Vector3d master_velocity_before = master_.velocity();
  (void)master_.step(assisted, master_mass, master_damping);
  const Eigen::Vector3d slave_before = slave_.position();
  const Eigen::Vector3d slave_velocity_before = slave_.velocity();
  (void)slave_.step(assisted, slave_mass, slave_damping);
  const Eigen::Vector3d nominal_position_before = nominal_.position();
  const Eigen::Vector3d nominal_velocity_before = nominal_.velocity();
  (void)nominal_.step(human, nominal_mass_, nominal_damping_);
  // Command shaping (docs/control.md): the commanded speeds stay below the recommended limit and
  // grow at a bounded rate — the slave's including the assistance's velocity scaling, so an
  // assistance switch under a hard push cannot lurch.
  const bool master_shaped = master_.limit_speed(
      master_position_before, master_velocity_before, Eigen::Vector3d::Ones(),
      master_velocity_before.norm(), shaping_.max_speed_m_per_s, shaping_.max_speed_rate_m_per_s2);
  const bool slave_shaped = slave_.limit_speed(
      slave_before, slave_velocity_before, terms.slave_velocity_scale,
      slave_command_velocity_.norm(), shaping_.max_speed_m_per_s, shaping_.max_speed_rate_m_per_s2);
  bool shaped = master_shaped || slave_shaped;
  // The nominal reference is what the same operator commands without assistance, shaped alike
  // (else the shaping itself would show up as assistance velocity in the CA criterion).
  (void)nominal_.limit_speed(nominal_position_before, nominal_velocity_before,
                             Eigen::Vector3d::Ones(), nominal_velocity_before.norm(),
                             shaping_.max_speed_m_per_s, shaping_.max_speed_rate_m_per_s2);
  // The speed commanded along the unit direction n held at `allowed`, on master, slave (with its
  // velocity scaling) and nominal alike, so the operator feels it on the master rather than the
  // slave silently lagging. True when master or slave was held.
  const auto hold_along = [&](const Eigen::Vector3d& n, double allowed) noexcept {
    const bool master_held = master_.limit_approach(master_position_before, master_velocity_before,
                                                    Eigen::Vector3d::Ones(), n, allowed);
    const bool slave_held = slave_.limit_approach(slave_before, slave_velocity_before,
                                                  terms.slave_velocity_scale, n, allowed);
    (void)nominal_.limit_approach(nominal_position_before, nominal_velocity_before,
                                  Eigen::Vector3d::Ones(), n, allowed);
    return master_held || slave_held;
  };
  // Contact shaping (docs/control.md): pressed harder than the soft contact force, the speed
  // commanded into the contact falls to zero at the firm one.
  const double contact_force = environment_force_n.norm();
  if (contact_force > shaping_.contact_soft_force_n) {
    const bool held =
        hold_along(environment_force_n / contact_force, shaping_.max_approach_speed(contact_force));
    shaped = shaped || held;
  }
  // Break-away shaping (docs/control.md "Break-away"): a contact force that vanished quickly
  // released a push the operator still holds; along the released force the command stays slow
  // for a reaction time, then is released smoothly.
  const double release_allowed = break_away_.step(environment_force_n);
  if (break_away_.holding()) {
    const bool held = hold_along(break_away_.direction(), release_allowed);
    shaped = shaped || held;
  }
  if (shaped) ++shaped_cycles_;
  // ∫ ẋ_sa dt over the period, exact for the scale held over the period.
  const Eigen::Vector3d scale_minus_one = terms.slave_velocity_scale - Eigen::Vector3d::Ones();
  slave_offset_ += scale_minus_one.cwiseProduct(slave_.position() - slave_before);
  slave_command_velocity_ = terms.slave_velocity_scale.cwiseProduct(slave_.velocity());
  return true;
}

}  // namespace teleassist::rt_core
