#pragma once
// Assistance laws and their blending [DESIGN §3.3; AGR §2.2; THMS §V-C; OIR §3].
//
//   CT  (transportation): D_a = d_a on every axis, f_a = (scale − 1) f_h with scale z = 0.1,
//       i.e. f_az = −0.9 f_hz.
//   CP  (positioning): as CT, plus scale x, y = 2, i.e. f_axy = f_hxy.
//   CA  (carrying): cylindrical attracting potential field (spring to the centre line, damper)
//       around the position registered at the first grasp; commanded slave velocity × 1.5;
//       nominal mass/damping reduced `by` m_a, d_a (AGR) or `to` m_a, d_a (THMS).
//   static friction compensation (OIR): f_a = k f_h while |ẋ| ≤ ε, else 0.
//   none: all terms zero.
// Switching blends the terms of the old and the new law over blend_time_s with a raised-cosine
// weight, so f_a, M, D and the velocity scale never step (docs/control.md). RT-safe: every
// member function called in the loop is noexcept and allocates nothing.

#include <Eigen/Core>
#include <array>

#include "teleassist/classifier_service/task.hpp"
#include "teleassist/config/control.hpp"
#include "teleassist/rt_core/assistance_terms.hpp"

namespace teleassist::rt_core {

using config::AssistanceLaw;

// The law a classified task switches on (idle: none).
[[nodiscard]] AssistanceLaw law_for_task(classifier::Task task,
                                         const config::TaskAssistanceParameters& map) noexcept;

// The law the cycle selects (control.assistance.forced): `automatic` → law_for_task(task);
// a forced task → its law while an object is held (`grasp`), none while not, whatever the label
// says; forced `none` → none. The forced law is what experiments compare assisted and
// unassisted runs with (teleassist simulate --assistance, docs/simulation.md).
[[nodiscard]] AssistanceLaw selected_law(classifier::Task task, bool grasp,
                                         config::ForcedAssistance forced,
                                         const config::TaskAssistanceParameters& map) noexcept;

// What the laws read from the current cycle.
struct AssistanceInputs {
  Eigen::Vector3d human_force_n = Eigen::Vector3d::Zero();            // f_h, gravity-compensated
  Eigen::Vector3d master_velocity_m_per_s = Eigen::Vector3d::Zero();  // ẋ_m (static friction ε)
  Eigen::Vector3d teleoperator_position_m = Eigen::Vector3d::Zero();  // slave, for the CA field
};

// CA potential field: a vertical cylinder (axis ∥ z) through the registered position.
// Inside (horizontal distance r ≤ R = diameter/2) a spring k pulls to the centre line and a
// damper d acts on the horizontal velocity; over the capture band b outside the rim both fade
// linearly to zero (b = 0: hard edge); beyond it the field is off. Unregistered or at a
// non-finite position: off.
class CylindricalPotentialField {
 public:
  explicit CylindricalPotentialField(const config::PotentialFieldParameters& parameters) noexcept;

  // Registers the centre line at the first grasp; later calls are ignored until clear().
  // Returns whether this call registered it.
  bool register_field(const Eigen::Vector3d& position_m) noexcept;
  void clear() noexcept { registered_ = false; }
  [[nodiscard]] bool registered() const noexcept { return registered_; }
  [[nodiscard]] const Eigen::Vector2d& centre_m() const noexcept { return centre_; }

  // Field weight at the teleoperator position: 1 inside, linear fade over the band, 0 beyond.
  [[nodiscard]] double weight(const Eigen::Vector3d& position_m) const noexcept;
  // Spring force −k w(r) (p_xy − c), z = 0.
  [[nodiscard]] Eigen::Vector3d spring_force_n(const Eigen::Vector3d& position_m) const noexcept;
  // Damping w(r) d on x and y, 0 on z (applied as added damping, so it is integrated exactly).
  [[nodiscard]] Eigen::Vector3d damping_ns_per_m(const Eigen::Vector3d& position_m) const noexcept;

 private:
  config::PotentialFieldParameters parameters_;
  bool registered_ = false;
  Eigen::Vector2d centre_ = Eigen::Vector2d::Zero();
};

// The five laws over one parameter set (plus the CA field state).
class AssistanceLaws {
 public:
  AssistanceLaws(const config::AssistanceParameters& parameters,
                 const config::AdmittanceParameters& nominal) noexcept;

  // Terms of `law` for the current inputs. RT-safe.
  void compute(AssistanceLaw law, const AssistanceInputs& in, AssistanceTerms& out) const noexcept;

  [[nodiscard]] CylindricalPotentialField& field() noexcept { return field_; }
  [[nodiscard]] const CylindricalPotentialField& field() const noexcept { return field_; }
  [[nodiscard]] const config::AssistanceParameters& parameters() const noexcept {
    return parameters_;
  }

 private:
  void constrained(const config::ConstrainedAssistanceParameters& p, const AssistanceInputs& in,
                   AssistanceTerms& out) const noexcept;
  void carrying(const AssistanceInputs& in, AssistanceTerms& out) const noexcept;
  void static_friction(const AssistanceInputs& in, AssistanceTerms& out) const noexcept;

  config::AssistanceParameters parameters_;
  Eigen::Vector3d nominal_mass_;
  Eigen::Vector3d nominal_damping_;
  CylindricalPotentialField field_;
};

// Switches between laws without steps: each law has a weight (they sum to 1); select() starts a
// blend from the current weights (also in the middle of a blend) towards the selected law, with
// w(u) = ½(1 − cos πu), u = elapsed/blend_time. The output is Σ w_i terms_i, each law evaluated
// on the current inputs. Per cycle a weight moves by at most (π/2)·period/blend_time.
class AssistanceBlender {
 public:
  AssistanceBlender(const config::AssistanceParameters& parameters,
                    const config::AdmittanceParameters& nominal, double period_s) noexcept;

  // The law the agreement criterion and the classifier see as active from now on (the blend
  // target). Selecting the current target again does nothing. RT-safe.
  void select(AssistanceLaw law) noexcept;
  // Advances the blend by one period and returns the blended terms. RT-safe.
  const AssistanceTerms& step(const AssistanceInputs& in) noexcept;
  // Immediately the given law, no blend (start-up, safe stop recovery). RT-safe.
  void reset(AssistanceLaw law = AssistanceLaw::none) noexcept;

  [[nodiscard]] AssistanceLaw active() const noexcept { return target_; }
  [[nodiscard]] bool blending() const noexcept { return elapsed_s_ < blend_time_s_; }
  [[nodiscard]] double weight(AssistanceLaw law) const noexcept {
    return weights_[static_cast<std::size_t>(law)];
  }
  [[nodiscard]] const AssistanceTerms& terms() const noexcept { return blended_; }
  [[nodiscard]] AssistanceLaws& laws() noexcept { return laws_; }
  [[nodiscard]] const AssistanceLaws& laws() const noexcept { return laws_; }

 private:
  static constexpr std::size_t kLaws = config::kAssistanceLawCount;
  AssistanceLaws laws_;
  double period_s_;
  double blend_time_s_;
  double elapsed_s_;
  AssistanceLaw target_ = AssistanceLaw::none;
  std::array<double, kLaws> start_{};
  std::array<double, kLaws> weights_{};
  AssistanceTerms scratch_;
  AssistanceTerms blended_;
};

}  // namespace teleassist::rt_core
