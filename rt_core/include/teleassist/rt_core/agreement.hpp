#pragma once
// Agreement criterion and task-classification correction [DESIGN §3.5; AGR §2.4–2.5, Fig. 4].
//
//   interactive_force      AGR eq. 1, per axis
//   InteractiveAcceleration  derivative of the interactive velocity (eq. 1 between the
//                          human-commanded and the assistance velocity), first-order low-pass
//   AgreementCriterion     AGR eq. 2 with the thresholds of the currently active assistance
//   CorrectionStateMachine AGR Fig. 4: NORMAL / CORRECTION
// All per-cycle functions are RT-safe: noexcept, no allocation.

#include <Eigen/Core>
#include <cstdint>

#include "teleassist/classifier_service/task.hpp"
#include "teleassist/config/control.hpp"
#include "teleassist/config/parameters.hpp"
#include "teleassist/rt_core/cycle_io.hpp"

namespace teleassist::rt_core {

// AGR eq. 1 for one axis: f_h if sign(f_h) ≠ sign(f_a) ∧ |f_h| ≤ |f_a|; −f_a if
// sign(f_h) ≠ sign(f_a) ∧ |f_h| > |f_a|; else 0. sign(0) = 0, so a zero partner gives 0 (the
// other partner's force moves the object, it is not compressed against anything). A non-finite
// input gives 0.
[[nodiscard]] double interactive_force(double human, double assistance) noexcept;
[[nodiscard]] Eigen::Vector3d interactive_force(const Eigen::Vector3d& human,
                                                const Eigen::Vector3d& assistance) noexcept;

// ẍ_i: backward difference of the interactive velocity ẋ_i (eq. 1 applied to the human-commanded
// and the assistance velocity), low-passed by a first-order filter discretised exactly,
// y' = y + α (u − y), α = 1 − e^{−2π f_c h} (AGR: cut-off 8 Hz). The first sample after reset
// only primes the difference (output 0).
class InteractiveAcceleration {
 public:
  InteractiveAcceleration(double lowpass_hz, double period_s) noexcept;
  void reset() noexcept;
  const Eigen::Vector3d& update(const Eigen::Vector3d& human_velocity,
                                const Eigen::Vector3d& assistance_velocity) noexcept;
  [[nodiscard]] const Eigen::Vector3d& interactive_velocity() const noexcept { return velocity_; }
  [[nodiscard]] const Eigen::Vector3d& filtered() const noexcept { return filtered_; }
  [[nodiscard]] double alpha() const noexcept { return alpha_; }

 private:
  double period_s_;
  double alpha_;
  bool primed_ = false;
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d filtered_ = Eigen::Vector3d::Zero();
};

// Signals of one cycle for the criterion.
struct AgreementSignals {
  Eigen::Vector3d human_force_n = Eigen::Vector3d::Zero();                // f_h
  Eigen::Vector3d assistance_force_n = Eigen::Vector3d::Zero();           // f_a acting this cycle
  Eigen::Vector3d human_velocity_m_per_s = Eigen::Vector3d::Zero();       // nominal reference
  Eigen::Vector3d assistance_velocity_m_per_s = Eigen::Vector3d::Zero();  // commanded − nominal
};

// AGR eq. 2: DC = 1 when |f_ik| ≥ DT_k on any evaluated axis k of the active assistance:
//   transportation / positioning: interactive force, their axes and DT (AGR: z, 17.8 / 19.8 N);
//   carrying: filtered interactive acceleration, per-axis DT (AGR: 1.2 on x, y, z);
//   static_friction: the positioning thresholds (it is the positioning assistance of OIR);
//   none: DC = 0.
// The interactive acceleration filter runs every cycle whatever the active law, so switching to
// CA does not start it from a transient. DC = 0 when the criterion is disabled.
class AgreementCriterion {
 public:
  AgreementCriterion(const config::AgreementParameters& parameters, double period_s) noexcept;
  void reset() noexcept;
  bool evaluate(config::AssistanceLaw active, const AgreementSignals& signals) noexcept;
  // The model file's DT [AGR §2.5] in place of the configured ones (axes, filter and timer stay
  // as configured); from the next evaluate() on. Returns false and changes nothing unless
  // thresholds.valid(). RT-safe.
  bool set_thresholds(const AgreementThresholdsInput& thresholds) noexcept;
  [[nodiscard]] const config::AgreementParameters& parameters() const noexcept {
    return parameters_;
  }

  [[nodiscard]] bool disagreement() const noexcept { return dc_; }
  [[nodiscard]] const Eigen::Vector3d& interactive_force() const noexcept { return force_; }
  [[nodiscard]] const Eigen::Vector3d& interactive_acceleration() const noexcept {
    return acceleration_.filtered();
  }

 private:
  config::AgreementParameters parameters_;
  InteractiveAcceleration acceleration_;
  Eigen::Vector3d force_ = Eigen::Vector3d::Zero();
  bool dc_ = false;
};

// T(1) and T(2) of the current ranking (DESIGN §3.4): best and runner-up.
struct TaskRanking {
  classifier::Task first = classifier::Task::idle;
  classifier::Task second = classifier::Task::idle;
};

// AGR Fig. 4 (DESIGN §3.5), one step per cycle:
//   NORMAL: output T(1). Rising edge of DC → CORRECTION: remember T(1), output T(2) (both as at
//           entry), start the adaptation timer.
//   CORRECTION: current T(1) ≠ T(1) at entry → NORMAL. Else timer expired and DC still 1 →
//           NORMAL (wrongly triggered). Else keep T(2) at entry.
// On leaving, the output is the current T(1) in the same cycle. A new correction needs a new
// rising edge of DC; edges during CORRECTION are ignored. Disabled: always T(1).
class CorrectionStateMachine {
 public:
  enum class Mode : std::uint8_t { normal, correction };

  CorrectionStateMachine(const config::AgreementParameters& parameters, double period_s) noexcept;
  void reset() noexcept;
  classifier::Task step(const TaskRanking& ranking, bool dc) noexcept;

  [[nodiscard]] Mode mode() const noexcept { return mode_; }
  [[nodiscard]] classifier::Task output() const noexcept { return output_; }
  // Timer length in cycles (adaptation_timer_s rounded to whole periods, at least 1).
  [[nodiscard]] std::int64_t timer_cycles() const noexcept { return timer_cycles_; }
  [[nodiscard]] std::int64_t cycles_in_correction() const noexcept { return elapsed_cycles_; }

 private:
  bool enabled_;
  std::int64_t timer_cycles_;
  Mode mode_ = Mode::normal;
  bool previous_dc_ = false;
  classifier::Task entry_first_ = classifier::Task::idle;
  classifier::Task entry_second_ = classifier::Task::idle;
  classifier::Task output_ = classifier::Task::idle;
  std::int64_t elapsed_cycles_ = 0;
};

}  // namespace teleassist::rt_core
