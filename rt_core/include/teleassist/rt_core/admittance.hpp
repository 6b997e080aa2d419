#pragma once
// Position-based admittance control [DESIGN §3.2; AGR §3.1; THMS §V-B, eq. 13–15].
//
// Translation, per axis:  f = M ẍ + D ẋ,  discretised exactly for a force held constant over
// the period (zero-order hold), so it is stable for every M > 0, D ≥ 0 and every period; the
// parameters may change every cycle (assistance blending) and the coefficients are recomputed
// in place. Rotation: a quaternion mass-spring-damper holding a reference orientation
// (THMS eq. 14–15), integrated by linearly implicit Euler (unconditionally stable, see
// docs/control.md). All step functions are RT-safe: noexcept, no allocation.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>

#include "teleassist/config/control.hpp"
#include "teleassist/rt_core/assistance_terms.hpp"

namespace teleassist::rt_core {

// Exact one-period map of M v̇ + D v = f with f constant over the period h:
//   v' = a v + g1 f,   x' = x + c1 v + c2 f,
// a = e^z, g1 = (h/M) φ1(z), c1 = h φ1(z), c2 = (h²/M) φ2(z), z = −hD/M,
// φ1(z) = (e^z − 1)/z, φ2(z) = (e^z − 1 − z)/z² (series near z = 0: D = 0 is the pure mass).
struct MassDamperStep {
  double a = 1.0;
  double g1 = 0.0;
  double c1 = 0.0;
  double c2 = 0.0;
  [[nodiscard]] static MassDamperStep compute(double mass_kg, double damping_ns_per_m,
                                              double period_s) noexcept;
};

// Three independent translational axes. RT-safe.
class TranslationalAdmittance {
 public:
  explicit TranslationalAdmittance(double period_s) noexcept;

  void reset(const Eigen::Vector3d& position_m,
             const Eigen::Vector3d& velocity_m_per_s = Eigen::Vector3d::Zero()) noexcept;
  // One period with force f held constant. Returns false and leaves the state unchanged when an
  // input is not finite, a mass is not > 0 or a damping is not ≥ 0.
  bool step(const Eigen::Vector3d& force_n, const Eigen::Vector3d& mass_kg,
            const Eigen::Vector3d& damping_ns_per_m) noexcept;

  [[nodiscard]] const Eigen::Vector3d& position() const noexcept { return position_; }
  [[nodiscard]] const Eigen::Vector3d& velocity() const noexcept { return velocity_; }
  // (f − D ẋ)/M at the end of the last step.
  [[nodiscard]] const Eigen::Vector3d& acceleration() const noexcept { return acceleration_; }
  [[nodiscard]] double period_s() const noexcept { return period_s_; }

  // Command shaping (docs/control.md): after a step from (position_before, velocity_before),
  // scales the velocity down so that the commanded speed |scale ⊙ ẋ| is at most
  // min(max_speed, speed_before + max_rate·h); the position follows the shaped velocity
  // (trapezoid). Only ever removes kinetic energy of the virtual mass. True when it acted.
  bool limit_speed(const Eigen::Vector3d& position_before, const Eigen::Vector3d& velocity_before,
                   const Eigen::Vector3d& scale, double speed_before, double max_speed,
                   double max_rate) noexcept;
  // Contact shaping (docs/control.md): removes the part of the velocity that makes the commanded
  // speed into the unit direction n, (scale ⊙ ẋ)·n, exceed max_approach_speed (≥ 0); only along
  // n, so motion along or out of the contact is untouched. The position follows (trapezoid).
  // True when it acted.
  bool limit_approach(const Eigen::Vector3d& position_before,
                      const Eigen::Vector3d& velocity_before, const Eigen::Vector3d& scale,
                      const Eigen::Vector3d& direction, double max_approach_speed) noexcept;

