// The `can` section [DESIGN §5]: CAN buses and the JR3 sensors and CiA 402 drives on them.
#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "section.hpp"

namespace teleassist::config::detail {

namespace {

constexpr std::string_view kUriExpectation = "socketcan:IFACE, shm:NAME or mem:NAME";

// What is wrong with a bus URI, or empty when it is fine.
std::string check_uri(std::string_view uri) {
  const auto colon = uri.find(':');
  if (colon == std::string_view::npos) return "no scheme";
  const std::string_view scheme = uri.substr(0, colon);
  const std::string_view name = uri.substr(colon + 1);
  if (scheme != "socketcan" && scheme != "shm" && scheme != "mem") {
    return fmt::format("the unknown scheme '{}'", scheme);
  }
  if (name.empty()) return "an empty name";
  if (name.find('/') != std::string_view::npos) return "a '/' in the name";
  if (scheme == "socketcan" && name.size() > 15) return "an interface name longer than 15";
  return {};
}

// Sequence elements as maps (non-maps are reported and skipped).
std::vector<MapReader> element_maps(MapReader& m, std::string_view key) {
  std::vector<MapReader> out;
  auto node = m.optional(key);
  if (!node) return out;
  auto elements = node->elements();
  if (!elements) return out;
  for (const auto& e : *elements) {
    if (auto map = e.as_map()) out.push_back(std::move(*map));
  }
  return out;
}

const CanBusParameters* find_bus(const CanParameters& can, const std::string& name) {
  for (const auto& b : can.buses) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

std::string bus_names(const CanParameters& can) {
  std::string out;
  for (const auto& b : can.buses) out += (out.empty() ? "" : ", ") + b.name;
  return out.empty() ? "(no buses defined)" : out;
}

void load_bus_reference(MapReader& m, const CanParameters& can, std::string& bus) {
  if (!m.require("bus", bus)) return;
  if (find_bus(can, bus) == nullptr) {
    m.error("bus", fmt::format("the name of a bus in can.buses ({})", bus_names(can)),
            fmt::format("'{}'", bus));
  }
}

constexpr Range kNodeId = Range::closed(1, 127);
constexpr Range kStaleCycles = Range::closed(1, 1000);

}  // namespace

void load_can(MapReader& m, Configuration& c, const LoadContext&) {
  CanParameters& can = c.can;
  std::vector<MapReader> bus_maps = element_maps(m, "buses");
  for (auto& b : bus_maps) {
    CanBusParameters bus;
    if (b.require("name", bus.name) && bus.name.empty()) b.error("name", "a non-empty name");
    if (b.require("uri", bus.uri)) {
      if (const std::string problem = check_uri(bus.uri); !problem.empty()) {
        b.error("uri", fmt::format("a bus URI {}", kUriExpectation),
                fmt::format("'{}' with {}", bus.uri, problem));
      }
    }
    b.get("bitrate_bps", bus.bitrate_bps, Range::closed(10'000, 1'000'000));
    if (b.get("data_bitrate_bps", bus.data_bitrate_bps, Range::closed(0, 8'000'000)) &&
        bus.data_bitrate_bps != 0 && bus.data_bitrate_bps < bus.bitrate_bps) {
      b.error("data_bitrate_bps",
              fmt::format("0 (classic CAN) or a CAN FD data bit rate >= bitrate_bps ({})",
                          bus.bitrate_bps));
    }
    b.get("rx_queue_frames", bus.rx_queue_frames, Range::closed(8, 65536));
    b.get("tx_queue_frames", bus.tx_queue_frames, Range::closed(1, 4096));
    b.get("socket_rcvbuf_bytes", bus.socket_rcvbuf_bytes, Range::closed(0, 64 << 20));
    for (const auto& other : can.buses) {
      if (other.name == bus.name) {
        b.error("name", "each bus name at most once", fmt::format("'{}' again", bus.name));
      } else if (other.uri == bus.uri) {
        b.error("uri", fmt::format("a URI no other bus uses (bus '{}' has it)", other.name),
                fmt::format("'{}'", bus.uri));
      }
    }
    can.buses.push_back(std::move(bus));
  }

  std::vector<MapReader> drive_maps = element_maps(m, "drives");
  for (auto& d : drive_maps) {
    DriveParameters drive;
    d.require_enum("device", drive.device, kDeviceRoleNames);
    d.require("joint", drive.joint, Range::closed(0, 9));
    load_bus_reference(d, can, drive.bus);
    const bool node_ok = d.require("node_id", drive.node_id, kNodeId);
    d.get("counts_per_unit", drive.counts_per_unit, kPositive);
    // 0x1017 producer heartbeat time is a uint16 in ms.
    d.get("heartbeat_period_s", drive.heartbeat_period_s, Range::closed(0.001, 65.535));
    if (d.get("heartbeat_timeout_s", drive.heartbeat_timeout_s, Range::open_closed(0.0, 600.0)) &&
        !(drive.heartbeat_timeout_s > drive.heartbeat_period_s)) {
      d.error("heartbeat_timeout_s",
              fmt::format("a timeout > heartbeat_period_s ({} s)", drive.heartbeat_period_s));
    }
    d.get("sdo_timeout_s", drive.sdo_timeout_s, Range::open_closed(0.0, 10.0));
    // CiA 301 sets no limit on pre-operational → operational; docs/cia402.md.
    d.get("nmt_start_timeout_s", drive.nmt_start_timeout_s, Range::open_closed(0.0, 60.0));
    d.get("stale_cycles", drive.stale_cycles, kStaleCycles);
    d.get("vendor_id", drive.vendor_id, Range::closed(0, 4294967295.0));
    d.get("product_code", drive.product_code, Range::closed(0, 4294967295.0));
    d.get("serial_number", drive.serial_number, Range::closed(0, 4294967295.0));
    for (const auto& other : can.drives) {
      if (node_ok && other.bus == drive.bus && other.node_id == drive.node_id) {
        d.error("node_id",
                fmt::format("a node ID unique on bus '{}' (another drive has it)", drive.bus),
                fmt::format("{}", drive.node_id));
      }
      if (other.device == drive.device && other.joint == drive.joint) {
        d.error("joint",
                fmt::format("one drive per joint of the {} device", to_string(drive.device)),
                fmt::format("joint {} again", drive.joint));
      }
    }
    can.drives.push_back(std::move(drive));
  }

  std::vector<MapReader> jr3_maps = element_maps(m, "jr3");
  for (auto& j : jr3_maps) {
    Jr3Parameters jr3;
    j.require_enum("device", jr3.device, kDeviceRoleNames);
    load_bus_reference(j, can, jr3.bus);
    const bool node_ok = j.require("node_id", jr3.node_id, kNodeId);
    // The firmware answers every SYNC while acquisition runs (docs/jr3.md): on a bus with drives
    // (and so a SYNC producer) the sensor must run synchronously, and without one it would
    // never send anything in sync mode.
    const bool bus_has_sync =
        std::any_of(can.drives.begin(), can.drives.end(),
                    [&](const DriveParameters& d) { return d.bus == jr3.bus; });
    jr3.acquisition = bus_has_sync ? Jr3Acquisition::sync : Jr3Acquisition::async;
    if (j.get_enum("acquisition", jr3.acquisition, kJr3AcquisitionNames) &&
        find_bus(can, jr3.bus) != nullptr) {
      if (bus_has_sync && jr3.acquisition == Jr3Acquisition::async) {
        j.error("acquisition",
                fmt::format("sync (bus '{}' has drives and so a SYNC producer; the firmware "
                            "answers every SYNC in async mode too, which doubles the JR3 traffic)",
                            jr3.bus),
                "async");
      } else if (!bus_has_sync && jr3.acquisition == Jr3Acquisition::sync) {
        j.error("acquisition",
                fmt::format("async (bus '{}' has no drive and so no SYNC producer)", jr3.bus),
                "sync");
      }
    }
    // The cutoff is sent in units of 0.01 Hz as a uint16.
    j.get("cutoff_hz", jr3.cutoff_hz, Range::open_closed(0.0, 655.35));
    // START_ASYNC period is a uint32 in µs; faster than 10 kHz the firmware cannot deliver.
    j.get("sample_period_s", jr3.sample_period_s, Range::closed(1.0e-4, 1.0));
    j.get("ack_timeout_s", jr3.ack_timeout_s, Range::open_closed(0.0, 10.0));
    j.get("settle_s", jr3.settle_s, Range::closed(0.0, 60.0));
    j.get("stale_cycles", jr3.stale_cycles, kStaleCycles);
    j.get("full_scale_forces_n", jr3.full_scale_forces_n, Length::exactly(3),
          Range::closed(1, 65535));
    // N·m; the firmware keeps 0.1 N·m in a uint16, so at most 6553 N·m.
    j.get("full_scale_moments_nm", jr3.full_scale_moments_nm, Length::exactly(3),
          Range::closed(1, 6553));
    if (node_ok) {
      // DESIGN §5: the JR3 IDs (opcode + node) overlap the CANopen function codes.
      for (const auto& drive : can.drives) {
        if (drive.bus == jr3.bus && drive.node_id == jr3.node_id) {
          j.error("node_id",
                  fmt::format("a node ID different from every drive on bus '{}' (JR3 frame IDs "
                              "overlap the CANopen function codes; the {} joint {} drive has it)",
                              jr3.bus, to_string(drive.device), drive.joint),
                  fmt::format("{}", jr3.node_id));
        }
      }
      for (const auto& other : can.jr3) {
        if (other.bus == jr3.bus && other.node_id == jr3.node_id) {
          j.error("node_id",
                  fmt::format("a node ID unique on bus '{}' (another JR3 has it)", jr3.bus),
                  fmt::format("{}", jr3.node_id));
        }
      }
    }
    can.jr3.push_back(std::move(jr3));
  }

  // The controller's heartbeat (CiA 301 §7.2.8.3.2.1: COB-ID 0x700 + node ID; the producer
  // time 0x1017 is a uint16 in ms). Its node ID must be free on every bus it is sent on.
  if (m.get("controller_node_id", can.controller_node_id, kNodeId)) {
    for (const auto& drive : can.drives) {
      if (drive.node_id == can.controller_node_id) {
        m.error("controller_node_id",
                fmt::format("a node ID no drive or JR3 uses (the {} joint {} drive on bus '{}' "
                            "has it)",
                            to_string(drive.device), drive.joint, drive.bus),
                fmt::format("{}", can.controller_node_id));
        break;
      }
    }
    for (const auto& jr3 : can.jr3) {
      if (jr3.node_id == can.controller_node_id) {
        m.error("controller_node_id",
                fmt::format("a node ID no drive or JR3 uses (the {} JR3 on bus '{}' has it)",
                            to_string(jr3.device), jr3.bus),
                fmt::format("{}", can.controller_node_id));
        break;
      }
    }
  }
  m.get("heartbeat_producer_ms", can.heartbeat_producer_ms, Range::closed(10, 1000));

  for (auto& map : bus_maps) map.finish();
  for (auto& map : drive_maps) map.finish();
  for (auto& map : jr3_maps) map.finish();
}

void write_can(const Configuration& c, YamlWriter& w) {
  const CanParameters& can = c.can;
  const auto integer = [](auto v) { return fmt::format("{}", v); };
  if (can.buses.empty()) {
    w.comment("buses: none configured");
  } else {
    w.begin("buses");
    for (const auto& b : can.buses) {
      w.item("name", quoted(b.name));
      w.value("uri", quoted(b.uri), kUriExpectation);
      w.value("bitrate_bps", integer(b.bitrate_bps), "bit/s, [10000, 1000000]");
      w.value("data_bitrate_bps", integer(b.data_bitrate_bps), "bit/s, 0 = classic CAN");
      w.value("rx_queue_frames", integer(b.rx_queue_frames), "[8, 65536]");
      w.value("tx_queue_frames", integer(b.tx_queue_frames), "[1, 4096]");
      w.value("socket_rcvbuf_bytes", integer(b.socket_rcvbuf_bytes), "0 = kernel default");
      w.end_item();
    }
    w.end();
  }
  if (!can.drives.empty()) {
    w.begin("drives", "CiA 402 over CANopen");
    for (const auto& d : can.drives) {
      w.item("device", std::string(to_string(d.device)), "master | slave");
      w.value("joint", integer(d.joint), "0-based, [0, 9]");
      w.value("bus", quoted(d.bus));
      w.value("node_id", integer(d.node_id), "[1, 127], unique per bus");
      w.value("counts_per_unit", number(d.counts_per_unit), "counts/rad or counts/m, > 0");
      w.value("heartbeat_period_s", number(d.heartbeat_period_s), "s, [0.001, 65.535]");
      w.value("heartbeat_timeout_s", number(d.heartbeat_timeout_s), "s, > heartbeat_period_s");
      w.value("sdo_timeout_s", number(d.sdo_timeout_s), "s, (0, 10]");
      w.value("nmt_start_timeout_s", number(d.nmt_start_timeout_s), "s, (0, 60]");
      w.value("stale_cycles", integer(d.stale_cycles), "[1, 1000]");
      const auto identity = [&](std::string_view key, std::int64_t v) {
        if (v >= 0) w.value(key, fmt::format("0x{:08X}", v), "0x1018, checked at start-up");
      };
      identity("vendor_id", d.vendor_id);
      identity("product_code", d.product_code);
      identity("serial_number", d.serial_number);
      w.end_item();
    }
    w.end();
  }
  if (!can.jr3.empty()) {
    w.begin("jr3", "JR3 Mbed CAN firmware");
    for (const auto& j : can.jr3) {
      w.item("device", std::string(to_string(j.device)), "master | slave");
      w.value("bus", quoted(j.bus));
      w.value("node_id", integer(j.node_id), "[1, 127], differs from the drives on the bus");
      w.value("acquisition", std::string(to_string(j.acquisition)),
              "sync on a bus with drives, async otherwise");
      w.value("cutoff_hz", number(j.cutoff_hz), "Hz, (0, 655.35]");
      w.value("sample_period_s", number(j.sample_period_s), "s, [0.0001, 1]");
      w.value("ack_timeout_s", number(j.ack_timeout_s), "s, (0, 10]");
      w.value("settle_s", number(j.settle_s), "s, [0, 60]");
      w.value("stale_cycles", integer(j.stale_cycles), "[1, 1000]");
      const auto full_scales = [&w](std::string_view key, const std::vector<int>& fs,
                                    std::string_view range) {
        if (fs.empty()) return;
        w.value(key, flow(fs, [](int v) { return fmt::format("{}", v); }), range);
      };
      full_scales("full_scale_forces_n", j.full_scale_forces_n, "N, 3 values in [1, 65535]");
      full_scales("full_scale_moments_nm", j.full_scale_moments_nm, "N·m, 3 values in [1, 6553]");
      w.end_item();
    }
    w.end();
  }
  w.value("controller_node_id", integer(can.controller_node_id),
          "[1, 127], the controller's heartbeat 0x700 + id");
  w.value("heartbeat_producer_ms", integer(can.heartbeat_producer_ms), "ms, [10, 1000]");
}

}  // namespace teleassist::config::detail
