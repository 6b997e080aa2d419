// Recording CSV (DESIGN §8, docs/recording.md): writer and strict reader.

#include "teleassist/ipc/recording.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleassist/config/error.hpp"

namespace teleassist::ipc {

namespace {

constexpr std::array<std::string_view, kTaskCount> kTaskNames = {"idle", "transportation",
                                                                 "positioning", "carrying"};
constexpr std::array<std::string_view, 3> kLabelStatusNames = {"fresh", "stale", "invalid"};
constexpr std::array<char, 3> kAxes = {'x', 'y', 'z'};

void add_vec3(std::vector<std::string>& c, std::string_view prefix, std::string_view unit) {
  for (const char axis : kAxes) {
    c.push_back(std::string(prefix) + '_' + axis + '_' + std::string(unit));
  }
}

std::vector<std::string> make_columns() {
  std::vector<std::string> c = {"time_s",       "cycle",     "ground_truth",    "assistance",
                                "blend_weight", "raw_label", "corrected_label", "label_status",
                                "dc",           "grasp"};
  add_vec3(c, "f_h", "n");
  add_vec3(c, "f_e", "n");
  add_vec3(c, "f_i", "n");
  add_vec3(c, "a_i", "m_per_s2");
  add_vec3(c, "x_m", "m");
  add_vec3(c, "v_m", "m_per_s");
  add_vec3(c, "x_s", "m");
  add_vec3(c, "v_s", "m_per_s");
  c.emplace_back("signal_count");
  for (std::size_t s = 0; s < kMaxSignals; ++s) c.push_back("signal_" + std::to_string(s));
  c.emplace_back("symbols");
  c.emplace_back("safe_stop");
  c.emplace_back("safety_causes");
  // Optional trailing columns (kOptionalRecordingColumns).
  add_vec3(c, "v_m_cmd", "m_per_s");
  add_vec3(c, "v_s_cmd", "m_per_s");
  c.emplace_back("e_master_port_j");
  c.emplace_back("e_network_j");
  c.emplace_back("e_scaled_network_j");  // kScaledEnergyColumns
  return c;
}

void append_number(std::string& line, double v) {
  // "%.17g": std::to_chars with a precision is printf's conversion in the C locale by definition
  // ([charconv.to.chars]), the same bytes, without glibc's multi-precision printf (which took an
  // eighth of a lock-step trial writing its recording).
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
  line.append(buf, r.ptr);
}

void append_unsigned(std::string& line, std::uint64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  line.append(buf, r.ptr);
}

// One field of a row being parsed, with its position for the error message.
struct Field {
  std::string_view text;
  int column = 0;  // 1-based character column in the line
};

class RowParser {
 public:
  RowParser(const std::string& source, int line, std::vector<Field> fields)
      : source_(source), line_(line), fields_(std::move(fields)) {}

  [[noreturn]] void fail(std::size_t index, const std::string& expected) const {
    throw config::ConfigError(source_, recording_columns()[index], expected,
                              "'" + std::string(fields_[index].text) + "'",
                              config::SourceLocation{line_, fields_[index].column});
  }

  double number(std::size_t i) const {
    const auto t = fields_[i].text;
    double v = 0.0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || r.ec != std::errc{} || r.ptr != t.data() + t.size() || !std::isfinite(v)) {
      fail(i, "a finite number");
    }
    return v;
  }

  std::uint64_t unsigned_value(std::size_t i, std::uint64_t max) const {
    const auto t = fields_[i].text;
    std::uint64_t v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || r.ec != std::errc{} || r.ptr != t.data() + t.size() || v > max) {
      fail(i, "an integer in [0, " + std::to_string(max) + "]");
    }
    return v;
  }

  bool flag(std::size_t i) const {
    const auto t = fields_[i].text;
    if (t == "0") return false;
    if (t == "1") return true;
    fail(i, "0 or 1");
  }

  std::uint8_t task(std::size_t i) const {
    const auto id = task_id_from_name(fields_[i].text);
    if (!id) fail(i, "idle, transportation, positioning, carrying or unknown");
    return *id;
  }

  config::AssistanceLaw assistance(std::size_t i) const {
    for (const auto& n : config::kAssistanceLawNames) {
      if (n.name == fields_[i].text) return n.value;
    }
    fail(i, "none, transportation, positioning, carrying or static_friction");
  }

  RecordedLabelStatus label_status(std::size_t i) const {
    for (std::size_t k = 0; k < kLabelStatusNames.size(); ++k) {
      if (kLabelStatusNames[k] == fields_[i].text) return static_cast<RecordedLabelStatus>(k);
    }
    fail(i, "fresh, stale or invalid");
  }

