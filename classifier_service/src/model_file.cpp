#include "teleassist/classifier_service/model_file.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

#include "teleassist/config/parameters.hpp"
#include "teleassist/config/yaml_reader.hpp"

namespace teleassist::classifier {
namespace {

using config::ConfigError;
using config::ConfigErrors;
using config::Length;
using config::MapReader;
using config::NodeReader;
using config::Range;

// The signal names of the configuration (config/parameters.hpp), in its order.
constexpr auto kSignalNames = [] {
  std::array<std::string_view, std::size(config::kFeatureSignalNames)> names{};
  for (std::size_t i = 0; i < names.size(); ++i) {
    names[i] = config::kFeatureSignalNames[i].name;
  }
  return names;
}();

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr Range kFinite = Range::open(-kInf, kInf);

std::string sum_expectation() {
  return fmt::format("a row summing to 1 within {:g}", kProbabilitySumTolerance);
}

// Checks that a probability vector sums to 1; `at` names the row in the error.
void check_row_sum(const NodeReader& at, double sum) {
  if (!(std::abs(sum - 1.0) <= kProbabilitySumTolerance)) {
    at.error(sum_expectation(), fmt::format("a sum of {:.17g}", sum));
  }
}

void check_matrix_rows(const NodeReader& matrix, const Eigen::MatrixXd& m) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    const auto row = static_cast<std::size_t>(i);
    check_row_sum(matrix.element(row, matrix.node()[row]), m.row(i).sum());
  }
}

std::optional<DiscreteHmm> read_hmm(MapReader& map, int& states, int& symbols) {
  bool ok = map.require("states", states, Range::closed(1, 1024));
  ok = map.require("symbols", symbols, Range::closed(1, 1 << 24)) && ok;
  if (!ok) {
    map.allow({"initial", "transition", "emission"});
    return std::nullopt;
  }
  const auto n = static_cast<std::size_t>(states);
  const auto m = static_cast<std::size_t>(symbols);
  const Range probability = Range::closed(0.0, 1.0);
  DiscreteHmm hmm;
  bool good = true;
  if (map.require("initial", hmm.initial, Length::exactly(n), probability)) {
    check_row_sum(*map.optional("initial"), hmm.initial.sum());
  } else {
    good = false;
  }
  if (map.require("transition", hmm.transition, Length::exactly(n), Length::exactly(n),
                  probability)) {
    check_matrix_rows(*map.optional("transition"), hmm.transition);
  } else {
    good = false;
  }
  if (map.require("emission", hmm.emission, Length::exactly(n), Length::exactly(m), probability)) {
    check_matrix_rows(*map.optional("emission"), hmm.emission);
  } else {
    good = false;
  }
  return good ? std::optional<DiscreteHmm>(std::move(hmm)) : std::nullopt;
}

std::optional<TaskClassifierModel> read_classifier(MapReader& map) {
  TaskClassifierModel classifier;
  bool ok = true;
  if (auto a =
          map.required("assistance", "one of none, transportation, positioning, carrying, any")) {
    if (auto index = a->as_enum_index(kAssistanceNames)) {
      classifier.assistance = static_cast<Assistance>(*index);
    } else {
      ok = false;
    }
  } else {
    ok = false;
  }
  auto models = map.required("models", "a sequence of task models");
  if (!models) {
    return std::nullopt;
  }
  auto elements = models->elements(Length::between(1, kTaskCount));
  if (!elements) {
    return std::nullopt;
  }
  int alphabet = 0;
  for (const NodeReader& element : *elements) {
    auto model_map = element.as_map();
    if (!model_map) {
      ok = false;
      continue;
    }
    TaskModel model;
    if (auto t =
            model_map->required("task", "one of idle, transportation, positioning, carrying")) {
      if (auto index = t->as_enum_index(kTaskNames)) {
        model.task = static_cast<Task>(*index);
        for (const auto& earlier : classifier.models) {
          if (earlier.task == model.task) {
            t->error("a task that has no other model in this classifier");
            ok = false;
          }
        }
      } else {
        ok = false;
      }
    } else {
      ok = false;
    }
    int states = 0;
    int symbols = 0;
    auto hmm = read_hmm(*model_map, states, symbols);
    if (symbols > 0) {
      if (alphabet == 0) {
        alphabet = symbols;
      } else if (symbols != alphabet) {
        model_map->error("symbols",
                         fmt::format("{} like the other models of this classifier", alphabet));
        ok = false;
      }
    }
    if (auto w = model_map->require_map("window")) {
      w->require("median", model.windows.median, Range::closed(1.0, kMaxWindowLength));
      w->require("stddev", model.windows.stddev, Range::closed(0.0, kMaxWindowLength));
      w->finish();
    } else {
      ok = false;
    }
    model_map->finish();
    if (!hmm) {
      ok = false;
      continue;
    }
    model.hmm = std::move(*hmm);
    classifier.models.push_back(std::move(model));
  }
  map.finish();
  return ok ? std::optional<TaskClassifierModel>(std::move(classifier)) : std::nullopt;
}

