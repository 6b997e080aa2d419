// The `ipc` section [DESIGN §6]: event stream, DDS, labels, classifier process.

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "section.hpp"
#include "teleassist/config/ipc.hpp"

namespace teleassist::config::detail {

namespace {

constexpr double kMaxRingCapacity = 16777216.0;  // 2^24 records

bool is_power_of_two(std::int64_t n) {
  return n > 0 && (n & (n - 1)) == 0;
}

void load_capacity(MapReader& m, std::string_view key, std::int64_t& out) {
  std::int64_t value = out;
  if (!m.get(key, value, Range::closed(2.0, kMaxRingCapacity))) return;
  if (!is_power_of_two(value)) {
    m.error(key, "a power of two in [2, 16777216] (ring indices are masked)",
            fmt::format("{}", value));
    return;
  }
  out = value;
}

void load_event_stream(MapReader& m, EventStreamParameters& e) {
  m.get_enum("transport", e.transport, kEventStreamTransportNames);
  std::string name = e.name;
  if (m.get("name", name)) {
    if (name.size() < 2 || name.size() > 255 || name[0] != '/' ||
        name.find('/', 1) != std::string::npos) {
      m.error("name", "a POSIX shm name: '/' followed by 1-254 characters without '/'",
              fmt::format("'{}'", name));
    } else {
      e.name = name;
    }
  }
  load_capacity(m, "event_capacity", e.event_capacity);
  load_capacity(m, "sample_capacity", e.sample_capacity);
  const bool access_given = m.has("access");
  m.get_enum("access", e.access, kShmAccessNames);
  m.get("group", e.group);
  if (e.access == ShmAccess::group && e.group.empty()) {
    m.error(access_given ? "access" : "group", "a group name in 'group' when access is group");
  } else if (e.access == ShmAccess::owner && !e.group.empty()) {
    m.error("group", "no group unless access is group (the segment is owner-only, mode 0600)",
            fmt::format("'{}'", e.group));
  }
}

void load_dds(MapReader& m, DdsParameters& d, const LoadContext& context) {
  m.get("domain_id", d.domain_id, Range::closed(0, 232));
  std::string profile;
  if (m.get("profile", profile)) {
    std::filesystem::path path(profile);
    if (path.is_relative()) path = context.directory / path;
    path = path.lexically_normal();
    std::error_code ec;
    if (profile.empty() || !std::filesystem::is_regular_file(path, ec)) {
      m.error("profile", "an existing Cyclone DDS XML file (relative to the config file)",
              fmt::format("'{}'", path.string()));
    } else {
      d.profile = path;
    }
  }
  m.get("status_rate_hz", d.status_rate_hz, Range::open_closed(0.0, 1000.0));
}

void load_classifier_process(MapReader& m, ClassifierProcessParameters& c) {
  m.get("priority", c.priority, Range::closed(1, 99));
  if (auto node = m.optional("cpu_affinity")) {
    auto cpus = node->as_ints(Length::between(0, 1024), Range::closed(0, 1023));
    if (cpus && check_unique(*node, *cpus, "CPU")) c.cpu_affinity = *cpus;
  }
}

}  // namespace

void load_ipc(MapReader& m, Configuration& c, const LoadContext& context) {
  IpcParameters& p = c.ipc;
  if (auto s = m.map("event_stream")) {
    load_event_stream(*s, p.event_stream);
    s->finish();
  }
  if (auto s = m.map("dds")) {
    load_dds(*s, p.dds, context);
    s->finish();
  }
  if (auto s = m.map("labels")) {
    s->get("timeout_s", p.labels.timeout_s, Range::open_closed(0.0, 60.0));
    const bool period_given =
        s->get("republish_period_s", p.labels.republish_period_s, Range::open_closed(0.0, 60.0));
    if (!(p.labels.republish_period_s < p.labels.timeout_s)) {
      // A label republished no more often than it lapses would drop the assistance between two
      // republishes of a live classifier.
      s->error(period_given ? "republish_period_s" : "timeout_s",
               fmt::format("republish_period_s ({} s) below timeout_s ({} s), so a live "
                           "classifier's label never lapses",
                           p.labels.republish_period_s, p.labels.timeout_s));
    }
    s->finish();
  }
  if (auto s = m.map("classifier")) {
    load_classifier_process(*s, p.classifier);
    s->finish();
  }
}

void write_ipc(const Configuration& c, YamlWriter& w) {
  const IpcParameters& p = c.ipc;
  w.begin("event_stream", "RT -> classifier");
  w.value("transport", std::string(to_string(p.event_stream.transport)),
          "shm (same host) | dds (remote classifier)");
  w.value("name", detail::quoted(p.event_stream.name), "POSIX shm name");
  w.value("event_capacity", fmt::format("{}", p.event_stream.event_capacity),
          "records, power of two in [2, 2^24]");
  w.value("sample_capacity", fmt::format("{}", p.event_stream.sample_capacity),
          "records, power of two in [2, 2^24]");
  w.value("access", std::string(to_string(p.event_stream.access)), "owner (0600) | group (0660)");
  if (!p.event_stream.group.empty()) w.value("group", detail::quoted(p.event_stream.group));
  w.end();
  w.begin("dds");
  w.value("domain_id", fmt::format("{}", p.dds.domain_id), "[0, 232]");
  if (p.dds.profile.empty()) {
    w.comment("profile: none configured (the shipped loopback profile)");
  } else {
    w.value("profile", detail::quoted(p.dds.profile.string()), "Cyclone DDS XML");
  }
  w.value("status_rate_hz", number(p.dds.status_rate_hz), "Hz, (0, 1000]");
  w.end();
  w.begin("labels");
  w.value("timeout_s", number(p.labels.timeout_s), "s, (0, 60]");
  w.value("republish_period_s", number(p.labels.republish_period_s), "s, (0, timeout_s)");
  w.end();
  w.begin("classifier", "teleassist-classifier process");
  w.value("priority", fmt::format("{}", p.classifier.priority), "SCHED_FIFO, [1, 99]");
  w.value("cpu_affinity",
          flow(p.classifier.cpu_affinity, [](int cpu) { return fmt::format("{}", cpu); }),
          "CPUs; [] = no pinning");
  w.end();
}

}  // namespace teleassist::config::detail
