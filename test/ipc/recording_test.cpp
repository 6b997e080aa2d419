// Recording CSV (DESIGN §8): bit-exact round trip and one test per reader error path.

#include "teleassist/ipc/recording.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "teleassist/config/error.hpp"

namespace teleassist::ipc {
namespace {

RecordingRow sample_row() {
  RecordingRow r;
  r.time_s = 1.234567890123;
  r.cycle = 1234;
  r.ground_truth = static_cast<std::uint8_t>(TaskId::carrying);
  r.assistance = config::AssistanceLaw::transportation;
  r.blend_weight = 0.5;
  r.raw_label = static_cast<std::uint8_t>(TaskId::transportation);
  r.corrected_label = static_cast<std::uint8_t>(TaskId::carrying);
  r.label_status = RecordedLabelStatus::fresh;
  r.disagreement = true;
  r.grasp = true;
  r.human_force_n = {1.0 / 3.0, -2.5, 19.9};
  r.environment_force_n = {0.0, 0.0, -29.43};
  r.interactive_force_n = {0.0, 0.0, 17.91};
  r.interactive_acceleration_m_per_s2 = {0.1, -0.2, 0.3};
  r.master_position_m = {0.4, 0.0, 0.5};
  r.master_velocity_m_per_s = {1e-9, 0.0, -0.02};
  r.slave_position_m = {0.41, 0.01, 0.49};
  r.slave_velocity_m_per_s = {0.0, 0.0, 0.0};
  r.signal_count = 4;
  r.signals = {20.0, 29.43, 0.05, 0.02};
  r.symbol_count = 2;
  r.symbols = {17, 200, 0, 0};
  r.safe_stop = false;
  r.safety_causes = 0;
  r.master_command_velocity_m_per_s = {0.0, 0.01, -0.03};
  r.slave_command_velocity_m_per_s = {0.0, 0.015, -0.045};
  r.master_port_energy_j = 3.25;
  r.network_energy_j = -0.125;
  r.scaled_network_energy_j = 0.0625;
  return r;
}

std::string write_rows(const std::vector<RecordingRow>& rows) {
  std::ostringstream out;
  RecordingWriter w(out);
  for (const auto& r : rows) w.write(r);
  EXPECT_EQ(w.rows_written(), rows.size());
  return out.str();
}

std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    (void)read_recording(in, "run.csv");
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

// The text of a valid one-row file with field `index` replaced by `value`.
std::string with_field(std::size_t index, const std::string& value) {
  std::string text = write_rows({sample_row()});
  const std::size_t row_start = text.find('\n', text.find('\n') + 1) + 1;
  std::size_t start = row_start;
  for (std::size_t i = 0; i < index; ++i) start = text.find(',', start) + 1;
  const std::size_t end = text.find_first_of(",\n", start);
  return text.replace(start, end - start, value);
}

std::size_t column_index(const std::string& name) {
  const auto& c = recording_columns();
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c[i] == name) return i;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

TEST(Recording, RoundTripIsBitExact) {
  RecordingRow second = sample_row();
  second.cycle = 1235;
  second.ground_truth = kNoLabel;
  second.raw_label = kNoLabel;
  second.label_status = RecordedLabelStatus::invalid;
  second.symbol_count = 0;
  second.symbols = {};
  second.safe_stop = true;
  second.safety_causes = 0x81;
  const std::string text = write_rows({sample_row(), second});
  std::istringstream in(text);
  const auto rows = read_recording(in, "run.csv");
  ASSERT_EQ(rows.size(), 2U);
  EXPECT_EQ(rows[0], sample_row());
  EXPECT_EQ(rows[1], second);
  EXPECT_EQ(text.substr(0, text.find('\n')), "# teleassist-recording/1");
}

// Cuts the last `n` comma-separated fields off every line after the format line.
std::string without_trailing_fields(const std::string& text, std::size_t n) {
  std::istringstream in(text);
  std::string out;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.starts_with("#")) {
      for (std::size_t k = 0; k < n; ++k) line.erase(line.rfind(','));
    }
    out += line + '\n';
  }
  return out;
}