std::optional<FeatureModel> read_features(MapReader& map) {
  FeatureModel f;
  bool ok = true;
  if (auto s = map.required("signals", "a sequence of signal names")) {
    if (auto indices = s->as_enum_indices(kSignalNames, Length::between(1, 8))) {
      for (auto i : *indices) {
        f.signals.emplace_back(kSignalNames[i]);
      }
    } else {
      ok = false;
    }
  } else {
    ok = false;
  }
  ok = map.require("subranges", f.subranges, Range::closed(2, 16)) && ok;
  const std::size_t d = f.signals.size();
  if (auto th = map.required("thresholds", "one sequence of G-1 thresholds per signal")) {
    if (auto rows = th->elements(ok ? Length::exactly(d) : Length::any())) {
      for (const NodeReader& row : *rows) {
        const Length len =
            ok ? Length::exactly(static_cast<std::size_t>(f.subranges - 1)) : Length::any();
        auto values = row.as_doubles(len, kFinite);
        if (!values) {
          ok = false;
          continue;
        }
        for (std::size_t g = 1; g < values->size(); ++g) {
          if (!((*values)[g] > (*values)[g - 1])) {
            row.error("strictly increasing thresholds");
            ok = false;
            break;
          }
        }
        f.thresholds.push_back(std::move(*values));
      }
    } else {
      ok = false;
    }
  } else {
    ok = false;
  }
  ok = map.require("hysteresis", f.hysteresis, ok ? Length::exactly(d) : Length::any(),
                   Range::closed_open(0.0, kInf)) &&
       ok;
  map.finish();
  return ok ? std::optional<FeatureModel>(std::move(f)) : std::nullopt;
}

std::optional<AgreementThresholdModel> read_agreement(MapReader& map) {
  AgreementThresholdModel a;
  const Range positive = Range::greater_than(0.0);
  if (auto ct = map.map("transportation")) {
    double v = 0.0;
    if (ct->require("interactive_force_n", v, positive)) {
      a.transportation_interactive_force_n = v;
    }
    ct->finish();
  }
  if (auto cp = map.map("positioning")) {
    double v = 0.0;
    if (cp->require("interactive_force_n", v, positive)) {
      a.positioning_interactive_force_n = v;
    }
    cp->finish();
  }
  if (auto ca = map.map("carrying")) {
    std::vector<double> v;
    if (ca->require("interactive_acceleration_m_per_s2", v, Length::exactly(3), positive)) {
      a.carrying_interactive_acceleration_m_per_s2 = std::array<double, 3>{v[0], v[1], v[2]};
    }
    ca->finish();
  }
  map.finish();
  return a;
}

