#pragma once
// Admittance control and assistance laws [DESIGN §3.2–3.3; AGR §2.2, §3.1; THMS §V-B, §V-C;
// OIR §3]. Plain data, SI units; ranges (and the discrete stability conditions) are checked by
// the `control` section of the loader (section_control.cpp) and listed in
// docs/configuration.md. The decisions behind the defaults are in docs/control.md.

#include <array>

#include "teleassist/config/enum_names.hpp"

namespace teleassist::config {

// One value per translational axis x, y, z. In the file a scalar means "the same on every axis".
using AxisValues = std::array<double, 3>;

// ---------------------------------------------------------------------------------------------
// admittance [AGR §3.1, THMS §V-B]

// THMS eq. 14–15: orientation held by a quaternion mass-spring-damper, the same value on every
// rotational axis. Integrated by (linearly) implicit Euler, stable for every accepted value.
struct RotationalAdmittanceParameters {
  double mass_kgm2 = 0.02;             // M_o; > 0
  double damping_nms_per_rad = 4.0;    // D_o; ≥ 0
  double stiffness_nm_per_rad = 40.0;  // K_o; > 0 (K_o = 0 would not hold the orientation)
  friend bool operator==(const RotationalAdmittanceParameters&,
                         const RotationalAdmittanceParameters&) = default;
};

// Nominal translational admittance M_n ẍ + D_n ẋ = f per axis (AGR §3.1: 12 kg, 70 Ns/m).
struct AdmittanceParameters {
  AxisValues mass_kg = {12.0, 12.0, 12.0};           // M_n; each > 0
  AxisValues damping_ns_per_m = {70.0, 70.0, 70.0};  // D_n; each ≥ 0
  RotationalAdmittanceParameters rotation;
  friend bool operator==(const AdmittanceParameters&, const AdmittanceParameters&) = default;
};

// ---------------------------------------------------------------------------------------------
// assistance [AGR §2.2, THMS §V-C, OIR §3]

enum class AssistanceLaw { none, transportation, positioning, carrying, static_friction };
inline constexpr int kAssistanceLawCount = 5;
inline constexpr EnumName<AssistanceLaw> kAssistanceLawNames[] = {
    {AssistanceLaw::none, "none"},
    {AssistanceLaw::transportation, "transportation"},
    {AssistanceLaw::positioning, "positioning"},
    {AssistanceLaw::carrying, "carrying"},
    {AssistanceLaw::static_friction, "static_friction"},
};

// CT and CP: added damping and a per-axis scale of the human force, f_a = (scale − 1) f_h.
// CT: scale z = 0.1 (f_az = −0.9 f_hz); CP: additionally x, y = 2 (f_axy = f_hxy).
struct ConstrainedAssistanceParameters {
  AxisValues damping_ns_per_m = {30.0, 30.0, 30.0};  // d_a; each ≥ 0
  AxisValues human_force_scale = {1.0, 1.0, 0.1};    // each [0, 10]
  friend bool operator==(const ConstrainedAssistanceParameters&,
                         const ConstrainedAssistanceParameters&) = default;
};

// CA mass/damping change: `by` (AGR: M_n − m_a, D_n − d_a) or `to` (THMS: M = m_a, D = d_a).
enum class MassReductionMode { by, to };
inline constexpr EnumName<MassReductionMode> kMassReductionModeNames[] = {
    {MassReductionMode::by, "by"},
    {MassReductionMode::to, "to"},
};
// Where the CA mass/damping change applies: both devices (AGR's two equations) or the slave only
// (THMS: "on the slave site").
enum class ReductionSites { both, slave };
inline constexpr EnumName<ReductionSites> kReductionSitesNames[] = {
    {ReductionSites::both, "both"},
    {ReductionSites::slave, "slave"},
};

// CA potential field: a vertical cylinder around the position registered at the first grasp;
// inside it a spring-damper pulls the teleoperator to the centre line (x, y only). Over the
// capture band outside the rim the pull fades linearly to zero (0 = hard edge at the rim).
struct PotentialFieldParameters {
  double diameter_m = 0.12;          // > 0
  double stiffness_n_per_m = 200.0;  // k_pf; ≥ 0
  double damping_ns_per_m = 25.0;    // d_pf; ≥ 0
  double capture_band_m = 0.06;      // ≥ 0; not in the seeds, see docs/control.md
  friend bool operator==(const PotentialFieldParameters&,
                         const PotentialFieldParameters&) = default;
};

struct CarryingAssistanceParameters {
  PotentialFieldParameters field;
  double velocity_scale = 1.5;  // commanded slave velocity × this (AGR); (0, 10]
  MassReductionMode mass_reduction_mode = MassReductionMode::by;  // AGR, see docs/control.md
  ReductionSites mass_reduction_sites = ReductionSites::both;
  AxisValues mass_kg = {2.0, 2.0, 2.0};              // m_a; `by`: < M_n, `to`: > 0
  AxisValues damping_ns_per_m = {50.0, 50.0, 50.0};  // d_a; `by`: ≤ D_n, `to`: ≥ 0
  friend bool operator==(const CarryingAssistanceParameters&,
                         const CarryingAssistanceParameters&) = default;
};

// OIR §3: f_a = k f_h while |ẋ| ≤ ε, else 0 (per axis, ẋ of the master). OIR gives no values.
struct StaticFrictionParameters {
  double gain = 1.0;                          // k; [0, 10]
  double velocity_threshold_m_per_s = 0.005;  // ε; ≥ 0
  friend bool operator==(const StaticFrictionParameters&,
                         const StaticFrictionParameters&) = default;
};

// Which law each classified task switches on (idle always selects none).
struct TaskAssistanceParameters {
  AssistanceLaw transportation = AssistanceLaw::transportation;
  AssistanceLaw positioning = AssistanceLaw::positioning;
  AssistanceLaw carrying = AssistanceLaw::carrying;
  friend bool operator==(const TaskAssistanceParameters&,
                         const TaskAssistanceParameters&) = default;
};

// Experiments with a fixed assistance (`teleassist simulate --assistance`, DESIGN §10):
// `automatic` ("auto") = the law of the classified and corrected task (normal operation);
// otherwise the law is fixed regardless of the label: the law task_assistance maps the named
// task to while an object is held (operator input `grasp`), none while not; `none` = never any
// assistance. The classification, DC and the correction still run and are recorded.
enum class ForcedAssistance { automatic, none, transportation, positioning, carrying };
inline constexpr EnumName<ForcedAssistance> kForcedAssistanceNames[] = {
    {ForcedAssistance::automatic, "auto"},
    {ForcedAssistance::none, "none"},
    {ForcedAssistance::transportation, "transportation"},
    {ForcedAssistance::positioning, "positioning"},
    {ForcedAssistance::carrying, "carrying"},
};

struct AssistanceParameters {
  double blend_time_s = 0.02;  // switching blend (DESIGN §3.3); [1/sample_rate_hz, 10]
  TaskAssistanceParameters task_assistance;
  ForcedAssistance forced = ForcedAssistance::automatic;
  ConstrainedAssistanceParameters transportation{{30.0, 30.0, 30.0}, {1.0, 1.0, 0.1}};  // CT
  ConstrainedAssistanceParameters positioning{{30.0, 30.0, 30.0}, {2.0, 2.0, 0.1}};     // CP
  CarryingAssistanceParameters carrying;                                                // CA
  StaticFrictionParameters static_friction;                                             // OIR
  friend bool operator==(const AssistanceParameters&, const AssistanceParameters&) = default;
};

struct ControlParameters {
  AdmittanceParameters admittance;
  AssistanceParameters assistance;
  friend bool operator==(const ControlParameters&, const ControlParameters&) = default;
};

[[nodiscard]] constexpr std::string_view to_string(AssistanceLaw v) noexcept {
  return enum_name<AssistanceLaw>(kAssistanceLawNames, v);
}
[[nodiscard]] constexpr std::string_view to_string(ForcedAssistance v) noexcept {
  return enum_name<ForcedAssistance>(kForcedAssistanceNames, v);
}
[[nodiscard]] constexpr std::string_view to_string(MassReductionMode v) noexcept {
  return enum_name<MassReductionMode>(kMassReductionModeNames, v);
}
[[nodiscard]] constexpr std::string_view to_string(ReductionSites v) noexcept {
  return enum_name<ReductionSites>(kReductionSitesNames, v);
}

}  // namespace teleassist::config
