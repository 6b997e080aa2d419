#include "teleassist/rt_core/assistance.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace teleassist::rt_core {

namespace {
Eigen::Vector3d vec(const config::AxisValues& v) noexcept {
  return {v[0], v[1], v[2]};
}
}  // namespace

AssistanceLaw law_for_task(classifier::Task task,
                           const config::TaskAssistanceParameters& map) noexcept {
  switch (task) {
    case classifier::Task::transportation:
      return map.transportation;
    case classifier::Task::positioning:
      return map.positioning;
    case classifier::Task::carrying:
      return map.carrying;
    case classifier::Task::idle:
      break;
  }
  return AssistanceLaw::none;
}

AssistanceLaw selected_law(classifier::Task task, bool grasp, config::ForcedAssistance forced,
                           const config::TaskAssistanceParameters& map) noexcept {
  using config::ForcedAssistance;
  switch (forced) {
    case ForcedAssistance::automatic:
      return law_for_task(task, map);
    case ForcedAssistance::transportation:
      return grasp ? law_for_task(classifier::Task::transportation, map) : AssistanceLaw::none;
    case ForcedAssistance::positioning:
      return grasp ? law_for_task(classifier::Task::positioning, map) : AssistanceLaw::none;
    case ForcedAssistance::carrying:
      return grasp ? law_for_task(classifier::Task::carrying, map) : AssistanceLaw::none;
    case ForcedAssistance::none:
      break;
  }
  return AssistanceLaw::none;
}

// ---------------------------------------------------------------------------------------------

CylindricalPotentialField::CylindricalPotentialField(
    const config::PotentialFieldParameters& parameters) noexcept
    : parameters_(parameters) {}

bool CylindricalPotentialField::register_field(const Eigen::Vector3d& position_m) noexcept {
  // THMS §V-C3: "registered when the hard drive is grasped for the first time".
  if (registered_ || !position_m.allFinite()) return false;
  centre_ = position_m.head<2>();
  registered_ = true;
  return true;
}

double CylindricalPotentialField::weight(const Eigen::Vector3d& position_m) const noexcept {
  if (!registered_) return 0.0;
  const double r = (position_m.head<2>() - centre_).norm();
  if (!std::isfinite(r)) return 0.0;  // unknown position: field off (no NaN into the terms)
  const double radius = 0.5 * parameters_.diameter_m;
  if (r <= radius) return 1.0;
  const double band = parameters_.capture_band_m;
  if (band <= 0.0 || r >= radius + band) return 0.0;
  return 1.0 - (r - radius) / band;
}

Eigen::Vector3d CylindricalPotentialField::spring_force_n(
    const Eigen::Vector3d& position_m) const noexcept {
  const double w = weight(position_m);
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  if (w > 0.0) f.head<2>() = -parameters_.stiffness_n_per_m * w * (position_m.head<2>() - centre_);
  return f;
}

Eigen::Vector3d CylindricalPotentialField::damping_ns_per_m(
    const Eigen::Vector3d& position_m) const noexcept {
  const double d = weight(position_m) * parameters_.damping_ns_per_m;
  return {d, d, 0.0};
}

// ---------------------------------------------------------------------------------------------

AssistanceLaws::AssistanceLaws(const config::AssistanceParameters& parameters,
                               const config::AdmittanceParameters& nominal) noexcept
    : parameters_(parameters),
      nominal_mass_(vec(nominal.mass_kg)),
      nominal_damping_(vec(nominal.damping_ns_per_m)),
      field_(parameters.carrying.field) {}

void AssistanceLaws::compute(AssistanceLaw law, const AssistanceInputs& in,
                             AssistanceTerms& out) const noexcept {
  out = AssistanceTerms{};
  switch (law) {
    case AssistanceLaw::none:
      return;
    case AssistanceLaw::transportation:
      constrained(parameters_.transportation, in, out);
      return;
    case AssistanceLaw::positioning:
      constrained(parameters_.positioning, in, out);
      return;
    case AssistanceLaw::carrying:
      carrying(in, out);
      return;
    case AssistanceLaw::static_friction:
      static_friction(in, out);
      return;
  }
}

void AssistanceLaws::constrained(const config::ConstrainedAssistanceParameters& p,
                                 const AssistanceInputs& in, AssistanceTerms& out) const noexcept {
  // THMS §V-C1/2: f_h + f_a = scale·f_h (CT z: 0.1 → f_az = −0.9 f_hz; CP xy: 2 → f_axy = f_hxy).
  out.force_n = (vec(p.human_force_scale) - Eigen::Vector3d::Ones()).cwiseProduct(in.human_force_n);
  out.human_force_scale = vec(p.human_force_scale);
  out.master_added_damping_ns_per_m = vec(p.damping_ns_per_m);
  out.slave_added_damping_ns_per_m = vec(p.damping_ns_per_m);
}

