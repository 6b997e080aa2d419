// TelemetryRecord → RecordingRow (telemetry_row.hpp).

#include "teleassist/rt_core/telemetry_row.hpp"

#include <algorithm>

namespace teleassist::rt_core {

ipc::RecordingRow to_recording_row(const TelemetryRecord& t, std::int64_t start_ns) noexcept {
  ipc::RecordingRow r;
  r.time_s = static_cast<double>(t.time_ns - start_ns) * 1e-9;
  r.cycle = t.cycle;
  r.ground_truth = t.ground_truth_task < ipc::kTaskCount ? t.ground_truth_task : ipc::kNoLabel;
  r.assistance = t.assistance;
  r.blend_weight = t.blend_weight;
  r.label_status = t.label_status == LabelStatus::fresh     ? ipc::RecordedLabelStatus::fresh
                   : t.label_status == LabelStatus::invalid ? ipc::RecordedLabelStatus::invalid
                                                            : ipc::RecordedLabelStatus::stale;
  // Without a grasp the task is idle by rule (DESIGN §3.1), label or not.
  const bool known = t.label_status == LabelStatus::fresh || !t.grasp;
  r.raw_label = known ? static_cast<std::uint8_t>(t.raw_task) : ipc::kNoLabel;
  r.corrected_label = known ? static_cast<std::uint8_t>(t.corrected_task) : ipc::kNoLabel;
  r.disagreement = t.disagreement;
  r.grasp = t.grasp;
  r.human_force_n = t.human_force_n;
  r.environment_force_n = t.environment_force_n;
  r.interactive_force_n = t.interactive_force_n;
  r.interactive_acceleration_m_per_s2 = t.interactive_acceleration_m_per_s2;
  r.master_position_m = t.master_position_m;
  r.master_velocity_m_per_s = t.master_velocity_m_per_s;
  r.slave_position_m = t.slave_position_m;
  r.slave_velocity_m_per_s = t.slave_velocity_m_per_s;
  r.master_command_velocity_m_per_s = t.master_command_velocity_m_per_s;
  r.slave_command_velocity_m_per_s = t.slave_command_velocity_m_per_s;
  r.master_port_energy_j = t.master_port_energy_j;
  r.network_energy_j = t.network_energy_j;
  r.scaled_network_energy_j = t.scaled_network_energy_j;
  const std::size_t d = t.signal_count < 0 ? 0 : static_cast<std::size_t>(t.signal_count);
  r.signal_count = static_cast<std::uint8_t>(d > ipc::kMaxSignals ? ipc::kMaxSignals : d);
  // The recorded signals: as many as both the record and the cycle carry.
  constexpr std::size_t kRecordedSignals = std::min(ipc::kMaxSignals, kMaxCycleSignals);
  for (std::size_t s = 0; s < kRecordedSignals; ++s) {
    r.signals[s] = s < r.signal_count ? t.signals[s] : 0.0;
  }
  const std::uint32_t n = t.symbol_count < ipc::kMaxSignals ? t.symbol_count : ipc::kMaxSignals;
  r.symbol_count = static_cast<std::uint8_t>(n);
  for (std::size_t e = 0; e < kRecordedSignals; ++e) {
    r.symbols[e] = e < n ? t.symbols[e] : 0;
  }
  r.safe_stop = t.safety_state != SafetyState::running;
  r.safety_causes = static_cast<std::uint32_t>(t.safety_causes);
  return r;
}

}  // namespace teleassist::rt_core