std::optional<TrainingSeeds> read_training_seeds(MapReader& map) {
  TrainingSeeds t;
  bool ok = true;
  if (auto list = map.optional("trials")) {
    if (auto ranges = list->elements()) {
      for (const NodeReader& r : *ranges) {
        auto pair = r.elements(Length::exactly(2));
        if (!pair) {
          ok = false;
          continue;
        }
        const auto first = (*pair)[0].as_uint64();
        const auto last = (*pair)[1].as_uint64();
        if (!first || !last) {
          ok = false;
        } else if (*first > *last) {
          r.error("[first, last] with first <= last");
          ok = false;
        } else {
          t.trial_ranges.push_back({*first, *last});
        }
      }
    } else {
      ok = false;
    }
  }
  if (auto list = map.optional("populations")) {
    if (auto seeds = list->elements()) {
      for (const NodeReader& s : *seeds) {
        if (auto v = s.as_uint64()) {
          t.population_seeds.push_back(*v);
        } else {
          ok = false;
        }
      }
    } else {
      ok = false;
    }
  }
  map.finish();
  return ok ? std::optional<TrainingSeeds>(std::move(t)) : std::nullopt;
}

// The comment lines before the first YAML line: provenance that a rewrite keeps.
std::vector<std::string> leading_comments(std::string_view text) {
  std::vector<std::string> comments;
  std::size_t pos = 0;
  while (pos < text.size() && text[pos] == '#') {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos + 1, end - pos - 1);
    if (!line.empty() && line.front() == ' ') {
      line.remove_prefix(1);
    }
    if (!line.empty() && line.back() == '\r') {
      line.remove_suffix(1);
    }
    comments.emplace_back(line);
    pos = end + 1;
  }
  return comments;
}

ModelSet read_document(config::YamlDocument& doc, std::string_view text) {
  ModelSet set;
  set.header_comments = leading_comments(text);
  auto root = doc.root().as_map();
  if (root) {
    std::string format;
    if (root->require("format", format) && format != kModelFormat) {
      root->error("format", fmt::format("'{}'", kModelFormat), fmt::format("'{}'", format));
    }
    if (auto f = root->map("features")) {
      set.features = read_features(*f);
    }
    if (auto a = root->map("agreement_thresholds")) {
      set.agreement_thresholds = read_agreement(*a);
    }
    if (auto t = root->map("training_seeds")) {
      set.training_seeds = read_training_seeds(*t);
    }
    if (auto list = root->required("classifiers", "a sequence of classifiers")) {
      if (auto elements = list->elements(Length::at_least(1))) {
        for (const NodeReader& element : *elements) {
          if (auto c = element.as_map()) {
            if (auto classifier = read_classifier(*c)) {
              for (const auto& earlier : set.classifiers) {
                if (earlier.assistance == classifier->assistance) {
                  element.error("a classifier for an assistance that has no other classifier");
                }
              }
              set.classifiers.push_back(std::move(*classifier));
            }
          }
        }
      }
    }
    for (std::size_t c = 1; c < set.classifiers.size(); ++c) {
      const int m = set.classifiers[c].models.front().hmm.symbols();
      if (m != set.symbols()) {
        root->error("classifiers",
                    fmt::format("every classifier over the same {} symbols", set.symbols()),
                    fmt::format("{} symbols in classifiers[{}]", m, c));
        break;
      }
    }
    if (set.features && !set.classifiers.empty()) {
      const auto d = static_cast<int>(set.features->signals.size());
      int bits = 0;
      while ((1 << bits) < set.features->subranges) {
        ++bits;
      }
      const long long expected = 1LL << (d * bits);
      if (set.symbols() != expected) {
        root->error("classifiers",
                    fmt::format("models over the {} CFN symbols of {} signals with {} subranges",
                                expected, d, set.features->subranges),
                    fmt::format("{} symbols", set.symbols()));
      }
    }
    root->finish();
  }
  doc.throw_if_errors();
  return set;
}

void append_vector(std::string& out, const Eigen::Ref<const Eigen::RowVectorXd>& v) {
  out += '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i > 0) {
      out += ", ";
    }
    out += fmt::format("{:.17g}", v(i));
  }
  out += ']';
}

void append_matrix(std::string& out, const Eigen::MatrixXd& m, std::string_view indent) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    out += fmt::format("\n{}- ", indent);
    append_vector(out, m.row(i));
  }
}

}  // namespace

const TaskClassifierModel* ModelSet::classifier(Assistance assistance) const noexcept {
  for (const auto& c : classifiers) {
    if (c.assistance == assistance) {
      return &c;
    }
  }
  return nullptr;
}