TEST(Recording, AnOlderRecordingWithoutTheOptionalColumnsStillReads) {
  // Before the commanded velocities and the passivity observer were recorded.
  const std::string old =
      without_trailing_fields(write_rows({sample_row()}), kOptionalRecordingColumns);
  std::istringstream in(old);
  const auto rows = read_recording(in, "old.csv");
  ASSERT_EQ(rows.size(), 1U);
  RecordingRow expected = sample_row();
  expected.master_command_velocity_m_per_s = {};
  expected.slave_command_velocity_m_per_s = {};
  expected.master_port_energy_j = 0.0;
  expected.network_energy_j = 0.0;
  expected.scaled_network_energy_j = 0.0;
  EXPECT_EQ(rows[0], expected);
  // Recorded before the scaled network energy (the last column): everything else reads.
  std::istringstream before_scaled(
      without_trailing_fields(write_rows({sample_row()}), kScaledEnergyColumns));
  const auto unscaled = read_recording(before_scaled, "unscaled.csv");
  ASSERT_EQ(unscaled.size(), 1U);
  expected = sample_row();
  expected.scaled_network_energy_j = 0.0;
  EXPECT_EQ(unscaled[0], expected);
  EXPECT_EQ(recording_columns().back(), "e_scaled_network_j");
  // Only a part of the optional columns is a wrong header, naming the first missing column.
  const std::string e = error_of(without_trailing_fields(write_rows({sample_row()}), 4));
  EXPECT_NE(e.find("'v_s_cmd_z_m_per_s', got 'no column'"), std::string::npos) << e;
  // An old header with a new row: the row has the wrong field count.
  std::string mixed = without_trailing_fields(write_rows({}), kOptionalRecordingColumns) +
                      write_rows({sample_row()}).substr(write_rows({}).size());
  EXPECT_NE(error_of(mixed).find(
                "expected " +
                std::to_string(recording_columns().size() - kOptionalRecordingColumns) + " fields"),
            std::string::npos);
}

TEST(Recording, TaskNames) {
  EXPECT_EQ(task_name(0), "idle");
  EXPECT_EQ(task_name(3), "carrying");
  EXPECT_EQ(task_name(kNoLabel), "unknown");
  EXPECT_EQ(task_id_from_name("positioning"), std::uint8_t{2});
  EXPECT_EQ(task_id_from_name("unknown"), kNoLabel);
  EXPECT_FALSE(task_id_from_name("walking").has_value());
}

TEST(Recording, MissingFormatLineIsRefused) {
  EXPECT_EQ(error_of(""),
            "run.csv:1:1: expected the format line '# teleassist-recording/1', got "
            "an empty file");
  EXPECT_NE(error_of("time_s,cycle\n").find("got 'time_s,cycle'"), std::string::npos);
}

