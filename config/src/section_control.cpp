// The `control` section [DESIGN §3.2–3.3]: admittance and assistance laws. Besides ranges it
// checks the cross-field conditions the RT code relies on: every law keeps the effective mass
// positive and the damping non-negative, and the CA potential-field spring (applied from the
// sampled position, i.e. explicitly) keeps the exact mass-damper discretisation stable
// (docs/control.md, "Stability").

#include <fmt/format.h>

#include <cmath>
#include <complex>
#include <string>

#include "section.hpp"
#include "teleassist/config/control.hpp"

namespace teleassist::config::detail {

namespace {

constexpr std::string_view kAxisLetters[] = {"x", "y", "z"};

// A scalar (the same on every axis) or a sequence of 3 numbers, each in `range`.
bool read_axis_values(MapReader& m, std::string_view key, AxisValues& out, Range range) {
  auto node = m.optional(key);
  if (!node) return false;
  if (node->is_scalar()) {
    auto v = node->as_double(range);
    if (!v) return false;
    out = {*v, *v, *v};
    return true;
  }
  if (!node->is_sequence()) {
    node->error(
        fmt::format("a number {} or a sequence of 3 such numbers (x, y, z)", range.describe()));
    return false;
  }
  auto values = node->as_doubles(Length::exactly(3), range);
  if (!values) return false;
  out = {(*values)[0], (*values)[1], (*values)[2]};
  return true;
}

std::string flow_axis_values(const AxisValues& v) {
  if (v[0] == v[1] && v[1] == v[2]) return number(v[0]);
  return flow_numbers({v[0], v[1], v[2]});
}

// φ1(z) = (e^z − 1)/z and φ2(z) = (e^z − 1 − z)/z², with their series near 0 (z = −hD/M ≤ 0).
// The same functions discretise the admittance in rt_core (admittance.cpp).
double phi1(double z) {
  if (std::abs(z) < 1e-3) return 1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0));
  return std::expm1(z) / z;
}
double phi2(double z) {
  if (std::abs(z) < 1e-3) return 0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z / 120.0));
  return (std::expm1(z) - z) / (z * z);
}

}  // namespace

// Spectral radius of the exact zero-order-hold mass-damper (M, D, step h) closed by a spring k
// acting on the sampled position: x' = (1 − c2 k) x + c1 v, v' = −g1 k x + a v.
double sampled_spring_spectral_radius(double mass, double damping, double stiffness,
                                      double period) {
  const double z = -period * damping / mass;
  const double a = std::exp(z);
  const double c1 = period * phi1(z);
  const double g1 = period / mass * phi1(z);
  const double c2 = period * period / mass * phi2(z);
  const double m00 = 1.0 - c2 * stiffness;
  const double m01 = c1;
  const double m10 = -g1 * stiffness;
  const double m11 = a;
  const double trace = m00 + m11;
  const double det = m00 * m11 - m01 * m10;
  const std::complex<double> root = std::sqrt(std::complex<double>(trace * trace - 4.0 * det));
  return std::max(std::abs((trace + root) / 2.0), std::abs((trace - root) / 2.0));
}