int ModelSet::symbols() const noexcept {
  for (const auto& c : classifiers) {
    for (const auto& m : c.models) {
      return m.hmm.symbols();
    }
  }
  return 0;
}

std::vector<std::array<std::uint64_t, 2>> TrainingSeeds::ranges_of(
    std::vector<std::uint64_t> seeds) {
  std::sort(seeds.begin(), seeds.end());
  std::vector<std::array<std::uint64_t, 2>> ranges;
  for (const std::uint64_t s : seeds) {
    if (!ranges.empty() && s <= ranges.back()[1] + 1) {
      ranges.back()[1] = std::max(ranges.back()[1], s);
    } else {
      ranges.push_back({s, s});
    }
  }
  return ranges;
}

std::string training_seed_overlap(const ModelSet& models, std::uint64_t first_seed,
                                  std::size_t trials,
                                  std::optional<std::uint64_t> population_seed) {
  if (!models.training_seeds || trials == 0) {
    return {};
  }
  const TrainingSeeds& t = *models.training_seeds;
  const std::uint64_t last_seed = first_seed + (trials - 1);
  std::string out;
  for (const auto& r : t.trial_ranges) {
    if (first_seed <= r[1] && r[0] <= last_seed) {
      out += fmt::format("{}trial seeds {}..{} overlap training seeds {}..{}",
                         out.empty() ? "" : "; ", first_seed, last_seed, r[0], r[1]);
    }
  }
  if (population_seed && std::find(t.population_seeds.begin(), t.population_seeds.end(),
                                   *population_seed) != t.population_seeds.end()) {
    out += fmt::format("{}population seed {} drew the training operators", out.empty() ? "" : "; ",
                       *population_seed);
  }
  return out;
}

ModelSet read_model_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in || !std::filesystem::is_regular_file(file)) {
    (void)config::YamlDocument::load_file(file);  // throws the missing/directory/unreadable error
  }
  std::ostringstream text;
  text << in.rdbuf();
  const std::string contents = text.str();
  auto doc = config::YamlDocument::parse(contents, file.string());
  return read_document(doc, contents);
}

ModelSet parse_model_file(std::string_view text, const std::string& file_name) {
  auto doc = config::YamlDocument::parse(text, file_name);
  return read_document(doc, text);
}