 private:
  double period_s_;
  Eigen::Vector3d position_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_ = Eigen::Vector3d::Zero();
  // Coefficients of the last parameters, recomputed only when M or D change.
  Eigen::Vector3d mass_ = Eigen::Vector3d::Constant(-1.0);
  Eigen::Vector3d damping_ = Eigen::Vector3d::Constant(-1.0);
  MassDamperStep coefficients_[3];
};

// THMS eq. 14–15: τ = M_o ω̇ + D_o ω + K_o' ε with K_o' = 2 Eᵀ(q) K_o, q = (η, ε) the error
// quaternion between the orientation and its reference. With scalar K_o the spring torque is
// −2 K_o η ε = −K_o sin θ · axis. Angular velocity and torque in the world frame. RT-safe.
class RotationalAdmittance {
 public:
  RotationalAdmittance(const config::RotationalAdmittanceParameters& parameters,
                       double period_s) noexcept;

  void reset(const Eigen::Quaterniond& reference, const Eigen::Quaterniond& orientation,
             const Eigen::Vector3d& angular_velocity = Eigen::Vector3d::Zero()) noexcept;
  // One period with torque τ held constant; false (state unchanged) if τ is not finite.
  bool step(const Eigen::Vector3d& torque_nm) noexcept;

  [[nodiscard]] const Eigen::Quaterniond& orientation() const noexcept { return orientation_; }
  [[nodiscard]] const Eigen::Quaterniond& reference() const noexcept { return reference_; }
  [[nodiscard]] const Eigen::Vector3d& angular_velocity() const noexcept { return omega_; }
  // Rotation vector θ·axis from the reference to the orientation (world frame), |θ| ≤ π.
  [[nodiscard]] Eigen::Vector3d orientation_error() const noexcept;

 private:
  double period_s_;
  double mass_;
  double damping_;
  double stiffness_;
  double denominator_;  // M + hD + h²K of the implicit step
  Eigen::Quaterniond reference_ = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_ = Eigen::Vector3d::Zero();
};

// Command shaping [DESIGN §3.7; docs/control.md "Command shaping"]: the "recommended" limits the
// commanded translational speed is shaped to meet, well below the supervisor's "necessary" ones.
// The default is off (no bound); ControlCycle derives its limits from safety.max_velocity_m_per_s.
struct CommandShaping {
  double max_speed_m_per_s = std::numeric_limits<double>::infinity();  // |ẋ| commanded
  // Growth of the commanded speed per second (braking is never held back).
  double max_speed_rate_m_per_s2 = std::numeric_limits<double>::infinity();
  // Contact: above the soft contact force |f_e| the speed commanded into the contact (along
  // f_e, the force the slave exerts) falls linearly from max_speed to 0 at the firm one.
  double contact_soft_force_n = std::numeric_limits<double>::infinity();
  double contact_firm_force_n = std::numeric_limits<double>::infinity();
  // Break-away (docs/control.md "Break-away"): a contact force that falls by at least
  // release_force_n below its low-passed value (time constant release_time_constant_s) has
  // released a push the operator still holds. For release_hold_s after that the speed commanded
  // along the released force is at most release_speed_m_per_s, then its bound rises to
  // max_speed over release_ramp_s (½(1 − cos πu), like the assistance blend).
  double release_force_n = std::numeric_limits<double>::infinity();
  double release_time_constant_s = 0.05;
  double release_speed_m_per_s = std::numeric_limits<double>::infinity();
  double release_hold_s = 0.0;
  double release_ramp_s = 0.0;
  // The speed allowed into a contact pressed with |f_e| (max_speed when not above the soft force).
  [[nodiscard]] double max_approach_speed(double contact_force_n) const noexcept;
};

// Break-away detection (docs/control.md "Break-away"): low-passes the contact force f_e (the
// force the slave exerts) and latches a release when f_e unloads by at least
// CommandShaping::release_force_n faster than the low-pass follows; the released force
// f_low − f_e gives the direction along which the command is held slow. Every cycle in which
// the release condition holds restarts the hold, so it lasts one hold time after the contact
// force stopped vanishing. RT-safe.
class BreakAwayHold {
 public:
  BreakAwayHold(const CommandShaping& shaping, double period_s) noexcept;
  void reset() noexcept;
  // One cycle with this cycle's f_e (non-finite: ignored). Returns the speed allowed along
  // direction() this cycle: release_speed during the hold, the ramp after it, max_speed when
  // nothing is held.
  double step(const Eigen::Vector3d& environment_force_n) noexcept;
  [[nodiscard]] bool holding() const noexcept { return holding_; }
  // Unit vector along the last released force (where the released push drives the slave).
  [[nodiscard]] const Eigen::Vector3d& direction() const noexcept { return direction_; }
  [[nodiscard]] std::uint64_t releases() const noexcept { return releases_; }