namespace {

void load_rotation(MapReader& m, RotationalAdmittanceParameters& r) {
  if (auto s = m.map("rotation")) {
    s->get("mass_kgm2", r.mass_kgm2, kPositive);
    s->get("damping_nms_per_rad", r.damping_nms_per_rad, kNonNegative);
    s->get("stiffness_nm_per_rad", r.stiffness_nm_per_rad, kPositive);
    s->finish();
  }
}

void load_constrained(MapReader& m, ConstrainedAssistanceParameters& c) {
  read_axis_values(m, "damping_ns_per_m", c.damping_ns_per_m, kNonNegative);
  read_axis_values(m, "human_force_scale", c.human_force_scale, Range::closed(0.0, 10.0));
}

// Reads the CA keys; false when any of them was invalid (the cross-checks then stay quiet).
bool load_carrying(MapReader& m, CarryingAssistanceParameters& c) {
  bool ok = true;
  if (auto f = m.map("field")) {
    ok &= !f->has("diameter_m") || f->get("diameter_m", c.field.diameter_m, kPositive);
    ok &= !f->has("stiffness_n_per_m") ||
          f->get("stiffness_n_per_m", c.field.stiffness_n_per_m, kNonNegative);
    ok &= !f->has("damping_ns_per_m") ||
          f->get("damping_ns_per_m", c.field.damping_ns_per_m, kNonNegative);
    ok &=
        !f->has("capture_band_m") || f->get("capture_band_m", c.field.capture_band_m, kNonNegative);
    f->finish();
  }
  ok &= !m.has("velocity_scale") ||
        m.get("velocity_scale", c.velocity_scale, Range::open_closed(0.0, 10.0));
  ok &= !m.has("mass_reduction_mode") ||
        m.get_enum("mass_reduction_mode", c.mass_reduction_mode, kMassReductionModeNames);
  ok &= !m.has("mass_reduction_sites") ||
        m.get_enum("mass_reduction_sites", c.mass_reduction_sites, kReductionSitesNames);
  ok &= !m.has("mass_kg") || read_axis_values(m, "mass_kg", c.mass_kg, kNonNegative);
  ok &= !m.has("damping_ns_per_m") ||
        read_axis_values(m, "damping_ns_per_m", c.damping_ns_per_m, kNonNegative);
  return ok;
}

// Cross-checks of CA against the nominal admittance, reported at `reporter` under the key
// prefix (empty when `reporter` is the carrying map itself, which may be absent in the file).
void check_carrying(MapReader& reporter, const std::string& prefix,
                    const CarryingAssistanceParameters& c, const AdmittanceParameters& n,
                    double period_s) {
  // The reduced admittance must stay a positive mass with non-negative damping on every axis.
  const bool by = c.mass_reduction_mode == MassReductionMode::by;
  for (std::size_t i = 0; i < 3; ++i) {
    const bool bad = by ? !(c.mass_kg[i] < n.mass_kg[i]) : !(c.mass_kg[i] > 0.0);
    if (bad) {
      reporter.error(
          prefix + "mass_kg",
          by ? fmt::format("m_a < control.admittance.mass_kg on every axis (M_n − m_a > 0; {} "
                           "axis: M_n = {} kg)",
                           kAxisLetters[i], n.mass_kg[i])
             : fmt::format("m_a > 0 on every axis (mass_reduction_mode: to sets M = m_a; {} axis)",
                           kAxisLetters[i]),
          fmt::format("{} kg", c.mass_kg[i]));
      return;
    }
    if (by && !(c.damping_ns_per_m[i] <= n.damping_ns_per_m[i])) {
      reporter.error(prefix + "damping_ns_per_m",
                     fmt::format("d_a <= control.admittance.damping_ns_per_m on every axis (D_n − "
                                 "d_a >= 0; {} axis: D_n = {} Ns/m)",
                                 kAxisLetters[i], n.damping_ns_per_m[i]),
                     fmt::format("{} Ns/m", c.damping_ns_per_m[i]));
      return;
    }
  }

  // The field spring acts on the sampled slave position, whose velocity is the scaled admittance
  // velocity: loop stiffness = velocity_scale · k_pf against the slave's CA mass and damping
  // (the field damper is left out: the capture band weights it down).
  for (std::size_t i = 0; i < 2; ++i) {
    const double mass = by ? n.mass_kg[i] - c.mass_kg[i] : c.mass_kg[i];
    const double damping =
        by ? n.damping_ns_per_m[i] - c.damping_ns_per_m[i] : c.damping_ns_per_m[i];
    const double k = c.velocity_scale * c.field.stiffness_n_per_m;
    const double rho = sampled_spring_spectral_radius(mass, damping, k, period_s);
    if (!(rho < 1.0)) {
      reporter.error(
          prefix + "field.stiffness_n_per_m",
          fmt::format("a stiffness the {} Hz discretisation keeps stable: spectral radius < 1 "
                      "for velocity_scale·k_pf = {} N/m on the {} axis with the CA mass {} kg and "
                      "damping {} Ns/m (more damping or less stiffness)",
                      1.0 / period_s, k, kAxisLetters[i], mass, damping),
          fmt::format("{} (spectral radius {:.6f})", c.field.stiffness_n_per_m, rho));
      return;
    }
  }
}

void load_static_friction(MapReader& m, StaticFrictionParameters& s) {
  m.get("gain", s.gain, Range::closed(0.0, 10.0));
  m.get("velocity_threshold_m_per_s", s.velocity_threshold_m_per_s, kNonNegative);
}

void load_assistance(MapReader& m, AssistanceParameters& a, const AdmittanceParameters& nominal,
                     bool nominal_ok, double period_s) {
  m.get("blend_time_s", a.blend_time_s, Range::closed(period_s, 10.0));
  if (auto t = m.map("task_assistance")) {
    t->get_enum("transportation", a.task_assistance.transportation, kAssistanceLawNames);
    t->get_enum("positioning", a.task_assistance.positioning, kAssistanceLawNames);
    t->get_enum("carrying", a.task_assistance.carrying, kAssistanceLawNames);
    t->finish();
  }
  m.get_enum("forced", a.forced, kForcedAssistanceNames);
  // The CA cross-checks only matter when some task can switch CA on (the 1-DOF scenario renders
  // a 3 kg undamped object and never selects CA). A forced task selects its mapped law, so it
  // adds nothing the map does not already say.
  const auto& map = a.task_assistance;
  const bool carrying_used = map.transportation == AssistanceLaw::carrying ||
                             map.positioning == AssistanceLaw::carrying ||
                             map.carrying == AssistanceLaw::carrying;
  const bool check = nominal_ok && carrying_used;
  if (auto s = m.map("transportation")) {
    load_constrained(*s, a.transportation);
    s->finish();
  }
  if (auto s = m.map("positioning")) {
    load_constrained(*s, a.positioning);
    s->finish();
  }
  if (auto s = m.map("carrying")) {
    if (load_carrying(*s, a.carrying) && check) {
      check_carrying(*s, "", a.carrying, nominal, period_s);
    }
    s->finish();
  } else if (check) {
    check_carrying(m, "carrying.", a.carrying, nominal, period_s);
  }
  if (auto s = m.map("static_friction")) {
    load_static_friction(*s, a.static_friction);
    s->finish();
  }
}

}  // namespace