std::string format_model_file(const ModelSet& models) {
  std::string out;
  for (const auto& line : models.header_comments) {
    out += fmt::format("# {}\n", line);
  }
  out += fmt::format("format: {}\n", kModelFormat);
  if (models.features) {
    const FeatureModel& f = *models.features;
    out += "features:\n  signals: [";
    for (std::size_t i = 0; i < f.signals.size(); ++i) {
      out += (i > 0 ? ", " : "") + f.signals[i];
    }
    out += fmt::format("]\n  subranges: {}\n  thresholds:", f.subranges);
    for (const auto& row : f.thresholds) {
      out += "\n    - ";
      append_vector(out, Eigen::Map<const Eigen::RowVectorXd>(
                             row.data(), static_cast<Eigen::Index>(row.size())));
    }
    out += "\n  hysteresis: ";
    append_vector(out, Eigen::Map<const Eigen::RowVectorXd>(
                           f.hysteresis.data(), static_cast<Eigen::Index>(f.hysteresis.size())));
    out += '\n';
  }
  if (models.agreement_thresholds) {
    const AgreementThresholdModel& a = *models.agreement_thresholds;
    out += "agreement_thresholds:";
    if (a.transportation_interactive_force_n) {
      out += fmt::format("\n  transportation: {{interactive_force_n: {:.17g}}}",
                         *a.transportation_interactive_force_n);
    }
    if (a.positioning_interactive_force_n) {
      out += fmt::format("\n  positioning: {{interactive_force_n: {:.17g}}}",
                         *a.positioning_interactive_force_n);
    }
    if (a.carrying_interactive_acceleration_m_per_s2) {
      const auto& v = *a.carrying_interactive_acceleration_m_per_s2;
      out += fmt::format(
          "\n  carrying: {{interactive_acceleration_m_per_s2: [{:.17g}, {:.17g}, {:.17g}]}}", v[0],
          v[1], v[2]);
    }
    if (!a.transportation_interactive_force_n && !a.positioning_interactive_force_n &&
        !a.carrying_interactive_acceleration_m_per_s2) {
      out += " {}";
    }
    out += '\n';
  }
  if (models.training_seeds) {
    const TrainingSeeds& t = *models.training_seeds;
    out += "training_seeds:\n  trials: [";
    for (std::size_t i = 0; i < t.trial_ranges.size(); ++i) {
      out +=
          fmt::format("{}[{}, {}]", i > 0 ? ", " : "", t.trial_ranges[i][0], t.trial_ranges[i][1]);
    }
    out += fmt::format("]\n  populations: [{}]\n", fmt::join(t.population_seeds, ", "));
  }
  out += "classifiers:\n";
  for (const auto& c : models.classifiers) {
    out += fmt::format("  - assistance: {}\n    models:\n", to_string(c.assistance));
    for (const auto& m : c.models) {
      out += fmt::format("      - task: {}\n        states: {}\n        symbols: {}\n",
                         to_string(m.task), m.hmm.states(), m.hmm.symbols());
      out += "        initial: ";
      append_vector(out, m.hmm.initial.transpose());
      out += "\n        transition:";
      append_matrix(out, m.hmm.transition, "          ");
      out += "\n        emission:";
      append_matrix(out, m.hmm.emission, "          ");
      out += fmt::format("\n        window: {{median: {:.17g}, stddev: {:.17g}}}\n",
                         m.windows.median, m.windows.stddev);
    }
  }
  return out;
}

void write_model_file(const ModelSet& models, const std::filesystem::path& file) {
  const std::string text = format_model_file(models);
  std::filesystem::path tmp = file;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) {
      throw std::runtime_error(fmt::format("{}: cannot write the model file", tmp.string()));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(
        fmt::format("{}: cannot write the model file ({})", file.string(), ec.message()));
  }
}

std::vector<SymbolSequence> parse_sequences(std::string_view text, const std::string& file_name,
                                            int alphabet_size) {
  std::vector<SymbolSequence> sequences;
  std::vector<ConfigError> errors;
  int line_number = 0;
  std::size_t pos = 0;
  while (pos <= text.size() && errors.size() < 20) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos, end - pos);
    ++line_number;
    pos = end + 1;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    SymbolSequence seq;
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) {
        ++i;
      }
      if (i >= line.size()) {
        break;
      }
      const std::size_t start = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') {
        ++i;
      }
      const std::string_view token = line.substr(start, i - start);
      std::uint64_t value = 0;
      const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
      const config::SourceLocation where{line_number, static_cast<int>(start) + 1};
      const std::string got = fmt::format("'{}'", token);
      if (ec != std::errc{} || ptr != token.data() + token.size() || value > 0xFFFFFFFFu) {
        errors.emplace_back(file_name, "", "a non-negative integer symbol", got, where);
      } else if (alphabet_size > 0 && value >= static_cast<std::uint64_t>(alphabet_size)) {
        errors.emplace_back(file_name, "",
                            fmt::format("a symbol below the alphabet size {}", alphabet_size), got,
                            where);
      } else {
        seq.push_back(static_cast<Symbol>(value));
      }
    }
    if (!seq.empty()) {
      sequences.push_back(std::move(seq));
    }
  }
  if (!errors.empty()) {
    throw ConfigErrors(std::move(errors));
  }
  return sequences;
}

std::vector<SymbolSequence> read_sequence_file(const std::filesystem::path& file,
                                               int alphabet_size) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    throw ConfigErrors(
        ConfigError(file.string(), "", "a readable symbol sequence file", "a directory"));
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw ConfigErrors(ConfigError(file.string(), "", "a readable symbol sequence file",
                                   "a file that cannot be opened"));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_sequences(text.str(), file.string(), alphabet_size);
}

}  // namespace teleassist::classifier