 private:
  CommandShaping shaping_;
  double period_s_;
  double smoothing_;  // α = 1 − e^{−h/τ} of the low-pass
  bool started_ = false;
  bool holding_ = false;
  bool releasing_ = false;  // the release condition held in the last cycle
  double since_release_s_ = 0.0;
  Eigen::Vector3d low_passed_force_n_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction_ = Eigen::Vector3d::UnitX();
  std::uint64_t releases_ = 0;  // rising edges of the release condition
};

// Time-domain passivity observer (Hannaford & Ryu 2002, IEEE T-RA 18(1), eq. 7; for the
// two-port network Ryu, Kwon & Hannaford 2004, IEEE T-RA 20(2)), sampled every cycle:
//   master port:  E_m(n) = ΔT Σ_{k≤n} f_h(k)·ẋ_m(k)            (energy the operator puts in)
//   network:      E(n)   = E_m(n) − ΔT Σ_{k≤n} f_e(k)·ẋ_s(k)   (minus what the slave gives to
//                                                                the environment)
// f_e is the force the slave exerts on the environment, so f_e·ẋ_s > 0 is power flowing out of
// the slave port. The teleoperator is passive while E(n) ≥ 0; the master port alone can go
// negative when the environment itself gives energy (a carried weight being lowered).
//
// Scaled network (scaled teleoperation): an ideal teleoperator whose admittance feels κ_f ∘ f_h
// (CT/CP's force scaling) and whose slave moves κ_v ∘ its velocity (CA's ×1.5) delivers
// κ_f κ_v times the power it takes per axis, so E(n) rises or falls by design (CT lowering a
// weight the operator holds up: the operator absorbs ten times the power the weight gives). For
// M ẍ + D ẋ = κ_f f_h − f_e, ẋ_s = κ_v ẋ: d(½Mẋ²/κ_f)/dt = f_h ẋ − f_e ẋ_s/(κ_f κ_v) − Dẋ²/κ_f,
// so the scaled observer maps the slave port back through the scales in force that cycle,
//   E_s(n) = E_m(n) − ΔT Σ_{k≤n} Σ_i f_e,i(k) ẋ_s,i(k) / (κ_f,i(k) κ_v,i(k)),
// and judges the controller, not the scaling: E_s ≥ −(energy stored in the admittances, ½Mẋ²/κ_f,
// released at a switch) for a passive controller at any scale, = E(n) where κ_f κ_v = 1. A scale
// product that is not finite and > 0 counts as 1. RT-safe.
class PassivityObserver {
 public:
  explicit PassivityObserver(double period_s) noexcept : period_s_(period_s) {}
  void reset() noexcept {
    master_port_energy_j_ = 0.0;
    slave_port_energy_j_ = 0.0;
    scaled_slave_port_energy_j_ = 0.0;
  }
  // `port_scale`: κ_f ∘ κ_v in force this cycle (AssistanceTerms::human_force_scale ∘
  // slave_velocity_scale, blended).
  void step(const Eigen::Vector3d& human_force_n, const Eigen::Vector3d& master_velocity_m_per_s,
            const Eigen::Vector3d& environment_force_n,
            const Eigen::Vector3d& slave_velocity_m_per_s,
            const Eigen::Vector3d& port_scale = Eigen::Vector3d::Ones()) noexcept;
  [[nodiscard]] double master_port_energy_j() const noexcept { return master_port_energy_j_; }
  [[nodiscard]] double network_energy_j() const noexcept {
    return master_port_energy_j_ - slave_port_energy_j_;
  }
  [[nodiscard]] double scaled_network_energy_j() const noexcept {
    return master_port_energy_j_ - scaled_slave_port_energy_j_;
  }

