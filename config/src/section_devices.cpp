// The `devices` section (devices.hpp, docs/configuration.md, docs/kinematics.md): master and
// slave kinematics, F/T sensor placement, tool load, IK parameters, home posture.
//
// Each device starts from the built-in default (the Franka Emika Panda) and the file overrides
// what it names. Giving `kinematics.joints` replaces the whole chain; `home` and `ik.posture`
// then default to the joint positions nearest to zero within the new limits, because the
// Panda's seven values cannot fit another arm.

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "section.hpp"
#include "teleassist/config/devices.hpp"

namespace teleassist::config::detail {

namespace {

// Plausible bounds that also reject non-finite numbers: no device is larger than 100 m, and
// angles beyond ±10 rad are typos (a full turn is 6.28).
constexpr Range kLength = Range::closed(-100.0, 100.0);
constexpr Range kAngle = Range::closed(-10.0, 10.0);
constexpr Range kJointPosition = Range::closed(-100.0, 100.0);  // rad or m

bool read_vector3(MapReader& m, std::string_view key, std::array<double, 3>& out, Range range) {
  std::vector<double> values;
  if (!m.get(key, values, Length::exactly(3), range)) return false;
  std::copy(values.begin(), values.end(), out.begin());
  return true;
}

void read_placement(MapReader& m, std::string_view key, FramePlacement& placement) {
  if (auto p = m.map(key)) {
    read_vector3(*p, "position_m", placement.position_m, kLength);
    read_vector3(*p, "rpy_rad", placement.rpy_rad, kAngle);
    p->finish();
  }
}

std::optional<JointParameters> read_joint(const NodeReader& element) {
  auto map = element.as_map();
  if (!map) return std::nullopt;
  JointParameters joint;
  bool ok = map->require_enum("type", joint.type, kJointTypeNames);
  // Optional DH entries default to 0; a false return means "absent" or "invalid", and an
  // invalid value has been reported already, so only the limits decide `ok` below.
  map->get("a_m", joint.a_m, kLength);
  map->get("alpha_rad", joint.alpha_rad, kAngle);
  map->get("d_m", joint.d_m, kLength);
  map->get("theta_rad", joint.theta_rad, kAngle);
  const bool lower_ok = map->require("lower", joint.lower, kJointPosition);
  const bool upper_ok = map->require("upper", joint.upper, kJointPosition);
  ok = map->require("max_velocity", joint.max_velocity, Range::open_closed(0.0, 100.0)) && ok;
  if (lower_ok && upper_ok && !(joint.lower < joint.upper)) {
    map->error("upper", fmt::format("a number > lower ({})", number(joint.lower)));
    ok = false;
  }
  map->finish();
  return ok && lower_ok && upper_ok ? std::optional<JointParameters>(joint) : std::nullopt;
}

// Returns whether the chain is usable for the per-joint checks that follow (the defaults or a
// valid new list), and whether `joints` was replaced.
struct ChainState {
  bool usable = true;
  bool replaced = false;
};

ChainState read_kinematics(MapReader& m, KinematicsParameters& k) {
  ChainState state;
  m.get_enum("convention", k.convention, kDhConventionNames);
  read_placement(m, "base", k.base);
  read_placement(m, "tool", k.tool);
  auto node = m.optional("joints");
  if (!node) return state;
  state.usable = false;
  auto elements = node->elements(Length::between(1, kMaxJoints));
  if (!elements) return state;
  std::vector<JointParameters> joints;
  bool ok = true;
  for (const auto& element : *elements) {
    auto joint = read_joint(element);
    if (joint) {
      joints.push_back(*joint);
    } else {
      ok = false;
    }
  }
  if (!ok) return state;
  k.joints = std::move(joints);
  state.usable = true;
  state.replaced = true;
  return state;
}

// The joint positions nearest to zero within the limits.
std::vector<double> nearest_to_zero(const std::vector<JointParameters>& joints) {
  std::vector<double> q;
  q.reserve(joints.size());
  for (const auto& j : joints) q.push_back(std::clamp(0.0, j.lower, j.upper));
  return q;
}

// A per-joint list (home, ik.posture): one value per joint, each within that joint's limits.
void read_joint_positions(MapReader& m, std::string_view key, std::vector<double>& out,
                          const std::vector<JointParameters>& joints) {
  auto node = m.optional(key);
  if (!node) return;
  auto values = node->as_doubles(Length::exactly(joints.size()), kJointPosition);
  if (!values) return;
  bool ok = true;
  for (std::size_t i = 0; i < values->size(); ++i) {
    const JointParameters& j = joints[i];
    if ((*values)[i] < j.lower || (*values)[i] > j.upper) {
      node->element(i, node->node()[i])
          .error(fmt::format("a number in [{}, {}] (the limits of joint {})", number(j.lower),
                             number(j.upper), i));
      ok = false;
    }
  }
  if (ok) out = std::move(*values);
}

void read_ik(MapReader& m, IkParameters& ik, const std::vector<JointParameters>& joints,
             bool chain_usable) {
  m.get("damping", ik.damping, Range::open_closed(0.0, 10.0));
  m.get("max_iterations", ik.max_iterations, Range::closed(1, 10000));
  m.get("tolerance_m", ik.tolerance_m, Range::open_closed(0.0, 1.0));
  m.get("tolerance_rad", ik.tolerance_rad, Range::open_closed(0.0, 1.0));
  m.get("max_step", ik.max_step, Range::open_closed(0.0, 10.0));
  m.get("posture_gain", ik.posture_gain, Range::closed(0.0, 1.0));
  if (chain_usable) {
    read_joint_positions(m, "posture", ik.posture, joints);
  } else {
    m.allow({"posture"});
  }
}

void read_device(MapReader& m, DeviceParameters& d) {
  ChainState chain;
  if (auto k = m.map("kinematics")) {
    chain = read_kinematics(*k, d.kinematics);
    k->finish();
  }
  if (chain.replaced) {
    d.home = nearest_to_zero(d.kinematics.joints);
    d.ik.posture = d.home;
  }
  read_placement(m, "sensor", d.sensor);
  if (auto t = m.map("tool_load")) {
    t->get("mass_kg", d.tool_load.mass_kg, Range::closed(0.0, 1000.0));
    read_vector3(*t, "com_m", d.tool_load.com_m, kLength);
    t->finish();
  }
  const bool has_posture = [&] {
    auto ik = m.map("ik");
    if (!ik) return false;
    const bool present = ik->has("posture");
    read_ik(*ik, d.ik, d.kinematics.joints, chain.usable);
    ik->finish();
    return present;
  }();
  if (chain.usable) {
    if (m.has("home")) {
      read_joint_positions(m, "home", d.home, d.kinematics.joints);
      // A posture left out follows the home posture given in the file.
      if (!has_posture) d.ik.posture = d.home;
    }
  } else {
    m.allow({"home"});
  }
  read_vector3(m, "workspace_reference_m", d.workspace_reference_m, kLength);
}

// --- output ----------------------------------------------------------------------------------

std::string flow_vector3(const std::array<double, 3>& v) {
  return flow_numbers({v.begin(), v.end()});
}

std::string flow_placement(const FramePlacement& p) {
  return fmt::format("{{position_m: {}, rpy_rad: {}}}", flow_vector3(p.position_m),
                     flow_vector3(p.rpy_rad));
}

void write_device(const DeviceParameters& d, YamlWriter& w) {
  const KinematicsParameters& k = d.kinematics;
  w.begin("kinematics", "docs/kinematics.md");
  w.value("convention", std::string(to_string(k.convention)), "standard | modified (Craig)");
  w.value("base", flow_placement(k.base), "DH frame 0 in the base frame; m, rad (roll-pitch-yaw)");
  w.value("tool", flow_placement(k.tool), "tool frame in the last joint frame");
  w.begin("joints", "a_m, d_m in m; alpha_rad, theta_rad in rad; limits in rad or m");
  for (const auto& j : k.joints) {
    w.item(fmt::format(
        "{{type: {}, a_m: {}, alpha_rad: {}, d_m: {}, theta_rad: {}, lower: {}, upper: {}, "
        "max_velocity: {}}}",
        to_string(j.type), number(j.a_m), number(j.alpha_rad), number(j.d_m), number(j.theta_rad),
        number(j.lower), number(j.upper), number(j.max_velocity)));
  }
  w.end();
  w.end();
  w.value("sensor", flow_placement(d.sensor), "F/T sensor frame in the tool frame");
  w.begin("tool_load", "carried by the F/T sensor");
  w.value("mass_kg", number(d.tool_load.mass_kg), "kg, [0, 1000]");
  w.value("com_m", flow_vector3(d.tool_load.com_m), "m, in the sensor frame");
  w.end();
  w.begin("ik", "damped least squares");
  w.value("damping", number(d.ik.damping), "lambda, (0, 10]");
  w.value("max_iterations", fmt::format("{}", d.ik.max_iterations), "[1, 10000]");
  w.value("tolerance_m", number(d.ik.tolerance_m), "m, (0, 1]");
  w.value("tolerance_rad", number(d.ik.tolerance_rad), "rad, (0, 1]");
  w.value("max_step", number(d.ik.max_step), "rad or m per iteration, (0, 10]");
  w.value("posture_gain", number(d.ik.posture_gain), "[0, 1]");
  w.value("posture", flow_numbers(d.ik.posture), "per joint");
  w.end();
  w.value("home", flow_numbers(d.home), "per joint, rad or m");
  w.value("workspace_reference_m", flow_vector3(d.workspace_reference_m), "m, base frame");
}

}  // namespace

void load_devices(MapReader& m, Configuration& c, const LoadContext&) {
  DevicesParameters& devices = c.devices;
  if (auto d = m.map("master")) {
    read_device(*d, devices.master);
    d->finish();
  }
  if (auto d = m.map("slave")) {
    read_device(*d, devices.slave);
    d->finish();
  }
  read_vector3(m, "gravity_m_per_s2", devices.gravity_m_per_s2, Range::closed(-100.0, 100.0));
}

void write_devices(const Configuration& c, YamlWriter& w) {
  w.begin("master");
  write_device(c.devices.master, w);
  w.end();
  w.begin("slave");
  write_device(c.devices.slave, w);
  w.end();
  w.value("gravity_m_per_s2", flow_vector3(c.devices.gravity_m_per_s2), "m/s^2, base frame");
}

}  // namespace teleassist::config::detail
