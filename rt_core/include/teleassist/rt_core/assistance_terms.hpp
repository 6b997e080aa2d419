#pragma once
// What an assistance law hands to the admittance controller [DESIGN §3.2–3.3]: the virtual
// force f_a and the changes of the admittance parameters (M_a, D_a per device) and of the
// commanded slave velocity. Plain data; the blender mixes these linearly.

#include <Eigen/Core>

namespace teleassist::rt_core {

struct AssistanceTerms {
  // f_a per axis, N: added to f_h − f_e at master and slave (AGR §3.1).
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();
  // M_a, D_a per axis (negative = reduction, CA); the effective values are M_n + M_a, D_n + D_a.
  Eigen::Vector3d master_added_mass_kg = Eigen::Vector3d::Zero();
  Eigen::Vector3d master_added_damping_ns_per_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d slave_added_mass_kg = Eigen::Vector3d::Zero();
  Eigen::Vector3d slave_added_damping_ns_per_m = Eigen::Vector3d::Zero();
  // Commanded slave velocity = scale ∘ admittance velocity, i.e. ẋ_sa = (scale − 1) ∘ ẋ_s.
  Eigen::Vector3d slave_velocity_scale = Eigen::Vector3d::Ones();
  // The share of f_h the admittance feels, κ_f: f_h + f_a = κ_f ∘ f_h for the laws whose f_a
  // scales the human force (CT/CP: human_force_scale; static friction: 1 + k while stuck), 1
  // where f_a is a field or absent. Not applied by the admittance (f_a already is): the scaled
  // passivity observer reads it (docs/control.md "Passivity observer").
  Eigen::Vector3d human_force_scale = Eigen::Vector3d::Ones();

  // Σ w_i terms_i (RT-safe).
  void set_zero() noexcept {
    force_n.setZero();
    master_added_mass_kg.setZero();
    master_added_damping_ns_per_m.setZero();
    slave_added_mass_kg.setZero();
    slave_added_damping_ns_per_m.setZero();
    slave_velocity_scale.setZero();
    human_force_scale.setZero();
  }
  void add_scaled(const AssistanceTerms& t, double w) noexcept {
    force_n += w * t.force_n;
    master_added_mass_kg += w * t.master_added_mass_kg;
    master_added_damping_ns_per_m += w * t.master_added_damping_ns_per_m;
    slave_added_mass_kg += w * t.slave_added_mass_kg;
    slave_added_damping_ns_per_m += w * t.slave_added_damping_ns_per_m;
    slave_velocity_scale += w * t.slave_velocity_scale;
    human_force_scale += w * t.human_force_scale;
  }
};

}  // namespace teleassist::rt_core
