#pragma once
// Private to the config library: what every section of the configuration file shares — the
// load context, common ranges and checks, and the YAML writer used by `check-config`.
//
// A section (DESIGN §9) is one pair of functions, load_<key>(MapReader&, Configuration&, const
// LoadContext&) and write_<key>(const Configuration&, YamlWriter&), declared at the end of this
// header, defined in loader.cpp or in its own section_<key>.cpp, and listed once in kSections
// (loader.cpp). Keys not read by any section function are reported as unknown.

#include <fmt/format.h>

#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/config/parameters.hpp"
#include "teleassist/config/yaml_reader.hpp"

namespace teleassist::config::detail {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Finite and ≥ 0 (norms, thresholds, hysteresis widths).
constexpr Range kNonNegative = Range::closed_open(0.0, kInf);
constexpr Range kPositive = Range::open(0.0, kInf);
constexpr Range kNegative = Range::open(-kInf, 0.0);

struct LoadContext {
  std::filesystem::path directory;  // of the config file, for relative paths
};

// ---------------------------------------------------------------------------------------------
// Small checks shared by the sections

// Reports the second occurrence of any repeated element of the sequence `seq`.
template <class T>
bool check_unique(const NodeReader& seq, const std::vector<T>& values, std::string_view what) {
  bool ok = true;
  for (std::size_t i = 0; i < values.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (values[j] == values[i]) {
        NodeReader element = seq.element(i, seq.node()[i]);
        element.error(fmt::format("each {} at most once", what),
                      fmt::format("{} again (also element {})", element.describe_value(), j));
        ok = false;
        break;
      }
    }
  }
  return ok;
}

inline std::optional<AxisSelection> read_axes(MapReader& map) {
  auto node = map.optional("axes");
  if (!node) return std::nullopt;
  auto indices = node->as_enum_indices(kAxisNames, Length::between(1, 3));
  if (!indices || !check_unique(*node, *indices, "axis")) return std::nullopt;
  AxisSelection axes{false, false, false};
  for (auto i : *indices) axes[i] = true;
  return axes;
}

// ---------------------------------------------------------------------------------------------
// YAML output

inline std::string number(double v) {
  return fmt::format("{}", v);
}

inline std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (char ch : text) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  out += '"';
  return out;
}

template <class T, class Format>
std::string flow(const std::vector<T>& values, Format format) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += ", ";
    out += format(values[i]);
  }
  return out + "]";
}

inline std::string flow_numbers(const std::vector<double>& values) {
  return flow(values, number);
}

inline std::string flow_axes(const AxisSelection& axes) {
  std::vector<std::string_view> names;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    if (axes[i]) names.push_back(kAxisNames[i]);
  }
  return flow(names, [](std::string_view n) { return std::string(n); });
}

inline std::string boolean(bool v) {
  return v ? "true" : "false";
}

// Indented block YAML with a trailing comment per key.
class YamlWriter {
 public:
  void begin(std::string_view key, std::string_view comment = {}) {
    line(fmt::format("{}:", key), comment);
    ++depth_;
  }
  void end() { --depth_; }
  void value(std::string_view key, const std::string& text, std::string_view comment = {}) {
    line(fmt::format("{}: {}", key, text), comment);
  }
  void comment(std::string_view text) { line(fmt::format("# {}", text), {}); }
  // One element of a block sequence ("- text") under the current key.
  void item(const std::string& text) { line(fmt::format("- {}", text), {}); }
  // One element of a block sequence of maps: "- key: text", later keys indented under it
  // until end_item().
  void item(std::string_view key, const std::string& text, std::string_view comment = {}) {
    line(fmt::format("- {}: {}", key, text), comment);
    ++depth_;
  }
  void end_item() { --depth_; }
  [[nodiscard]] std::string str() && { return std::move(out_); }

 private:
  void line(const std::string& text, std::string_view comment) {
    out_.append(static_cast<std::size_t>(depth_) * 2, ' ');
    out_ += text;
    if (!comment.empty()) {
      out_ += "  # ";
      out_ += comment;
    }
    out_ += '\n';
  }
  std::string out_;
  int depth_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Section functions (one pair per top-level key of the configuration file)

using SectionLoader = void (*)(MapReader&, Configuration&, const LoadContext&);
using SectionWriter = void (*)(const Configuration&, YamlWriter&);

// Sections defined in their own section_<key>.cpp (scenario, recognition and agreement live in
// loader.cpp). Add one pair per new section here and one row in kSections.
void load_safety(MapReader& m, Configuration& c, const LoadContext& context);
void write_safety(const Configuration& c, YamlWriter& w);
void load_runtime(MapReader& m, Configuration& c, const LoadContext& context);
void write_runtime(const Configuration& c, YamlWriter& w);

void load_devices(MapReader& m, Configuration& c,
                  const LoadContext& context);  // section_devices.cpp
void write_devices(const Configuration& c, YamlWriter& w);

// control (section_control.cpp)
void load_control(MapReader& m, Configuration& c, const LoadContext& context);
void write_control(const Configuration& c, YamlWriter& w);
// Spectral radius of the exact ZOH mass-damper closed by a spring on the sampled position.
double sampled_spring_spectral_radius(double mass, double damping, double stiffness, double period);

void load_can(MapReader& m, Configuration& c, const LoadContext& context);  // section_can.cpp
void write_can(const Configuration& c, YamlWriter& w);

void load_ipc(MapReader& m, Configuration& c, const LoadContext& context);  // section_ipc.cpp
void write_ipc(const Configuration& c, YamlWriter& w);

// simulation (section_simulation.cpp)
void load_simulation(MapReader& m, Configuration& c, const LoadContext& context);
void write_simulation(const Configuration& c, YamlWriter& w);

}  // namespace teleassist::config::detail
