// The `safety` section [DESIGN §4]: limits of the safety supervisor (docs/safety.md).

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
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

void load_workspace(MapReader& m, WorkspaceParameters& w) {
  m.get_enum("shape", w.shape, kWorkspaceShapeNames);
  read_vector3(m, "center_m", w.center_m, Range::any());
  // Each shape has its own size key, so a file cannot silently carry a size that is not used.
  if (w.shape == WorkspaceShape::box) {
    if (m.has("radius_m")) m.error("radius_m", "no radius_m for shape box (use half_extent_m)");
    read_vector3(m, "half_extent_m", w.half_extent_m, kPositive);
  } else {
    if (m.has("half_extent_m")) {
      m.error("half_extent_m", "no half_extent_m for shape sphere (use radius_m)");
    }
    m.get("radius_m", w.radius_m, kPositive);
  }
}

void write_workspace(YamlWriter& w, std::string_view key, const WorkspaceParameters& p) {
  w.begin(key);
  w.value("shape", std::string(to_string(p.shape)), "box | sphere");
  w.value("center_m", flow_numbers({p.center_m.begin(), p.center_m.end()}), "m, world frame");
  if (p.shape == WorkspaceShape::box) {
    w.value("half_extent_m", flow_numbers({p.half_extent_m.begin(), p.half_extent_m.end()}),
            "m per axis, each > 0");
  } else {
    w.value("radius_m", number(p.radius_m), "m, > 0");
  }
  w.end();
}

}  // namespace

void load_safety(MapReader& m, Configuration& c, const LoadContext& /*context*/) {
  SafetyParameters& s = c.safety;
  m.get("max_human_force_n", s.max_human_force_n, kPositive);
  m.get("max_environment_force_n", s.max_environment_force_n, kPositive);
  m.get("max_velocity_m_per_s", s.max_velocity_m_per_s, kPositive);
  if (auto workspace = m.map("workspace")) {
    if (auto master = workspace->map("master")) {
      load_workspace(*master, s.master_workspace);
      master->finish();
    }
    if (auto slave = workspace->map("slave")) {
      load_workspace(*slave, s.slave_workspace);
      slave->finish();
    }
    workspace->finish();
  }
  m.get("stale_sensor_cycles", s.stale_sensor_cycles, Range::closed(1, 100000));
  m.get("stale_drive_cycles", s.stale_drive_cycles, Range::closed(1, 100000));
  m.get("stop_deceleration_m_per_s2", s.stop_deceleration_m_per_s2, kPositive);
  m.get("max_consecutive_overruns", s.max_consecutive_overruns, Range::closed(1, 100000));
  m.get("require_deadman", s.require_deadman);
  m.get("operator_input_lease_s", s.operator_input_lease_s, Range::closed(0.002, 10.0));
  std::string writer;
  if (m.get("console_writer", writer)) {
    const bool valid = !writer.empty() && writer.size() <= 64 &&
                       std::all_of(writer.begin(), writer.end(), [](char ch) {
                         return std::isalnum(static_cast<unsigned char>(ch)) != 0 || ch == '.' ||
                                ch == '_' || ch == '-';
                       });
    if (valid) {
      s.console_writer = writer;
    } else {
      m.error("console_writer",
              "the accepted OperatorInput writer's identity: 1-64 characters of [A-Za-z0-9._-] "
              "(teleassist-console, teleassist-hil)",
              fmt::format("'{}'", writer));
    }
  }
  m.get("fault_reset_timeout_s", s.fault_reset_timeout_s, Range::open_closed(0.0, 10.0));
  m.get("startup_timeout_s", s.startup_timeout_s, Range::closed(1.0, 3600.0));
}

void write_safety(const Configuration& c, YamlWriter& w) {
  const SafetyParameters& s = c.safety;
  w.value("max_human_force_n", number(s.max_human_force_n), "N, > 0");
  w.value("max_environment_force_n", number(s.max_environment_force_n), "N, > 0");
  w.value("max_velocity_m_per_s", number(s.max_velocity_m_per_s), "m/s, > 0");
  w.begin("workspace", "per device");
  write_workspace(w, "master", s.master_workspace);
  write_workspace(w, "slave", s.slave_workspace);
  w.end();
  w.value("stale_sensor_cycles", fmt::format("{}", s.stale_sensor_cycles), "cycles, [1, 100000]");
  w.value("stale_drive_cycles", fmt::format("{}", s.stale_drive_cycles), "cycles, [1, 100000]");
  w.value("stop_deceleration_m_per_s2", number(s.stop_deceleration_m_per_s2), "m/s^2, > 0");
  w.value("max_consecutive_overruns", fmt::format("{}", s.max_consecutive_overruns), "[1, 100000]");
  w.value("require_deadman", boolean(s.require_deadman));
  w.value("operator_input_lease_s", number(s.operator_input_lease_s), "s, [0.002, 10]");
  w.value("console_writer", s.console_writer, "accepted OperatorInput writer");
  w.value("fault_reset_timeout_s", number(s.fault_reset_timeout_s), "s, (0, 10]");
  w.value("startup_timeout_s", number(s.startup_timeout_s), "s, [1, 3600]");
}

}  // namespace teleassist::config::detail
