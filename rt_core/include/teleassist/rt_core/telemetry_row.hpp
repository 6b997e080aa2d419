#pragma once
// The recording row (ipc/recording.hpp, DESIGN §8) of one telemetry record: what the
// teleassist-rt recorder thread and the lock-step simulation write, so both produce the same CSV.

#include <cstdint>

#include "teleassist/ipc/recording.hpp"
#include "teleassist/rt_core/cycle_io.hpp"

namespace teleassist::rt_core {

// `start_ns`: the time of the run's first record (time_s = (time_ns − start_ns) / 1e9).
// Labels are reported as used by the cycle: raw/corrected are "unknown" while the label is not
// fresh and no grasp makes the task idle (TelemetryRecord keeps idle there; the row says so).
[[nodiscard]] ipc::RecordingRow to_recording_row(const TelemetryRecord& t,
                                                 std::int64_t start_ns) noexcept;

}  // namespace teleassist::rt_core