void load_control(MapReader& m, Configuration& c, const LoadContext&) {
  ControlParameters& p = c.control;
  const double period_s = c.scenario.sample_period_s();
  bool nominal_ok = true;
  if (auto s = m.map("admittance")) {
    nominal_ok &=
        !s->has("mass_kg") || read_axis_values(*s, "mass_kg", p.admittance.mass_kg, kPositive);
    nominal_ok &=
        !s->has("damping_ns_per_m") ||
        read_axis_values(*s, "damping_ns_per_m", p.admittance.damping_ns_per_m, kNonNegative);
    load_rotation(*s, p.admittance.rotation);
    s->finish();
  }
  if (auto s = m.map("assistance")) {
    load_assistance(*s, p.assistance, p.admittance, nominal_ok, period_s);
    s->finish();
  } else if (nominal_ok) {
    // The default CA values must also fit a non-default nominal admittance.
    check_carrying(m, "assistance.carrying.", p.assistance.carrying, p.admittance, period_s);
  }
}

void write_control(const Configuration& c, YamlWriter& w) {
  const ControlParameters& p = c.control;
  w.begin("admittance", "AGR §3.1, THMS §V-B");
  w.value("mass_kg", flow_axis_values(p.admittance.mass_kg), "M_n, kg, per axis, > 0");
  w.value("damping_ns_per_m", flow_axis_values(p.admittance.damping_ns_per_m),
          "D_n, Ns/m, per axis, >= 0");
  w.begin("rotation", "THMS eq. 14-15");
  w.value("mass_kgm2", number(p.admittance.rotation.mass_kgm2), "M_o, kg m^2, > 0");
  w.value("damping_nms_per_rad", number(p.admittance.rotation.damping_nms_per_rad),
          "D_o, Nms/rad, >= 0");
  w.value("stiffness_nm_per_rad", number(p.admittance.rotation.stiffness_nm_per_rad),
          "K_o, Nm/rad, > 0");
  w.end();
  w.end();

  const AssistanceParameters& a = p.assistance;
  w.begin("assistance", "AGR §2.2, THMS §V-C, OIR §3");
  w.value("blend_time_s", number(a.blend_time_s), "s, [1/sample_rate_hz, 10]");
  w.begin("task_assistance", "law per classified task; idle = none");
  w.value("transportation", std::string(to_string(a.task_assistance.transportation)));
  w.value("positioning", std::string(to_string(a.task_assistance.positioning)));
  w.value("carrying", std::string(to_string(a.task_assistance.carrying)));
  w.end();
  w.value("forced", std::string(to_string(a.forced)),
          "auto = law of the classified task; none or a task: fixed law while grasped");
  const auto constrained = [&w](std::string_view key, const ConstrainedAssistanceParameters& k) {
    w.begin(key);
    w.value("damping_ns_per_m", flow_axis_values(k.damping_ns_per_m), "d_a, Ns/m, >= 0");
    w.value("human_force_scale", flow_axis_values(k.human_force_scale),
            "f_h + f_a = scale * f_h, [0, 10]");
    w.end();
  };
  constrained("transportation", a.transportation);
  constrained("positioning", a.positioning);
  const CarryingAssistanceParameters& ca = a.carrying;
  w.begin("carrying");
  w.begin("field", "cylindrical attracting potential field");
  w.value("diameter_m", number(ca.field.diameter_m), "m, > 0");
  w.value("stiffness_n_per_m", number(ca.field.stiffness_n_per_m), "k_pf, N/m, >= 0");
  w.value("damping_ns_per_m", number(ca.field.damping_ns_per_m), "d_pf, Ns/m, >= 0");
  w.value("capture_band_m", number(ca.field.capture_band_m), "m, >= 0");
  w.end();
  w.value("velocity_scale", number(ca.velocity_scale), "(0, 10]");
  w.value("mass_reduction_mode", std::string(to_string(ca.mass_reduction_mode)), "by | to");
  w.value("mass_reduction_sites", std::string(to_string(ca.mass_reduction_sites)), "both | slave");
  w.value("mass_kg", flow_axis_values(ca.mass_kg), "m_a, kg");
  w.value("damping_ns_per_m", flow_axis_values(ca.damping_ns_per_m), "d_a, Ns/m");
  w.end();
  w.begin("static_friction", "OIR §3");
  w.value("gain", number(a.static_friction.gain), "k, [0, 10]");
  w.value("velocity_threshold_m_per_s", number(a.static_friction.velocity_threshold_m_per_s),
          "epsilon, m/s, >= 0");
  w.end();
  w.end();
}

}  // namespace teleassist::config::detail