 private:
  double period_s_;
  double master_port_energy_j_ = 0.0;
  double slave_port_energy_j_ = 0.0;         // ΔT Σ f_e·ẋ_s, energy out of the slave port
  double scaled_slave_port_energy_j_ = 0.0;  // ΔT Σ_i f_e,i ẋ_s,i / (κ_f,i κ_v,i)
};

// Master and slave admittances of the bilateral force-force architecture (AGR §3.1):
//   master: f_h + f_a − f_e = (M_n + M_a) ẍ_m + (D_n + D_a) ẋ_m
//   slave:  the same admittance, and the commanded slave velocity ẋ_s + ẋ_sa with
//           ẋ_sa = (scale − 1) ẋ_s (AGR: "velocities commanded by the assistance functions
//           were added to the desired velocities of the local position controller of the slave").
// Alongside runs the nominal reference M_n ẍ + D_n ẋ = f_h − f_e: the velocity the operator
// commands without assistance. The difference to the commanded slave velocity is the assistance
// velocity the CA agreement criterion needs (docs/control.md). RT-safe.
class BilateralAdmittance {
 public:
  BilateralAdmittance(const config::AdmittanceParameters& parameters, double period_s,
                      const CommandShaping& shaping = {}) noexcept;

  void reset(const Eigen::Vector3d& master_position_m,
             const Eigen::Vector3d& slave_position_m) noexcept;
  // Returns false and leaves every state unchanged when an input is not finite or an effective
  // mass is not > 0 or an effective damping not ≥ 0.
  bool step(const Eigen::Vector3d& human_force_n, const Eigen::Vector3d& environment_force_n,
            const AssistanceTerms& terms) noexcept;

  [[nodiscard]] const TranslationalAdmittance& master() const noexcept { return master_; }
  [[nodiscard]] const TranslationalAdmittance& slave() const noexcept { return slave_; }
  [[nodiscard]] const TranslationalAdmittance& nominal() const noexcept { return nominal_; }
  // Desired slave pose and velocity for the position controller (admittance + ẋ_sa).
  [[nodiscard]] Eigen::Vector3d slave_command_position() const noexcept {
    return slave_.position() + slave_offset_;
  }
  [[nodiscard]] const Eigen::Vector3d& slave_command_velocity() const noexcept {
    return slave_command_velocity_;
  }
  // ẋ_sa of the last step.
  [[nodiscard]] Eigen::Vector3d slave_assistance_velocity() const noexcept {
    return slave_command_velocity_ - slave_.velocity();
  }
  // The nominal reference's velocity and (commanded slave velocity − it).
  [[nodiscard]] const Eigen::Vector3d& human_commanded_velocity() const noexcept {
    return nominal_.velocity();
  }
  [[nodiscard]] Eigen::Vector3d assistance_velocity() const noexcept {
    return slave_command_velocity_ - nominal_.velocity();
  }
  // Cycles in which the shaping held the master's or the slave's command back (telemetry).
  [[nodiscard]] std::uint64_t shaped_cycles() const noexcept { return shaped_cycles_; }
  // The break-away detector (docs/control.md "Break-away").
  [[nodiscard]] const BreakAwayHold& break_away() const noexcept { return break_away_; }

 private:
  Eigen::Vector3d nominal_mass_;
  Eigen::Vector3d nominal_damping_;
  CommandShaping shaping_;
  TranslationalAdmittance master_;
  TranslationalAdmittance slave_;
  TranslationalAdmittance nominal_;
  BreakAwayHold break_away_;
  Eigen::Vector3d slave_offset_ = Eigen::Vector3d::Zero();  // ∫ ẋ_sa dt
  Eigen::Vector3d slave_command_velocity_ = Eigen::Vector3d::Zero();
  std::uint64_t shaped_cycles_ = 0;
};

}  // namespace teleassist::rt_core
