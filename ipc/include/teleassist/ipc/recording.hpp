#pragma once
// Recordings [DESIGN §8]: one CSV row per 1 kHz control cycle with the ground truth (the
// operator's "joystick" signal), the active assistance, the raw and corrected label, DC, forces,
// positions, velocities, the feature signals and the symbols of that cycle. Written by the
// teleassist-rt recorder thread (from the telemetry ring) and by the lock-step simulation; read
// by `teleassist train` and `teleassist eval` (docs/recording.md has the column reference).
//
// The format is `teleassist-recording/1`: a first comment line `# teleassist-recording/1`, then
// a header row with exactly the columns of kRecordingColumns, then one row per cycle. Numbers
// are printed with 17 significant digits so they read back to the same double.
//
// Non-RT code only (strings, streams, exceptions).

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/config/control.hpp"
#include "teleassist/ipc/messages.hpp"

namespace teleassist::ipc {

inline constexpr std::string_view kRecordingFormat = "teleassist-recording/1";

enum class RecordedLabelStatus : std::uint8_t { fresh, stale, invalid };

using RecordedVec3 = std::array<double, 3>;

struct RecordingRow {
  double time_s = 0.0;  // since the start of the run (trial)
  std::uint64_t cycle = 0;
  std::uint8_t ground_truth = kNoLabel;  // TaskId of the operator's phase; kNoLabel = unknown
  config::AssistanceLaw assistance = config::AssistanceLaw::none;  // active law (blend target)
  double blend_weight = 1.0;
  std::uint8_t raw_label = kNoLabel;        // TaskId T(1) as used by the cycle
  std::uint8_t corrected_label = kNoLabel;  // TaskId after the correction state machine
  RecordedLabelStatus label_status = RecordedLabelStatus::stale;
  bool disagreement = false;                         // DC (AGR eq. 2)
  bool grasp = false;                                // gripper closed and object held
  RecordedVec3 human_force_n{};                      // f_h, base frame
  RecordedVec3 environment_force_n{};                // f_e, base frame
  RecordedVec3 interactive_force_n{};                // f_i (AGR eq. 1)
  RecordedVec3 interactive_acceleration_m_per_s2{};  // CA criterion, low-passed
  RecordedVec3 master_position_m{};
  RecordedVec3 master_velocity_m_per_s{};
  RecordedVec3 slave_position_m{};
  RecordedVec3 slave_velocity_m_per_s{};
  std::uint8_t signal_count = 0;              // D
  std::array<double, kMaxSignals> signals{};  // the D feature signals (THMS §IV-A), first D valid
  std::uint8_t symbol_count = 0;              // feature events of this cycle
  std::array<std::uint32_t, kMaxSignals> symbols{};
  bool safe_stop = false;           // supervisor not running
  std::uint32_t safety_causes = 0;  // SafetyCauseMask bits present this cycle
  // Optional trailing columns (absent in older recordings: read as 0).
  RecordedVec3 master_command_velocity_m_per_s{};  // desired velocities sent to IK
  RecordedVec3 slave_command_velocity_m_per_s{};
  double master_port_energy_j = 0.0;  // passivity observer: ΔT Σ f_h·ẋ_m
  double network_energy_j = 0.0;      // ΔT Σ (f_h·ẋ_m − f_e·ẋ_s)
  // Added after them: the scale-aware network energy, ΔT Σ (f_h·ẋ_m − Σ_i f_e,i ẋ_s,i/(κ_f κ_v)_i)
  double scaled_network_energy_j = 0.0;
  friend bool operator==(const RecordingRow&, const RecordingRow&) = default;
};

// The header row, in order. The last kOptionalRecordingColumns came later, in two steps: the
// commanded velocities and the passivity observer (8), then the scaled network energy
// (kScaledEnergyColumns, the very last). A recording whose header stops before either step
// still reads; what it lacks reads as 0.
[[nodiscard]] const std::vector<std::string>& recording_columns();
inline constexpr std::size_t kOptionalRecordingColumns = 9;
inline constexpr std::size_t kScaledEnergyColumns = 1;

// "idle" … "carrying", or "unknown" for kNoLabel / out of range.
[[nodiscard]] std::string_view task_name(std::uint8_t task_id) noexcept;
// The TaskId of a name, kNoLabel for "unknown", nullopt for anything else.
[[nodiscard]] std::optional<std::uint8_t> task_id_from_name(std::string_view name) noexcept;

// Writes the format line and the header at construction, then one line per row. The stream is
// the caller's (a file opened by the recorder, a std::ostringstream in tests).
class RecordingWriter {
 public:
  // `header_lines` are written as "# <line>" comments between the format line and the header
  // row (the trial's operator, for instance); readers skip them.
  explicit RecordingWriter(std::ostream& out, std::span<const std::string> header_lines = {});
  void write(const RecordingRow& row);
  [[nodiscard]] std::uint64_t rows_written() const noexcept { return rows_; }

 private:
  std::ostream& out_;
  std::string line_;
  std::uint64_t rows_ = 0;
};

// Writes a whole recording to `file` (to `file.part`, renamed into place when complete, so a
// failed run never leaves a half-written recording). Throws std::runtime_error naming the file.
void write_recording(const std::filesystem::path& file, std::span<const RecordingRow> rows,
                     std::span<const std::string> header_lines = {});
// The "# " comment lines between the format line and the header row, without the "# ".
[[nodiscard]] std::vector<std::string> read_recording_header_lines(
    const std::filesystem::path& file);

// Reads a whole recording. Throws config::ConfigError naming `source` (the file name), the
// line and column, the column name and what was expected, e.g.
//   run.csv:12:40: f_h_z_n: expected a finite number, got 'abc'
// A missing format line, a header that differs from recording_columns(), a row with the wrong
// number of fields or a value out of range is an error; nothing is silently skipped.
[[nodiscard]] std::vector<RecordingRow> read_recording(std::istream& in, const std::string& source);
[[nodiscard]] std::vector<RecordingRow> read_recording(const std::filesystem::path& file);

}  // namespace teleassist::ipc
