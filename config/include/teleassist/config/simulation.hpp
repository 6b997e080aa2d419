#pragma once
// Simulation section [DESIGN §8]: the HIL plant's environment of each scenario, the phase
// timing and the operator model's parameter sets (profiles). Plain data, SI units; ranges are
// checked by the `simulation` section of the loader (section_simulation.cpp) and listed in
// docs/configuration.md. What the plant does with them: docs/hil.md.
//
// Positions are in the slave's base frame, relative to the slave's home tool position (FK of
// devices.slave.home), so the geometry follows the configured devices.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/config/enum_names.hpp"
#include "teleassist/config/yaml_reader.hpp"

namespace teleassist::config {

// Coulomb + viscous friction with a stick (presliding) spring, so that a position-controlled
// tool can stick: while stuck F = −k_s (x − x_anchor) − d_s ẋ up to μs·N, then sliding
// F = −sign(ẋ)(μk·N) − c_v ẋ until |ẋ| < stick velocity and the spring force ≤ μs·N again.
struct FrictionParameters {
  double static_coefficient = 0.5;          // μs; [0, 5]
  double kinetic_coefficient = 0.2;         // μk; [0, μs]
  double viscous_ns_per_m = 0.0;            // c_v (OIR μv); [0, 1000]
  double stick_stiffness_n_per_m = 5000.0;  // k_s; (0, 1e6]
  double stick_damping_ns_per_m = 250.0;    // d_s; [0, 1e5]
  double stick_velocity_m_per_s = 0.002;    // |ẋ| below which sliding sticks again; (0, 1]
  friend bool operator==(const FrictionParameters&, const FrictionParameters&) = default;
};

// The rack slot of the hard-drive scenario.
struct SlotParameters {
  // Grasp point of the drive fully inserted, relative to the slave's home tool position.
  std::array<double, 3> inserted_offset_m = {0.0, 0.0, 0.0};
  // Direction the drive moves when pulled out (normalised on load; horizontal, non-zero).
  std::array<double, 3> pull_direction = {-1.0, 0.0, 0.0};
  double length_m = 0.12;      // travel from fully inserted to free; (0, 0.5]
  double clearance_m = 0.001;  // lateral play each side of the centre line; [0, 0.01]
  // Lateral error at the mouth that still enters (lead-in chamfer); [clearance, 0.05].
  double entry_tolerance_m = 0.005;
  // Rack face around the mouth, each side; (entry_tolerance, 1].
  double face_half_extent_m = 0.1;
  double wall_stiffness_n_per_m = 10000.0;  // walls, end stop and rack face; (0, 1e6]
  double wall_damping_ns_per_m = 100.0;     // [0, 1e4]
  FrictionParameters friction{0.3, 0.2, 5.0, 5000.0, 250.0, 0.002};  // drive on the rails
  double connector_length_m = 0.01;        // last travel where the connector engages; [0, length)
  double connector_friction_factor = 3.0;  // μs, μk × this in the connector zone; [1, 20]
  friend bool operator==(const SlotParameters&, const SlotParameters&) = default;
};

// Where the drive is exchanged: a horizontal surface the drive is put down on.
struct ExchangePlaceParameters {
  // Grasp point of a drive resting on the surface, relative to the slave's home tool position.
  std::array<double, 3> offset_m = {-0.05, 0.25, -0.05};
  std::array<double, 2> half_extent_m = {0.15, 0.15};  // of the surface in x, y; each > 0
  double grasp_height_m = 0.02;        // grasp point above the drive's bottom face; [0, 0.2]
  double stiffness_n_per_m = 10000.0;  // (0, 1e6]
  double damping_ns_per_m = 100.0;     // [0, 1e4]
  FrictionParameters friction{0.4, 0.3, 2.0, 5000.0, 250.0, 0.002};
  friend bool operator==(const ExchangePlaceParameters&, const ExchangePlaceParameters&) = default;
};

// A [min, max] range a value is drawn from, uniformly, per trial (seeded).
struct UniformRange {
  double min = 0.0;
  double max = 0.0;
  friend bool operator==(const UniformRange&, const UniformRange&) = default;
};

struct HardDriveSimulationParameters {
  double object_mass_kg = 1.5;       // drive in its sled; [0, 10]
  double lift_height_m = 0.06;       // carry path height above the slot mouth / surface; [0, 0.3]
  double grasp_tolerance_m = 0.015;  // closing the gripper grasps a drive this close; (0, 0.1]
  SlotParameters slot;
  ExchangePlaceParameters exchange;
  // Motion time of each phase (min-jerk duration before speed_scale), s; each in (0, 60].
  UniformRange pull_out_s{2.5, 4.0};
  UniformRange carry_s{4.0, 5.5};
  UniformRange swap_s{2.0, 3.0};  // release, grasp the new one (idle)
  UniformRange insert_s{2.5, 4.0};
  UniformRange align_s{1.5, 2.5};
  UniformRange release_s{1.0, 1.5};
  double settle_s = 0.6;  // hold at each phase goal before the next phase; [0, 10]
  friend bool operator==(const HardDriveSimulationParameters&,
                         const HardDriveSimulationParameters&) = default;
};

struct SlidingObjectSimulationParameters {
  double object_mass_kg = 3.0;  // OIR §3 (the admittance renders the inertia; N = m·g); (0, 50]
  FrictionParameters friction;  // OIR §3: μs 0.5, μk 0.2, μv 0
  int phases = 8;  // transportation/positioning phases, randomly concatenated; [1, 1000]
  UniformRange transportation_distance_m{0.12, 0.22};  // long moves; > 0
  UniformRange positioning_distance_m{0.01, 0.04};     // short precise moves; > 0
  UniformRange transportation_s{1.5, 2.5};
  UniformRange positioning_s{1.2, 2.0};
  double travel_limit_m = 0.25;  // |goal − home| along the axis; > 0, inside joint + workspace
  double settle_s = 0.6;         // [0, 10]
  friend bool operator==(const SlidingObjectSimulationParameters&,
                         const SlidingObjectSimulationParameters&) = default;
};

// One operator parameter set. f_h = K(e)(x_ref − x_m(t−τ)) + D(ẋ_ref − ẋ_m(t−τ)) + f_p + f_ff
// + noise (with intrinsic_share ι: that share of K and D acts on x_m(t), ẋ_m(t) instead), K(e) =
// K·min(1 + stiffening·|e|, max_stiffness_factor), ḟ_p = K(e)·e / T_p (the operator pushes harder
// while an error persists; |f_p| ≤ max_force_n / 2 and per axis ≤ persistence_ratio·K(e)|e|).
struct OperatorProfile {
  std::string name;
  double stiffness_n_per_m = 300.0;  // K; (0, 5000]
  double damping_ns_per_m = 80.0;    // D; [0, 500]
  double speed_scale = 1.0;          // phase motion times ÷ this; [0.2, 5]
  double force_noise_n = 0.3;        // white force noise, σ per sample; [0, 20]
  double reaction_delay_s = 0.08;    // τ; [0, 0.5]
  double tremor_n = 0.3;             // band-limited tremor amplitude (σ); [0, 20]
  double tremor_hz = 10.0;           // tremor band centre (8–12 Hz physiological); [1, 30]
  double drift_n = 0.5;  // slow random-walk force (σ of the stationary process); [0, 20]
  double drift_time_constant_s = 2.0;  // (0, 100]
  double stiffening_per_m = 20.0;      // K grows by this × |e| (1/m); [0, 1000]
  double max_stiffness_factor = 2.0;   // bound of K(e)/K; [1, 20]
  double persistence_time_s = 1.0;     // T_p; 0 = no build-up; [0, 100]
  // Bound of the build-up per axis relative to the spring force, |f_p| ≤ ratio·K_e|e| (and
  // never against e): the push fades as the error closes, so a breaking-away object is not
  // shot past its goal by a wound-up push; [0, 50].
  double persistence_ratio = 4.0;
  // The operator watches the slave: the master reference is shifted by the master–slave offset
  // (CA scales the slave's velocity), low-passed with this time constant; (0, 10].
  double visual_time_constant_s = 0.3;
  double max_force_n = 60.0;        // the operator's strength: bound on |f_h|; (0, 300]
  double weight_feedforward = 1.0;  // share of the expected object weight fed forward; [0, 2]
  // Share of K and D that is intrinsic (muscle visco-elasticity, acting on x_m(t) without the
  // reflex delay τ); the rest acts on x_m(t − τ). 0 = all delayed (the named profiles); [0, 1].
  double intrinsic_share = 0.0;
  friend bool operator==(const OperatorProfile&, const OperatorProfile&) = default;
};

// Every number of an OperatorProfile with its key, admissible range and unit: the one list the
// loader, the writer, the population and the recording header go through.
struct OperatorParameterInfo {
  std::string_view key;
  double OperatorProfile::*member;
  Range range;
  std::string_view note;  // unit and meaning, for written files
};
inline constexpr std::array<OperatorParameterInfo, 17> kOperatorParameters = {{
    {"stiffness_n_per_m", &OperatorProfile::stiffness_n_per_m, Range::open_closed(0.0, 5000.0),
     "K, N/m"},
    {"damping_ns_per_m", &OperatorProfile::damping_ns_per_m, Range::closed(0.0, 500.0), "D, Ns/m"},
    {"speed_scale", &OperatorProfile::speed_scale, Range::closed(0.2, 5.0), "motion times / this"},
    {"force_noise_n", &OperatorProfile::force_noise_n, Range::closed(0.0, 20.0), "N sigma"},
    {"reaction_delay_s", &OperatorProfile::reaction_delay_s, Range::closed(0.0, 0.5), "tau, s"},
    {"tremor_n", &OperatorProfile::tremor_n, Range::closed(0.0, 20.0), "N sigma"},
    {"tremor_hz", &OperatorProfile::tremor_hz, Range::closed(1.0, 30.0), "Hz"},
    {"drift_n", &OperatorProfile::drift_n, Range::closed(0.0, 20.0), "N sigma"},
    {"drift_time_constant_s", &OperatorProfile::drift_time_constant_s,
     Range::open_closed(0.0, 100.0), "s"},
    {"stiffening_per_m", &OperatorProfile::stiffening_per_m, Range::closed(0.0, 1000.0), "1/m"},
    {"max_stiffness_factor", &OperatorProfile::max_stiffness_factor, Range::closed(1.0, 20.0),
     "K(e)/K bound"},
    {"persistence_time_s", &OperatorProfile::persistence_time_s, Range::closed(0.0, 100.0),
     "T_p, s; 0 = off"},
    {"persistence_ratio", &OperatorProfile::persistence_ratio, Range::closed(0.0, 50.0),
     "|f_p| <= ratio K_e |e|"},
    {"visual_time_constant_s", &OperatorProfile::visual_time_constant_s,
     Range::open_closed(0.0, 10.0), "s"},
    {"max_force_n", &OperatorProfile::max_force_n, Range::open_closed(0.0, 300.0), "N"},
    {"weight_feedforward", &OperatorProfile::weight_feedforward, Range::closed(0.0, 2.0),
     "share of the weight"},
    {"intrinsic_share", &OperatorProfile::intrinsic_share, Range::closed(0.0, 1.0),
     "share of K, D acting without delay"},
}};

// A population of operators [DESIGN §3.7, §8]: per parameter of kOperatorParameters a range
// [min, max] (same order) each trial's operator is drawn from, uniformly and independently.
// The built-in ranges and their sources are in docs/simulation.md ("Operator population").
using OperatorRanges = std::array<UniformRange, kOperatorParameters.size()>;
[[nodiscard]] OperatorRanges default_population_ranges() noexcept;
struct OperatorPopulation {
  OperatorRanges ranges = default_population_ranges();
  friend bool operator==(const OperatorPopulation&, const OperatorPopulation&) = default;
};

struct OperatorParameters {
  std::string profile = "nominal";        // the profile used (teleassist-hil --operator overrides)
  std::vector<OperatorProfile> profiles;  // named sets; empty in the file = the built-in three
  OperatorPopulation population;          // key `population`; drawn from by --population N
  friend bool operator==(const OperatorParameters&, const OperatorParameters&) = default;
};

// Operator `index` of the population drawn with `population_seed` (deterministic: the same
// seed and index give the same operator; each parameter uniform in its range). Named
// "population-<index>".
[[nodiscard]] OperatorProfile draw_operator(const OperatorPopulation& population,
                                            std::uint64_t population_seed, std::size_t index);

// The built-in profiles (used when the file lists none): nominal, firm (stiffer, faster,
// shorter delay), gentle (compliant, slower, longer delay, more tremor).
[[nodiscard]] std::vector<OperatorProfile> default_operator_profiles();

enum class SimulationScenario { hard_drive, sliding_object_1dof };
inline constexpr EnumName<SimulationScenario> kSimulationScenarioNames[] = {
    {SimulationScenario::hard_drive, "hard_drive"},
    {SimulationScenario::sliding_object_1dof, "sliding_object_1dof"},
};

struct SimulationParameters {
  bool present = false;  // the file has a `simulation` section (set by the loader)
  SimulationScenario scenario = SimulationScenario::hard_drive;  // must match scenario.name
  double start_delay_s = 1.0;  // before the first phase: operator holds still; [0, 60]
  double end_rest_s = 1.0;     // after the last phase before finished(); [0, 60]
  HardDriveSimulationParameters hard_drive;
  SlidingObjectSimulationParameters sliding_object;  // key `sliding_object_1dof`
  OperatorParameters operator_model;                 // key `operator`
  // The profile named operator_model.profile (loader guarantees it exists); nullptr if not.
  [[nodiscard]] const OperatorProfile* selected_profile() const noexcept {
    for (const auto& p : operator_model.profiles) {
      if (p.name == operator_model.profile) return &p;
    }
    return nullptr;
  }
  friend bool operator==(const SimulationParameters&, const SimulationParameters&) = default;
};

[[nodiscard]] constexpr std::string_view to_string(SimulationScenario v) noexcept {
  return enum_name<SimulationScenario>(kSimulationScenarioNames, v);
}

}  // namespace teleassist::config