  RecordedVec3 vec3(std::size_t first) const {
    return {number(first), number(first + 1), number(first + 2)};
  }

  // "s0;s1;…" (possibly empty), at most kMaxSignals symbols below 2^31.
  std::uint8_t symbols(std::size_t i, std::array<std::uint32_t, kMaxSignals>& out) const {
    const auto t = fields_[i].text;
    std::uint8_t n = 0;
    std::size_t pos = 0;
    while (pos < t.size()) {
      const std::size_t end = std::min(t.find(';', pos), t.size());
      std::uint32_t v = 0;
      const auto r = std::from_chars(t.data() + pos, t.data() + end, v);
      if (end == pos || r.ec != std::errc{} || r.ptr != t.data() + end || n == kMaxSignals) {
        fail(i, "at most " + std::to_string(kMaxSignals) +
                    " non-negative integer symbols separated by ';'");
      }
      out[n++] = v;
      pos = end + 1;
      if (end + 1 == t.size()) fail(i, "no trailing ';'");
    }
    return n;
  }

 private:
  const std::string& source_;
  int line_;
  std::vector<Field> fields_;
};

std::vector<Field> split(const std::string& line) {
  std::vector<Field> f;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string::npos ? line.size() : comma;
    f.push_back({std::string_view(line).substr(start, end - start), static_cast<int>(start) + 1});
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return f;
}

}  // namespace

const std::vector<std::string>& recording_columns() {
  static const std::vector<std::string> columns = make_columns();
  return columns;
}

std::string_view task_name(std::uint8_t task_id) noexcept {
  return task_id < kTaskCount ? kTaskNames[task_id] : std::string_view("unknown");
}

std::optional<std::uint8_t> task_id_from_name(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kTaskNames.size(); ++i) {
    if (kTaskNames[i] == name) return static_cast<std::uint8_t>(i);
  }
  if (name == "unknown") return kNoLabel;
  return std::nullopt;
}

RecordingWriter::RecordingWriter(std::ostream& out, std::span<const std::string> header_lines)
    : out_(out) {
  out_ << "# " << kRecordingFormat << '\n';
  for (const auto& line : header_lines) out_ << "# " << line << '\n';
  const auto& c = recording_columns();
  for (std::size_t i = 0; i < c.size(); ++i) out_ << (i == 0 ? "" : ",") << c[i];
  out_ << '\n';
  line_.reserve(1024);
}

void RecordingWriter::write(const RecordingRow& r) {
  std::string& l = line_;
  l.clear();
  auto num = [&](double v) {
    append_number(l, v);
    l.push_back(',');
  };
  auto uns = [&](std::uint64_t v) {
    append_unsigned(l, v);
    l.push_back(',');
  };
  auto text = [&](std::string_view t) {
    l.append(t);
    l.push_back(',');
  };
  auto vec = [&](const RecordedVec3& v) {
    for (const double x : v) num(x);
  };
  num(r.time_s);
  uns(r.cycle);
  text(task_name(r.ground_truth));
  text(config::to_string(r.assistance));
  num(r.blend_weight);
  text(task_name(r.raw_label));
  text(task_name(r.corrected_label));
  text(kLabelStatusNames[static_cast<std::size_t>(r.label_status)]);
  uns(r.disagreement ? 1 : 0);
  uns(r.grasp ? 1 : 0);
  vec(r.human_force_n);
  vec(r.environment_force_n);
  vec(r.interactive_force_n);
  vec(r.interactive_acceleration_m_per_s2);
  vec(r.master_position_m);
  vec(r.master_velocity_m_per_s);
  vec(r.slave_position_m);
  vec(r.slave_velocity_m_per_s);
  uns(r.signal_count);
  for (const double s : r.signals) num(s);
  for (std::uint8_t k = 0; k < r.symbol_count && k < kMaxSignals; ++k) {
    if (k > 0) l.push_back(';');
    append_unsigned(l, r.symbols[k]);
  }
  l.push_back(',');
  uns(r.safe_stop ? 1 : 0);
  uns(r.safety_causes);
  vec(r.master_command_velocity_m_per_s);
  vec(r.slave_command_velocity_m_per_s);
  num(r.master_port_energy_j);
  num(r.network_energy_j);
  append_number(l, r.scaled_network_energy_j);
  l.push_back('\n');
  out_ << l;
  ++rows_;
}