void AssistanceLaws::carrying(const AssistanceInputs& in, AssistanceTerms& out) const noexcept {
  const auto& p = parameters_.carrying;
  // AGR §2.2: spring-damper between the cylinder's centre line and the teleoperator.
  out.force_n = field_.spring_force_n(in.teleoperator_position_m);
  const Eigen::Vector3d field_damping = field_.damping_ns_per_m(in.teleoperator_position_m);
  // AGR: "reduced by" m_a, d_a → M_a = −m_a; THMS: "reduced ... to" → M_a = m_a − M_n.
  Eigen::Vector3d added_mass;
  Eigen::Vector3d added_damping;
  if (p.mass_reduction_mode == config::MassReductionMode::by) {
    added_mass = -vec(p.mass_kg);
    added_damping = -vec(p.damping_ns_per_m);
  } else {
    added_mass = vec(p.mass_kg) - nominal_mass_;
    added_damping = vec(p.damping_ns_per_m) - nominal_damping_;
  }
  out.slave_added_mass_kg = added_mass;
  out.slave_added_damping_ns_per_m = added_damping + field_damping;
  if (p.mass_reduction_sites == config::ReductionSites::both) {
    out.master_added_mass_kg = added_mass;
    out.master_added_damping_ns_per_m = added_damping + field_damping;
  } else {
    out.master_added_damping_ns_per_m = field_damping;
  }
  // AGR §2.2: "the commanded teleoperator velocity is scaled up by a factor 1.5".
  out.slave_velocity_scale.setConstant(p.velocity_scale);
}

void AssistanceLaws::static_friction(const AssistanceInputs& in,
                                     AssistanceTerms& out) const noexcept {
  // OIR §3: f_v = k f_h for |ẋ| ≤ ε, 0 otherwise (per axis).
  const auto& p = parameters_.static_friction;
  for (Eigen::Index i = 0; i < 3; ++i) {
    const bool stuck = std::abs(in.master_velocity_m_per_s[i]) <= p.velocity_threshold_m_per_s;
    out.force_n[i] = stuck ? p.gain * in.human_force_n[i] : 0.0;
    out.human_force_scale[i] = stuck ? 1.0 + p.gain : 1.0;
  }
}

// ---------------------------------------------------------------------------------------------

AssistanceBlender::AssistanceBlender(const config::AssistanceParameters& parameters,
                                     const config::AdmittanceParameters& nominal,
                                     double period_s) noexcept
    : laws_(parameters, nominal),
      period_s_(period_s),
      blend_time_s_(std::max(parameters.blend_time_s, period_s)),
      elapsed_s_(blend_time_s_) {
  reset(AssistanceLaw::none);
}

void AssistanceBlender::reset(AssistanceLaw law) noexcept {
  target_ = law;
  weights_.fill(0.0);
  weights_[static_cast<std::size_t>(law)] = 1.0;
  start_ = weights_;
  elapsed_s_ = blend_time_s_;
  blended_ = AssistanceTerms{};
}

void AssistanceBlender::select(AssistanceLaw law) noexcept {
  if (law == target_) return;
  start_ = weights_;  // from wherever the current blend is
  target_ = law;
  elapsed_s_ = 0.0;
}

const AssistanceTerms& AssistanceBlender::step(const AssistanceInputs& in) noexcept {
  if (elapsed_s_ < blend_time_s_) {
    elapsed_s_ = std::min(elapsed_s_ + period_s_, blend_time_s_);
    const double u = elapsed_s_ / blend_time_s_;
    const double w = 0.5 * (1.0 - std::cos(std::numbers::pi * u));
    const auto t = static_cast<std::size_t>(target_);
    for (std::size_t i = 0; i < kLaws; ++i) {
      weights_[i] = (1.0 - w) * start_[i] + (i == t ? w : 0.0);
    }
    if (u >= 1.0) {  // exactly the target once the blend is over (no round-off residue)
      weights_.fill(0.0);
      weights_[t] = 1.0;
    }
  }
  blended_.set_zero();
  for (std::size_t i = 0; i < kLaws; ++i) {
    if (weights_[i] == 0.0) continue;
    laws_.compute(static_cast<AssistanceLaw>(i), in, scratch_);
    blended_.add_scaled(scratch_, weights_[i]);
  }
  return blended_;
}

}  // namespace teleassist::rt_core
