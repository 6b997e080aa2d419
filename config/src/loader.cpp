// Configuration loader [DESIGN §9]. Each top-level section is one pair of functions
// (load_<section>, write_<section>) listed in kSections; see section.hpp for how a section is
// added. Keys not read by any section function are reported as unknown.

#include "teleassist/config/loader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "section.hpp"
#include "teleassist/config/yaml_reader.hpp"

namespace teleassist::config {

namespace {

using namespace detail;  // NOLINT(google-build-using-namespace): the section toolkit

// ---------------------------------------------------------------------------------------------
// scenario

void load_scenario(MapReader& m, Configuration& c, const LoadContext&) {
  m.require_enum("name", c.scenario.name, kScenarioNames);
  m.get("sample_rate_hz", c.scenario.sample_rate_hz, Range::closed(10.0, 10000.0));
}

// ---------------------------------------------------------------------------------------------
// recognition

void load_features(MapReader& m, FeatureParameters& f) {
  bool signals_ok = true;
  if (auto node = m.optional("signals")) {
    auto signals = node->as_enums(kFeatureSignalNames, Length::between(1, 4));
    signals_ok = signals && check_unique(*node, *signals, "signal");
    if (signals_ok) f.signals = std::move(*signals);
  }
  const bool subranges_ok =
      !m.has("subranges") || m.get("subranges", f.subranges, Range::closed(2, 16));
  if (signals_ok && subranges_ok && f.symbol_bits() > kMaxSymbolBits) {
    m.error("subranges",
            fmt::format("D·⌈log2 G⌉ ≤ {} symbol bits (D = {} signals)", kMaxSymbolBits,
                        f.signals.size()),
            fmt::format("G = {}, {} bits", f.subranges, f.symbol_bits()));
  }
  const std::size_t d = f.signals.size();
  const auto g = static_cast<std::size_t>(f.subranges);

  if (auto h = m.map("hysteresis")) {
    h->get_enum("statistic", f.hysteresis.statistic, kHysteresisStatisticNames);
    h->get("factor", f.hysteresis.factor, Range::closed(0.0, 100.0));
    if (signals_ok) {
      h->get("values", f.hysteresis.values, Length::exactly(d), kNonNegative);
    } else {
      h->allow({"values"});
    }
    h->finish();
  }

  if (auto node = m.optional("thresholds")) {
    if (!signals_ok || !subranges_ok) return;  // lengths cannot be checked meaningfully
    auto rows = node->elements(Length::exactly(d));
    if (!rows) return;
    std::vector<std::vector<double>> thresholds;
    bool ok = true;
    for (const auto& row : *rows) {
      auto values = row.as_doubles(Length::exactly(g - 1), kNonNegative);
      if (!values) {
        ok = false;
        continue;
      }
      // THMS eq. 1: subrange g lies between th_{g-1} and th_g, so thresholds must increase.
      for (std::size_t k = 1; k < values->size(); ++k) {
        if (!((*values)[k] > (*values)[k - 1])) {
          row.element(k, row.node()[k])
              .error(fmt::format("a threshold > {} (strictly increasing)", (*values)[k - 1]));
          ok = false;
        }
      }
      thresholds.push_back(std::move(*values));
    }
    if (ok) f.thresholds = std::move(thresholds);
  }
}

void load_kmeans(MapReader& m, KMeansParameters& k) {
  m.get("max_iterations", k.max_iterations, Range::closed(1, 100000));
  m.get("tolerance", k.tolerance, kNonNegative);
}

void load_adaptation(MapReader& m, ThresholdAdaptationParameters& a, std::size_t signals) {
  m.get("enabled", a.enabled);
  m.get("decay_c", a.decay_c, kNegative);
  m.get("decay_c_per_signal", a.decay_c_per_signal, Length::exactly(signals), kNegative);
  m.get("min_samples_per_task", a.min_samples_per_task, Range::closed(1, 1e9));
  m.get("update_period_s", a.update_period_s, Range::open_closed(0.0, 3600.0));
}

void load_hmm(MapReader& m, HmmTrainingParameters& h, const FeatureParameters& features) {
  if (auto node = m.optional("state_candidates")) {
    auto states = node->as_ints(Length::between(1, 16), Range::closed(1, 64));
    if (states && check_unique(*node, *states, "state count")) h.state_candidates = *states;
  }
  m.get("restarts", h.restarts, Range::closed(1, 1000));
  m.get("max_iterations", h.max_iterations, Range::closed(1, 100000));
  m.get("tolerance", h.tolerance, Range::closed_open(0.0, 1.0));
  if (m.get("emission_floor", h.emission_floor, Range::closed_open(0.0, 1.0))) {
    // Rows of B must still sum to 1 after flooring: M·floor < 1.
    const auto symbols = static_cast<double>(features.alphabet_size());
    if (!(symbols * h.emission_floor < 1.0)) {
      m.error("emission_floor",
              fmt::format("a number in [0, {}) so that M·floor < 1 (M = {} symbols)", 1.0 / symbols,
                          features.alphabet_size()));
    }
  }
  if (m.get("validation_fraction", h.validation_fraction, Range::closed_open(0.0, 1.0)) &&
      h.validation_fraction == 0.0 && h.state_candidates.size() > 1) {
    m.error("validation_fraction",
            "a number in (0, 1) when more than one state count is a candidate (model selection "
            "needs validation data, THMS §IV-B3)");
  }
  m.get("seed", h.seed);
}

void load_classifier(MapReader& m, ClassifierParameters& c, const LoadContext& context) {
  m.get_enum("mode", c.mode, kClassifierModeNames);
  m.get_enum("score", c.score, kScoreModeNames);
  m.get("idle_from_grasp", c.idle_from_grasp);
  std::string models;
  if (m.get("models", models)) {
    if (models.empty()) {
      m.error("models", "a path to a model file");
    } else {
      std::filesystem::path path(models);
      if (path.is_relative()) path = context.directory / path;
      c.models = path.lexically_normal();
    }
  }
}

void load_recognition(MapReader& m, Configuration& c, const LoadContext& context) {
  RecognitionParameters& r = c.recognition;
  if (auto s = m.map("features")) {
    load_features(*s, r.features);
    s->finish();
  }
  if (auto s = m.map("kmeans")) {
    load_kmeans(*s, r.kmeans);
    s->finish();
  }
  if (auto s = m.map("adaptation")) {
    load_adaptation(*s, r.adaptation, r.features.signals.size());
    s->finish();
  }
  if (auto s = m.map("hmm")) {
    load_hmm(*s, r.hmm, r.features);
    s->finish();
  }
  if (auto s = m.map("classifier")) {
    load_classifier(*s, r.classifier, context);
    s->finish();
  }
}

// ---------------------------------------------------------------------------------------------
// agreement

void load_force_agreement(MapReader& m, ForceAgreementParameters& a) {
  if (auto axes = read_axes(m)) a.axes = *axes;
  m.get("interactive_force_n", a.interactive_force_n, kPositive);
}

void load_carrying_agreement(MapReader& m, CarryingAgreementParameters& a, double sample_rate_hz) {
  if (auto axes = read_axes(m)) a.axes = *axes;
  Eigen::VectorXd threshold;
  if (m.get("interactive_acceleration_m_per_s2", threshold, Length::exactly(3), kPositive)) {
    a.interactive_acceleration_m_per_s2 = threshold;
  }
  m.get("lowpass_hz", a.lowpass_hz, Range::open(0.0, sample_rate_hz / 2.0));
}

void load_agreement(MapReader& m, Configuration& c, const LoadContext&) {
  AgreementParameters& a = c.agreement;
  m.get("enabled", a.enabled);
  m.get("adaptation_timer_s", a.adaptation_timer_s, Range::open_closed(0.0, 10.0));
  if (auto s = m.map("transportation")) {
    load_force_agreement(*s, a.transportation);
    s->finish();
  }
  if (auto s = m.map("positioning")) {
    load_force_agreement(*s, a.positioning);
    s->finish();
  }
  if (auto s = m.map("carrying")) {
    load_carrying_agreement(*s, a.carrying, c.scenario.sample_rate_hz);
    s->finish();
  }
}

// ---------------------------------------------------------------------------------------------
// YAML output

void write_scenario(const Configuration& c, YamlWriter& w) {
  w.value("name", std::string(to_string(c.scenario.name)), "hard_drive | sliding_object_1dof");
  w.value("sample_rate_hz", number(c.scenario.sample_rate_hz), "Hz, [10, 10000]");
}

void write_recognition(const Configuration& c, YamlWriter& w) {
  const RecognitionParameters& r = c.recognition;
  w.begin("features", "THMS §IV-A");
  w.value("signals",
          flow(r.features.signals, [](FeatureSignal s) { return std::string(to_string(s)); }));
  w.value("subranges", fmt::format("{}", r.features.subranges), "G, [2, 16]");
  w.begin("hysteresis", "THMS eq. 1-2");
  w.value("statistic", std::string(to_string(r.features.hysteresis.statistic)),
          "variance | stddev");
  w.value("factor", number(r.features.hysteresis.factor), "[0, 100]");
  if (!r.features.hysteresis.values.empty()) {
    w.value("values", flow_numbers(r.features.hysteresis.values), "signal units, per signal");
  }
  w.end();
  if (!r.features.thresholds.empty()) {
    w.value("thresholds", flow(r.features.thresholds, flow_numbers),
            "signal units, per signal G-1 increasing");
  }
  w.end();

  w.begin("kmeans", "THMS eq. 4-6");
  w.value("max_iterations", fmt::format("{}", r.kmeans.max_iterations), "[1, 100000]");
  w.value("tolerance", number(r.kmeans.tolerance), "signal units, >= 0");
  w.end();

  w.begin("adaptation", "THMS eq. 7-8");
  w.value("enabled", boolean(r.adaptation.enabled));
  w.value("decay_c", number(r.adaptation.decay_c), "1/(signal unit), < 0");
  if (!r.adaptation.decay_c_per_signal.empty()) {
    w.value("decay_c_per_signal", flow_numbers(r.adaptation.decay_c_per_signal),
            "1/(signal unit), each < 0");
  }
  w.value("min_samples_per_task", fmt::format("{}", r.adaptation.min_samples_per_task),
          "samples, [1, 1e9]");
  w.value("update_period_s", number(r.adaptation.update_period_s), "s, (0, 3600]");
  w.end();

  w.begin("hmm", "THMS §IV-B");
  w.value("state_candidates",
          flow(r.hmm.state_candidates, [](int n) { return fmt::format("{}", n); }), "each [1, 64]");
  w.value("restarts", fmt::format("{}", r.hmm.restarts), "[1, 1000]");
  w.value("max_iterations", fmt::format("{}", r.hmm.max_iterations), "[1, 100000]");
  w.value("tolerance", number(r.hmm.tolerance), "relative, [0, 1)");
  w.value("emission_floor", number(r.hmm.emission_floor),
          fmt::format("[0, 1), M*floor < 1, M = {}", r.features.alphabet_size()));
  w.value("validation_fraction", number(r.hmm.validation_fraction), "[0, 1)");
  w.value("seed", fmt::format("{}", r.hmm.seed));
  w.end();

  w.begin("classifier");
  w.value("mode", std::string(to_string(r.classifier.mode)), "pooled | per_assistance");
  w.value("score", std::string(to_string(r.classifier.score)), "per_symbol | raw");
  w.value("idle_from_grasp", boolean(r.classifier.idle_from_grasp));
  if (r.classifier.models) {
    w.value("models", quoted(r.classifier.models->string()));
  } else {
    w.comment("models: none configured");
  }
  w.end();
}

void write_agreement(const Configuration& c, YamlWriter& w) {
  const AgreementParameters& a = c.agreement;
  w.value("enabled", boolean(a.enabled));
  w.value("adaptation_timer_s", number(a.adaptation_timer_s), "s, (0, 10]");
  const auto force = [&w](std::string_view key, const ForceAgreementParameters& f) {
    w.begin(key);
    w.value("axes", flow_axes(f.axes), "subset of x, y, z");
    w.value("interactive_force_n", number(f.interactive_force_n), "N, > 0");
    w.end();
  };
  force("transportation", a.transportation);
  force("positioning", a.positioning);
  w.begin("carrying");
  w.value("axes", flow_axes(a.carrying.axes), "subset of x, y, z");
  const auto& dt = a.carrying.interactive_acceleration_m_per_s2;
  w.value("interactive_acceleration_m_per_s2", flow_numbers({dt.x(), dt.y(), dt.z()}),
          "m/s^2 per axis, > 0");
  w.value("lowpass_hz", number(a.carrying.lowpass_hz), "Hz, (0, sample_rate_hz/2)");
  w.end();
}

// ---------------------------------------------------------------------------------------------

struct Section {
  std::string_view key;
  bool required;
  std::string_view comment;
  SectionLoader load;
  SectionWriter write;
};

// Order matters: later sections may depend on earlier ones (agreement reads the sample rate).
constexpr Section kSections[] = {
    {"scenario", true, "", load_scenario, write_scenario},
    {"recognition", false, "THMS §IV", load_recognition, write_recognition},
    {"agreement", false, "AGR §2.4-2.5", load_agreement, write_agreement},
    {"control", false, "DESIGN §3.2-3.3", load_control, write_control},
    {"devices", false, "DESIGN §4, docs/kinematics.md", load_devices, write_devices},
    {"safety", false, "DESIGN §4, docs/safety.md", load_safety, write_safety},
    {"runtime", false, "DESIGN §4, docs/realtime.md", load_runtime, write_runtime},
    {"can", false, "DESIGN §5: buses, JR3 sensors, CiA 402 drives", load_can, write_can},
    {"ipc", false, "DESIGN §6", load_ipc, write_ipc},
    {"simulation", false, "DESIGN §8, docs/hil.md", load_simulation, write_simulation},
};

Configuration load_document(const YamlDocument& document, const std::filesystem::path& file) {
  Configuration configuration;
  LoadContext context{file.parent_path()};
  const NodeReader root = document.root();
  if (!root.is_map()) {
    std::string sections;
    for (const auto& s : kSections) sections += (sections.empty() ? "" : ", ") + std::string(s.key);
    root.error(fmt::format("a map with the sections {}", sections));
    return configuration;
  }
  MapReader top(root);
  for (const auto& section : kSections) {
    auto map = section.required ? top.require_map(section.key) : top.map(section.key);
    if (map) {
      section.load(*map, configuration, context);
      map->finish();
    }
  }
  top.finish();
  return configuration;
}

}  // namespace

Configuration load_configuration_from_string(std::string_view text,
                                             const std::filesystem::path& file) {
  try {
    YamlDocument document = YamlDocument::parse(text, file.string());
    Configuration configuration = load_document(document, file);
    document.throw_if_errors();
    return configuration;
  } catch (const ConfigError& e) {
    throw ConfigErrors(e);
  }
}

Configuration load_configuration(const std::filesystem::path& file) {
  try {
    YamlDocument document = YamlDocument::load_file(file);
    Configuration configuration = load_document(document, file);
    document.throw_if_errors();
    return configuration;
  } catch (const ConfigError& e) {
    throw ConfigErrors(e);
  }
}

std::string to_yaml(const Configuration& configuration) {
  YamlWriter w;
  for (const auto& section : kSections) {
    w.begin(section.key, section.comment);
    section.write(configuration, w);
    w.end();
  }
  return std::move(w).str();
}

}  // namespace teleassist::config