std::vector<RecordingRow> read_recording(std::istream& in, const std::string& source) {
  std::string line;
  int line_no = 0;
  auto next = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  const std::string format_line = "# " + std::string(kRecordingFormat);
  if (!next() || line != format_line) {
    throw config::ConfigError(source, "", "the format line '" + format_line + "'",
                              line_no == 0 ? std::string("an empty file") : "'" + line + "'",
                              config::SourceLocation{1, 1});
  }
  const auto& columns = recording_columns();
  bool more = next();
  while (more && line.starts_with("# ")) more = next();  // header comments (RecordingWriter)
  if (!more) {
    throw config::ConfigError(source, "", "the header row", "the end of the file",
                              config::SourceLocation{2, 1});
  }
  // Older recordings stop before the optional trailing columns, or before the scaled network
  // energy; every row then has as many fields as its header.
  std::size_t expected_fields = columns.size();
  {
    const auto header = split(line);
    if (header.size() == columns.size() - kOptionalRecordingColumns ||
        header.size() == columns.size() - kScaledEnergyColumns) {
      expected_fields = header.size();
    }
    for (std::size_t i = 0; i < std::max(header.size(), expected_fields); ++i) {
      const std::string want = i < expected_fields ? columns[i] : std::string("no more columns");
      const std::string got = i < header.size() ? std::string(header[i].text) : "no column";
      if (want != got) {
        throw config::ConfigError(
            source, "header", "column " + std::to_string(i + 1) + " '" + want + "'",
            "'" + got + "'",
            config::SourceLocation{line_no, i < header.size() ? header[i].column : 1});
      }
    }
  }
  std::vector<RecordingRow> rows;
  while (next()) {
    if (line.empty()) continue;
    auto fields = split(line);
    if (fields.size() != expected_fields) {
      throw config::ConfigError(source, "", std::to_string(expected_fields) + " fields",
                                std::to_string(fields.size()), config::SourceLocation{line_no, 1});
    }
    const RowParser p(source, line_no, std::move(fields));
    RecordingRow r;
    std::size_t i = 0;
    r.time_s = p.number(i++);
    r.cycle = p.unsigned_value(i++, UINT64_MAX);
    r.ground_truth = p.task(i++);
    r.assistance = p.assistance(i++);
    r.blend_weight = p.number(i++);
    r.raw_label = p.task(i++);
    r.corrected_label = p.task(i++);
    r.label_status = p.label_status(i++);
    r.disagreement = p.flag(i++);
    r.grasp = p.flag(i++);
    for (RecordedVec3* v :
         {&r.human_force_n, &r.environment_force_n, &r.interactive_force_n,
          &r.interactive_acceleration_m_per_s2, &r.master_position_m, &r.master_velocity_m_per_s,
          &r.slave_position_m, &r.slave_velocity_m_per_s}) {
      *v = p.vec3(i);
      i += 3;
    }
    r.signal_count = static_cast<std::uint8_t>(p.unsigned_value(i++, kMaxSignals));
    for (std::size_t s = 0; s < kMaxSignals; ++s) r.signals[s] = p.number(i++);
    r.symbol_count = p.symbols(i++, r.symbols);
    r.safe_stop = p.flag(i++);
    r.safety_causes = static_cast<std::uint32_t>(p.unsigned_value(i++, UINT32_MAX));
    if (expected_fields > columns.size() - kOptionalRecordingColumns) {
      r.master_command_velocity_m_per_s = p.vec3(i);
      i += 3;
      r.slave_command_velocity_m_per_s = p.vec3(i);
      i += 3;
      r.master_port_energy_j = p.number(i++);
      r.network_energy_j = p.number(i++);
    }
    if (expected_fields == columns.size()) r.scaled_network_energy_j = p.number(i++);
    rows.push_back(r);
  }
  return rows;
}

void write_recording(const std::filesystem::path& file, std::span<const RecordingRow> rows,
                     std::span<const std::string> header_lines) {
  const std::filesystem::path tmp = file.string() + ".part";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    RecordingWriter writer(out, header_lines);
    for (const auto& r : rows) writer.write(r);
    out.flush();
    if (!out) throw std::runtime_error("write failed on " + tmp.string());
  }
  std::filesystem::rename(tmp, file);
}

std::vector<RecordingRow> read_recording(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) {
    throw config::ConfigError(file.string(), "", "a readable recording file",
                              "a file that cannot be opened");
  }
  return read_recording(in, file.string());
}

std::vector<std::string> read_recording_header_lines(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) {
    throw config::ConfigError(file.string(), "", "a readable recording file",
                              "a file that cannot be opened");
  }
  std::vector<std::string> lines;
  std::string line;
  std::getline(in, line);  // the format line
  while (std::getline(in, line) && line.starts_with("# ")) lines.push_back(line.substr(2));
  return lines;
}

}  // namespace teleassist::ipc