TEST(Recording, WrongHeaderNamesTheColumn) {
  std::string text = write_rows({});
  text.replace(text.find("f_h_z_n"), 7, "f_h_q_n");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("run.csv:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("header: expected column"), std::string::npos) << e;
  EXPECT_NE(e.find("'f_h_z_n', got 'f_h_q_n'"), std::string::npos) << e;
  EXPECT_NE(error_of("# teleassist-recording/1\n").find("expected the header row"),
            std::string::npos);
}

TEST(Recording, WrongFieldCountIsRefused) {
  const std::string text = write_rows({}) + "1,2,3\n";
  EXPECT_EQ(error_of(text), "run.csv:3:1: expected " + std::to_string(recording_columns().size()) +
                                " fields, got 3");
}

TEST(Recording, EachBadFieldNamesItsColumn) {
  struct Case {
    std::string column;
    std::string value;
    std::string expected;
  };
  const Case cases[] = {
      {"time_s", "abc", "expected a finite number, got 'abc'"},
      {"f_h_z_n", "nan", "expected a finite number, got 'nan'"},
      {"cycle", "-1", "expected an integer in [0, "},
      {"ground_truth", "walking",
       "expected idle, transportation, positioning, carrying or unknown"},
      {"assistance", "any",
       "expected none, transportation, positioning, carrying or static_friction"},
      {"label_status", "old", "expected fresh, stale or invalid"},
      {"dc", "2", "expected 0 or 1, got '2'"},
      {"signal_count", "5", "expected an integer in [0, 4], got '5'"},
      {"symbols", "1;2;3;4;5", "expected at most 4 non-negative integer symbols"},
      {"symbols", "1;", "no trailing ';'"},
      {"symbols", "x", "non-negative integer symbols"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(with_field(column_index(c.column), c.value));
    EXPECT_NE(e.find("run.csv:3:"), std::string::npos) << e;
    EXPECT_NE(e.find(c.column + ": "), std::string::npos) << e;
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.column << ": " << e;
  }
}

TEST(Recording, WriteRecordingWritesTheWholeFileOrNamesIt) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("teleassist_recording_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::vector<RecordingRow> rows = {sample_row(), sample_row()};
  write_recording(dir / "trial.csv", rows);
  EXPECT_EQ(read_recording(dir / "trial.csv"), rows);
  EXPECT_FALSE(std::filesystem::exists(dir / "trial.csv.part"));
  try {
    write_recording(dir / "missing" / "trial.csv", rows);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing/trial.csv.part"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

// Numbers are written as printf's "%.17g" (the recording format since its first version; the
// committed training references depend on it byte for byte), now by std::to_chars.
TEST(Recording, NumbersAreWrittenAsPrintfsSeventeenSignificantDigits) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("teleassist_recording_digits_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::vector<double> values = {
      0.0,    -0.0,   0.1,    1.0 / 3.0, 1e-5,   123456789012345678.0,
      1e21,   1e-300, 5e-324, -29.43,    0.001,  1.7976931348623157e308,
      2.5e-7, 100.0,  1e16,   1e17,      0.3e-4, -1.234567890123e-10};
  std::vector<RecordingRow> rows;
  for (double v : values) {
    RecordingRow r = sample_row();
    r.time_s = v;
    rows.push_back(r);
  }
  write_recording(dir / "digits.csv", rows);
  std::ifstream in(dir / "digits.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));  // format line
  while (std::getline(in, line) && line.rfind('#', 0) == 0) {
  }
  ASSERT_EQ(line.substr(0, line.find(',')), recording_columns().front());  // the header row
  for (double v : values) {
    ASSERT_TRUE(std::getline(in, line));
    char expected[32];
    std::snprintf(expected, sizeof expected, "%.17g", v);
    EXPECT_EQ(line.substr(0, line.find(',')), expected) << v;
  }
  std::filesystem::remove_all(dir);
}

// Header comment lines (the trial's operator) sit between the format line and the header row;
// the reader skips them and read_recording_header_lines returns them.
TEST(Recording, HeaderLinesAreWrittenSkippedAndReadBack) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("teleassist_recording_header_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::vector<RecordingRow> rows = {sample_row()};
  const std::vector<std::string> header = {"operator population-3 stiffness_n_per_m=412.5",
                                           "second line"};
  write_recording(dir / "trial.csv", rows, header);
  EXPECT_EQ(read_recording(dir / "trial.csv"), rows);
  EXPECT_EQ(read_recording_header_lines(dir / "trial.csv"), header);
  write_recording(dir / "plain.csv", rows);
  EXPECT_TRUE(read_recording_header_lines(dir / "plain.csv").empty());
  std::filesystem::remove_all(dir);
}

TEST(Recording, MissingFileIsNamed) {
  try {
    (void)read_recording(std::filesystem::path("/nonexistent/run.csv"));
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/run.csv"), std::string::npos);
  }
}

}  // namespace
}  // namespace teleassist::ipc
