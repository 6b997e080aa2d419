// The `simulation` section [DESIGN §8]: environments of the HIL plant, phase timing and the
// operator profiles (docs/hil.md). Geometry against the devices' reach and the safety
// workspace needs forward kinematics and is checked by hil_mocks::Plant.

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "section.hpp"

namespace teleassist::config::detail {

namespace {

bool read_vector3(MapReader& m, std::string_view key, std::array<double, 3>& out, Range range) {
  std::vector<double> values;
  if (!m.get(key, values, Length::exactly(3), range)) return false;
  out = {values[0], values[1], values[2]};
  return true;
}

bool read_vector2(MapReader& m, std::string_view key, std::array<double, 2>& out, Range range) {
  std::vector<double> values;
  if (!m.get(key, values, Length::exactly(2), range)) return false;
  out = {values[0], values[1]};
  return true;
}

// [min, max] with min ≤ max, both in `range`.
void read_range(MapReader& m, std::string_view key, UniformRange& out, Range range) {
  std::vector<double> values;
  if (!m.get(key, values, Length::exactly(2), range)) return;
  if (values[0] > values[1]) {
    m.error(key, "[min, max] with min <= max",
            fmt::format("[{}, {}]", number(values[0]), number(values[1])));
    return;
  }
  out = {values[0], values[1]};
}

void load_friction(MapReader& parent, std::string_view key, FrictionParameters& f) {
  auto m = parent.map(key);
  if (!m) return;
  m->get("static_coefficient", f.static_coefficient, Range::closed(0.0, 5.0));
  m->get("kinetic_coefficient", f.kinetic_coefficient, Range::closed(0.0, 5.0));
  m->get("viscous_ns_per_m", f.viscous_ns_per_m, Range::closed(0.0, 1000.0));
  m->get("stick_stiffness_n_per_m", f.stick_stiffness_n_per_m, Range::open_closed(0.0, 1e6));
  m->get("stick_damping_ns_per_m", f.stick_damping_ns_per_m, Range::closed(0.0, 1e5));
  m->get("stick_velocity_m_per_s", f.stick_velocity_m_per_s, Range::open_closed(0.0, 1.0));
  if (f.kinetic_coefficient > f.static_coefficient) {
    m->error("kinetic_coefficient",
             fmt::format("<= static_coefficient ({})", number(f.static_coefficient)),
             number(f.kinetic_coefficient));
  }
  m->finish();
}

void write_friction(YamlWriter& w, std::string_view key, const FrictionParameters& f) {
  w.begin(key, "Coulomb + viscous with a stick spring");
  w.value("static_coefficient", number(f.static_coefficient), "mu_s, [0, 5]");
  w.value("kinetic_coefficient", number(f.kinetic_coefficient), "mu_k, [0, mu_s]");
  w.value("viscous_ns_per_m", number(f.viscous_ns_per_m), "Ns/m, [0, 1000]");
  w.value("stick_stiffness_n_per_m", number(f.stick_stiffness_n_per_m), "N/m, (0, 1e6]");
  w.value("stick_damping_ns_per_m", number(f.stick_damping_ns_per_m), "Ns/m, [0, 1e5]");
  w.value("stick_velocity_m_per_s", number(f.stick_velocity_m_per_s), "m/s, (0, 1]");
  w.end();
}

std::string flow3(const std::array<double, 3>& a) {
  return flow_numbers({a.begin(), a.end()});
}
std::string flow_range(const UniformRange& r) {
  return flow_numbers({r.min, r.max});
}

constexpr Range kTime = Range::open_closed(0.0, 60.0);
constexpr Range kStiffness = Range::open_closed(0.0, 1e6);
constexpr Range kDamping = Range::closed(0.0, 1e4);

void load_slot(MapReader& m, SlotParameters& s) {
  read_vector3(m, "inserted_offset_m", s.inserted_offset_m, Range::closed(-1.0, 1.0));
  if (read_vector3(m, "pull_direction", s.pull_direction, Range::closed(-1.0, 1.0))) {
    // Horizontal for gravity along z (the shipped files); the plant projects onto the plane
    // normal to gravity and rejects what is left vertical.
    const double horizontal = std::hypot(s.pull_direction[0], s.pull_direction[1]);
    if (!(horizontal > 1e-6)) {
      m.error("pull_direction", "a horizontal direction (non-zero x or y)",
              flow3(s.pull_direction));
    }
  }
  m.get("length_m", s.length_m, Range::open_closed(0.0, 0.5));
  m.get("clearance_m", s.clearance_m, Range::closed(0.0, 0.01));
  m.get("entry_tolerance_m", s.entry_tolerance_m, Range::closed(0.0, 0.05));
  m.get("face_half_extent_m", s.face_half_extent_m, Range::open_closed(0.0, 1.0));
  m.get("wall_stiffness_n_per_m", s.wall_stiffness_n_per_m, kStiffness);
  m.get("wall_damping_ns_per_m", s.wall_damping_ns_per_m, kDamping);
  load_friction(m, "friction", s.friction);
  m.get("connector_length_m", s.connector_length_m, Range::closed(0.0, 0.5));
  m.get("connector_friction_factor", s.connector_friction_factor, Range::closed(1.0, 20.0));
  if (s.entry_tolerance_m < s.clearance_m) {
    m.error("entry_tolerance_m", fmt::format(">= clearance_m ({})", number(s.clearance_m)),
            number(s.entry_tolerance_m));
  }
  if (s.face_half_extent_m <= s.entry_tolerance_m) {
    m.error("face_half_extent_m",
            fmt::format("> entry_tolerance_m ({})", number(s.entry_tolerance_m)),
            number(s.face_half_extent_m));
  }
  if (s.connector_length_m >= s.length_m) {
    m.error("connector_length_m", fmt::format("< length_m ({})", number(s.length_m)),
            number(s.connector_length_m));
  }
}

void write_slot(YamlWriter& w, const SlotParameters& s) {
  w.begin("slot", "rack slot, slave base frame");
  w.value("inserted_offset_m", flow3(s.inserted_offset_m), "m from the slave's home tool position");
  w.value("pull_direction", flow3(s.pull_direction), "horizontal, normalised");
  w.value("length_m", number(s.length_m), "m, (0, 0.5]");
  w.value("clearance_m", number(s.clearance_m), "m each side, [0, 0.01]");
  w.value("entry_tolerance_m", number(s.entry_tolerance_m), "m, [clearance, 0.05]");
  w.value("face_half_extent_m", number(s.face_half_extent_m), "m, (entry_tolerance, 1]");
  w.value("wall_stiffness_n_per_m", number(s.wall_stiffness_n_per_m), "N/m, (0, 1e6]");
  w.value("wall_damping_ns_per_m", number(s.wall_damping_ns_per_m), "Ns/m, [0, 1e4]");
  write_friction(w, "friction", s.friction);
  w.value("connector_length_m", number(s.connector_length_m), "m, [0, length)");
  w.value("connector_friction_factor", number(s.connector_friction_factor), "[1, 20]");
  w.end();
}

void load_exchange(MapReader& m, ExchangePlaceParameters& e) {
  read_vector3(m, "offset_m", e.offset_m, Range::closed(-1.0, 1.0));
  read_vector2(m, "half_extent_m", e.half_extent_m, Range::open_closed(0.0, 1.0));
  m.get("grasp_height_m", e.grasp_height_m, Range::closed(0.0, 0.2));
  m.get("stiffness_n_per_m", e.stiffness_n_per_m, kStiffness);
  m.get("damping_ns_per_m", e.damping_ns_per_m, kDamping);
  load_friction(m, "friction", e.friction);
}

void write_exchange(YamlWriter& w, const ExchangePlaceParameters& e) {
  w.begin("exchange", "surface the drive is put down on");
  w.value("offset_m", flow3(e.offset_m), "m from the slave's home tool position");
  w.value("half_extent_m", flow_numbers({e.half_extent_m[0], e.half_extent_m[1]}), "m, x y");
  w.value("grasp_height_m", number(e.grasp_height_m), "m, [0, 0.2]");
  w.value("stiffness_n_per_m", number(e.stiffness_n_per_m), "N/m, (0, 1e6]");
  w.value("damping_ns_per_m", number(e.damping_ns_per_m), "Ns/m, [0, 1e4]");
  write_friction(w, "friction", e.friction);
  w.end();
}

void load_hard_drive(MapReader& m, HardDriveSimulationParameters& h) {
  m.get("object_mass_kg", h.object_mass_kg, Range::closed(0.0, 10.0));
  m.get("lift_height_m", h.lift_height_m, Range::closed(0.0, 0.3));
  m.get("grasp_tolerance_m", h.grasp_tolerance_m, Range::open_closed(0.0, 0.1));
  m.get("settle_s", h.settle_s, Range::closed(0.0, 10.0));
  if (auto slot = m.map("slot")) {
    load_slot(*slot, h.slot);
    slot->finish();
  }
  if (auto exchange = m.map("exchange")) {
    load_exchange(*exchange, h.exchange);
    exchange->finish();
  }
  if (auto t = m.map("timing")) {
    read_range(*t, "pull_out_s", h.pull_out_s, kTime);
    read_range(*t, "carry_s", h.carry_s, kTime);
    read_range(*t, "swap_s", h.swap_s, kTime);
    read_range(*t, "insert_s", h.insert_s, kTime);
    read_range(*t, "align_s", h.align_s, kTime);
    read_range(*t, "release_s", h.release_s, kTime);
    t->finish();
  }
}

void write_hard_drive(YamlWriter& w, const HardDriveSimulationParameters& h) {
  w.begin("hard_drive", "DESIGN §3.1");
  w.value("object_mass_kg", number(h.object_mass_kg), "kg, [0, 10]");
  w.value("lift_height_m", number(h.lift_height_m), "m, [0, 0.3]");
  w.value("grasp_tolerance_m", number(h.grasp_tolerance_m), "m, (0, 0.1]");
  w.value("settle_s", number(h.settle_s), "s, [0, 10]");
  write_slot(w, h.slot);
  write_exchange(w, h.exchange);
  w.begin("timing", "[min, max] s of each phase's motion, (0, 60]");
  w.value("pull_out_s", flow_range(h.pull_out_s), "CT");
  w.value("carry_s", flow_range(h.carry_s), "CA");
  w.value("swap_s", flow_range(h.swap_s), "idle");
  w.value("insert_s", flow_range(h.insert_s), "CT");
  w.value("align_s", flow_range(h.align_s), "CP");
  w.value("release_s", flow_range(h.release_s), "idle");
  w.end();
  w.end();
}

void load_sliding_object(MapReader& m, SlidingObjectSimulationParameters& s) {
  m.get("object_mass_kg", s.object_mass_kg, Range::open_closed(0.0, 50.0));
  load_friction(m, "friction", s.friction);
  m.get("phases", s.phases, Range::closed(1, 1000));
  read_range(m, "transportation_distance_m", s.transportation_distance_m,
             Range::open_closed(0.0, 1.0));
  read_range(m, "positioning_distance_m", s.positioning_distance_m, Range::open_closed(0.0, 1.0));
  read_range(m, "transportation_s", s.transportation_s, kTime);
  read_range(m, "positioning_s", s.positioning_s, kTime);
  m.get("travel_limit_m", s.travel_limit_m, Range::open_closed(0.0, 1.0));
  m.get("settle_s", s.settle_s, Range::closed(0.0, 10.0));
}

void write_sliding_object(YamlWriter& w, const SlidingObjectSimulationParameters& s) {
  w.begin("sliding_object_1dof", "OIR §3");
  w.value("object_mass_kg", number(s.object_mass_kg), "kg, (0, 50]; N = m g");
  write_friction(w, "friction", s.friction);
  w.value("phases", fmt::format("{}", s.phases), "[1, 1000]");
  w.value("transportation_distance_m", flow_range(s.transportation_distance_m), "m");
  w.value("positioning_distance_m", flow_range(s.positioning_distance_m), "m");
  w.value("transportation_s", flow_range(s.transportation_s), "s");
  w.value("positioning_s", flow_range(s.positioning_s), "s");
  w.value("travel_limit_m", number(s.travel_limit_m), "m, (0, 1]");
  w.value("settle_s", number(s.settle_s), "s, [0, 10]");
  w.end();
}

void load_profile(MapReader& m, OperatorProfile& p) {
  for (const auto& info : kOperatorParameters) m.get(info.key, p.*info.member, info.range);
}

void write_profile(YamlWriter& w, const OperatorProfile& p) {
  w.begin(p.name);
  for (const auto& info : kOperatorParameters) {
    w.value(info.key, number(p.*info.member),
            fmt::format("{}, {}", info.note, info.range.describe()));
  }
  w.end();
}

// `population`: per operator parameter a [min, max] inside the parameter's range.
void load_population(MapReader& m, OperatorPopulation& population) {
  for (std::size_t i = 0; i < kOperatorParameters.size(); ++i) {
    read_range(m, kOperatorParameters[i].key, population.ranges[i], kOperatorParameters[i].range);
  }
  m.finish();
}

void write_population(YamlWriter& w, const OperatorPopulation& population) {
  w.begin("population", "--population N draws each trial's operator uniformly from these");
  for (std::size_t i = 0; i < kOperatorParameters.size(); ++i) {
    w.value(kOperatorParameters[i].key, flow_range(population.ranges[i]),
            fmt::format("[min, max] in {}", kOperatorParameters[i].range.describe()));
  }
  w.end();
}

void load_operator(MapReader& m, OperatorParameters& o) {
  m.get("profile", o.profile);
  if (auto profiles = m.map("profiles")) {
    // Each listed profile starts from the built-in one of its name (or nominal) and overrides
    // what it lists; new names add profiles.
    for (const auto& name : profiles->keys()) {
      OperatorProfile* target = nullptr;
      for (auto& p : o.profiles) {
        if (p.name == name) target = &p;
      }
      if (target == nullptr) {
        OperatorProfile p = o.profiles.empty() ? OperatorProfile{} : o.profiles.front();
        p.name = name;
        o.profiles.push_back(p);
        target = &o.profiles.back();
      }
      if (auto pm = profiles->map(name)) {
        load_profile(*pm, *target);
        pm->finish();
      }
    }
    profiles->finish();
  }
  if (auto pm = m.map("population")) load_population(*pm, o.population);
  bool found = false;
  std::string names;
  for (const auto& p : o.profiles) {
    found = found || p.name == o.profile;
    names += (names.empty() ? "" : ", ") + p.name;
  }
  if (!found) {
    m.error("profile", fmt::format("one of the profiles ({})", names), detail::quoted(o.profile));
  }
}

}  // namespace

void load_simulation(MapReader& m, Configuration& c, const LoadContext& /*context*/) {
  SimulationParameters& s = c.simulation;
  s.present = true;
  s.operator_model.profiles = default_operator_profiles();
  m.get("enabled", s.present);
  if (!s.present) {
    // `enabled: false` (what check-config writes for a file without the section): the keys are
    // still checked, the result is the absent section.
    m.get_enum("scenario", s.scenario, kSimulationScenarioNames);
  } else if (m.require_enum("scenario", s.scenario, kSimulationScenarioNames)) {
    const bool matches =
        (s.scenario == SimulationScenario::hard_drive) == (c.scenario.name == Scenario::hard_drive);
    if (!matches) {
      m.error("scenario",
              fmt::format("the scenario of scenario.name ({})", to_string(c.scenario.name)),
              std::string(to_string(s.scenario)));
    }
  }
  m.get("start_delay_s", s.start_delay_s, Range::closed(0.0, 60.0));
  m.get("end_rest_s", s.end_rest_s, Range::closed(0.0, 60.0));
  if (auto h = m.map("hard_drive")) {
    load_hard_drive(*h, s.hard_drive);
    h->finish();
  }
  if (auto o = m.map("sliding_object_1dof")) {
    load_sliding_object(*o, s.sliding_object);
    o->finish();
  }
  if (auto o = m.map("operator")) {
    load_operator(*o, s.operator_model);
    o->finish();
  }
  if (!s.present) s = SimulationParameters{};
}

void write_simulation(const Configuration& c, YamlWriter& w) {
  const SimulationParameters& s = c.simulation;
  w.value("enabled", boolean(s.present),
          "false: no HIL plant (the file had no simulation section)");
  w.value("scenario", std::string(to_string(s.scenario)), "hard_drive | sliding_object_1dof");
  w.value("start_delay_s", number(s.start_delay_s), "s, [0, 60]");
  w.value("end_rest_s", number(s.end_rest_s), "s, [0, 60]");
  write_hard_drive(w, s.hard_drive);
  write_sliding_object(w, s.sliding_object);
  w.begin("operator", "DESIGN §8 operator model");
  w.value("profile", quoted(s.operator_model.profile), "--operator overrides");
  w.begin("profiles");
  for (const auto& p : s.operator_model.profiles) write_profile(w, p);
  w.end();
  write_population(w, s.operator_model.population);
  w.end();
}

}  // namespace teleassist::config::detail
