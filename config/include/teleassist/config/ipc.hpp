#pragma once
// Inter-process communication [DESIGN §6]: the shared-memory event stream, DDS, label freshness
// and the classifier process's scheduling. Plain data, SI units; ranges are checked by the `ipc`
// section of the loader (section_ipc.cpp) and listed in docs/configuration.md.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "teleassist/config/enum_names.hpp"

namespace teleassist::config {

// Who may open the event stream segment: the owner only (mode 0600) or also a group (0660).
enum class ShmAccess { owner, group };
inline constexpr EnumName<ShmAccess> kShmAccessNames[] = {
    {ShmAccess::owner, "owner"},
    {ShmAccess::group, "group"},
};

// How the event stream reaches the classifier (DESIGN §6 "Remote classifier"): shared memory on
// the RT host, or DDS topics (rt/teleassist/feature_events, rt/teleassist/signal_samples) when
// the classifier runs on another host. Both processes must use the same (docs/ipc.md).
enum class EventStreamTransport { shm, dds };
inline constexpr EnumName<EventStreamTransport> kEventStreamTransportNames[] = {
    {EventStreamTransport::shm, "shm"},
    {EventStreamTransport::dds, "dds"},
};

struct EventStreamParameters {
  EventStreamTransport transport = EventStreamTransport::shm;
  std::string name = "/teleassist-events";  // POSIX shm name: '/' + 1–254 characters, no '/'
  // Ring capacities in records, powers of two in [2, 2^24]. 4096 events cover seconds of
  // symbols; 16384 samples are 16 s at 1 kHz, so a classifier stalled that long loses nothing.
  // With transport dds they size the RT process's in-process rings to the DDS forwarder.
  std::int64_t event_capacity = 4096;
  std::int64_t sample_capacity = 16384;
  ShmAccess access = ShmAccess::owner;
  std::string group;  // required (and only allowed) with access: group
  friend bool operator==(const EventStreamParameters&, const EventStreamParameters&) = default;
};

struct DdsParameters {
  int domain_id = 0;  // [0, 232]
  // Cyclone DDS XML profile; relative paths are resolved against the config file. Empty = the
  // shipped loopback profile (config/dds/cyclonedds-loopback.xml).
  std::filesystem::path profile;
  double status_rate_hz = 10.0;  // RtStatus publication rate; (0, 1000]
  friend bool operator==(const DdsParameters&, const DdsParameters&) = default;
};

struct LabelParameters {
  // A label older than this (the time of the record it answers, to now) is not used: assistance
  // falls back to none. (0, 60].
  double timeout_s = 0.5;
  // While no symbol arrives the classifier republishes the ranking in force this often (RT time
  // since the record the last label answered), so a label stays valid while the classifier lives
  // (THMS §IV-B2, AGR §2.4; docs/ipc.md "Label validity"). (0, timeout_s).
  double republish_period_s = 0.1;
  friend bool operator==(const LabelParameters&, const LabelParameters&) = default;
};

// teleassist-classifier runs below the RT loop (DESIGN §7).
struct ClassifierProcessParameters {
  int priority = 40;              // SCHED_FIFO priority, [1, 99]; keep it below the RT loop's
  std::vector<int> cpu_affinity;  // CPUs, each [0, 1023], unique; empty = no pinning
  friend bool operator==(const ClassifierProcessParameters&,
                         const ClassifierProcessParameters&) = default;
};

struct IpcParameters {
  EventStreamParameters event_stream;
  DdsParameters dds;
  LabelParameters labels;
  ClassifierProcessParameters classifier;
  friend bool operator==(const IpcParameters&, const IpcParameters&) = default;
};

[[nodiscard]] constexpr std::string_view to_string(ShmAccess v) noexcept {
  return enum_name<ShmAccess>(kShmAccessNames, v);
}
[[nodiscard]] constexpr std::string_view to_string(EventStreamTransport v) noexcept {
  return enum_name<EventStreamTransport>(kEventStreamTransportNames, v);
}

}  // namespace teleassist::config
