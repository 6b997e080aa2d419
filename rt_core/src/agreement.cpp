#include "teleassist/rt_core/agreement.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace teleassist::rt_core {

namespace {
int sign(double v) noexcept {
  return (v > 0.0) - (v < 0.0);
}
}  // namespace

double interactive_force(double human, double assistance) noexcept {
  // A non-finite sample is no evidence of disagreement (the safety supervisor acts on it); without
  // this, sign(NaN) = 0 would turn a NaN human force into f_i = −f_a.
  if (!std::isfinite(human) || !std::isfinite(assistance)) return 0.0;
  // AGR eq. 1
  if (sign(human) == sign(assistance)) return 0.0;
  return std::abs(human) <= std::abs(assistance) ? human : -assistance;
}

Eigen::Vector3d interactive_force(const Eigen::Vector3d& human,
                                  const Eigen::Vector3d& assistance) noexcept {
  return {interactive_force(human.x(), assistance.x()),
          interactive_force(human.y(), assistance.y()),
          interactive_force(human.z(), assistance.z())};
}

// ---------------------------------------------------------------------------------------------

InteractiveAcceleration::InteractiveAcceleration(double lowpass_hz, double period_s) noexcept
    : period_s_(period_s), alpha_(-std::expm1(-2.0 * std::numbers::pi * lowpass_hz * period_s)) {}

void InteractiveAcceleration::reset() noexcept {
  primed_ = false;
  velocity_.setZero();
  filtered_.setZero();
}

const Eigen::Vector3d& InteractiveAcceleration::update(
    const Eigen::Vector3d& human_velocity, const Eigen::Vector3d& assistance_velocity) noexcept {
  // A bad sample is skipped: the filter keeps its state and the difference its last value.
  if (!human_velocity.allFinite() || !assistance_velocity.allFinite()) return filtered_;
  // AGR §2.5: interactive velocities "defined in the same way as the interactive forces".
  const Eigen::Vector3d v = interactive_force(human_velocity, assistance_velocity);
  if (primed_) {
    const Eigen::Vector3d raw = (v - velocity_) / period_s_;
    filtered_ += alpha_ * (raw - filtered_);
  }
  velocity_ = v;
  primed_ = true;
  return filtered_;
}

// ---------------------------------------------------------------------------------------------

AgreementCriterion::AgreementCriterion(const config::AgreementParameters& parameters,
                                       double period_s) noexcept
    : parameters_(parameters), acceleration_(parameters.carrying.lowpass_hz, period_s) {}

void AgreementCriterion::reset() noexcept {
  acceleration_.reset();
  force_.setZero();
  dc_ = false;
}

bool AgreementThresholdsInput::valid() const noexcept {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  return (!has_transportation || positive(transportation_force_n)) &&
         (!has_positioning || positive(positioning_force_n)) &&
         (!has_carrying || std::all_of(carrying_acceleration_m_per_s2.begin(),
                                       carrying_acceleration_m_per_s2.end(), positive));
}

bool AgreementCriterion::set_thresholds(const AgreementThresholdsInput& t) noexcept {
  if (!t.valid()) return false;
  if (t.has_transportation)
    parameters_.transportation.interactive_force_n = t.transportation_force_n;
  if (t.has_positioning) parameters_.positioning.interactive_force_n = t.positioning_force_n;
  if (t.has_carrying) {
    const Vec3& a = t.carrying_acceleration_m_per_s2;
    parameters_.carrying.interactive_acceleration_m_per_s2 = Eigen::Vector3d(a[0], a[1], a[2]);
  }
  return true;
}

bool AgreementCriterion::evaluate(config::AssistanceLaw active,
                                  const AgreementSignals& s) noexcept {
  force_ = rt_core::interactive_force(s.human_force_n, s.assistance_force_n);
  const Eigen::Vector3d& acceleration =
      acceleration_.update(s.human_velocity_m_per_s, s.assistance_velocity_m_per_s);
  dc_ = false;
  if (!parameters_.enabled) return dc_;
  const auto exceeds_force = [this](const config::ForceAgreementParameters& p) {
    for (Eigen::Index k = 0; k < 3; ++k) {
      if (p.axes[static_cast<std::size_t>(k)] && std::abs(force_[k]) >= p.interactive_force_n) {
        return true;
      }
    }
    return false;
  };
  switch (active) {
    case config::AssistanceLaw::none:
      break;
    case config::AssistanceLaw::transportation:
      dc_ = exceeds_force(parameters_.transportation);  // AGR eq. 2, DT_z^T2 = 17.8 N
      break;
    case config::AssistanceLaw::positioning:
    case config::AssistanceLaw::static_friction:
      dc_ = exceeds_force(parameters_.positioning);  // AGR eq. 2, DT_z^T3 = 19.8 N
      break;
    case config::AssistanceLaw::carrying: {
      const auto& p = parameters_.carrying;  // AGR eq. 2 on ẍ_i, DT = [1.2, 1.2, 1.2]
      for (Eigen::Index k = 0; k < 3; ++k) {
        if (p.axes[static_cast<std::size_t>(k)] &&
            std::abs(acceleration[k]) >= p.interactive_acceleration_m_per_s2[k]) {
          dc_ = true;
        }
      }
      break;
    }
  }
  return dc_;
}

// ---------------------------------------------------------------------------------------------

CorrectionStateMachine::CorrectionStateMachine(const config::AgreementParameters& parameters,
                                               double period_s) noexcept
    : enabled_(parameters.enabled),
      timer_cycles_(
          std::max<std::int64_t>(1, std::llround(parameters.adaptation_timer_s / period_s))) {}

void CorrectionStateMachine::reset() noexcept {
  mode_ = Mode::normal;
  previous_dc_ = false;
  elapsed_cycles_ = 0;
}

classifier::Task CorrectionStateMachine::step(const TaskRanking& ranking, bool dc) noexcept {
  const bool rising_edge = dc && !previous_dc_;
  previous_dc_ = dc;
  if (!enabled_) {
    output_ = ranking.first;
    return output_;
  }
  switch (mode_) {
    case Mode::normal:
      if (rising_edge) {
        // AGR Fig. 4: nominate the runner-up, remember the classification that caused it.
        mode_ = Mode::correction;
        entry_first_ = ranking.first;
        entry_second_ = ranking.second;
        elapsed_cycles_ = 0;
        output_ = entry_second_;
      } else {
        output_ = ranking.first;
      }
      break;
    case Mode::correction:
      ++elapsed_cycles_;
      if (ranking.first != entry_first_ ||
          (elapsed_cycles_ >= timer_cycles_ && dc)) {  // classifier moved on / wrong trigger
        mode_ = Mode::normal;
        output_ = ranking.first;
      } else {
        output_ = entry_second_;
      }
      break;
  }
  return output_;
}

}  // namespace teleassist::rt_core
