// `teleassist can decode`: a candump capture decoded per protocol with the node map of a
// configuration (or of --jr3 options), one line per frame (docs/cli.md).
#include <fmt/format.h>

#include <array>
#include <charconv>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "commands.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/drivers/can_port_factory.hpp"
#include "teleassist/drivers/candump.hpp"
#include "teleassist/drivers/canopen_decode.hpp"
#include "teleassist/drivers/jr3_decode.hpp"
#include "teleassist/drivers/jr3_protocol.hpp"

namespace teleassist::app {
namespace {

struct DecodeArgs {
  std::string config;
  std::vector<std::string> jr3;  // BUS:NODE
  std::string log;
};

struct Jr3Node {
  std::string bus;
  int node = 0;
};

// "BUS:NODE", NODE 1–127. Throws std::invalid_argument naming the option and the text.
Jr3Node parse_jr3_option(const std::string& text) {
  const auto fail = [&](std::string_view why) {
    return std::invalid_argument(
        fmt::format("--jr3: expected BUS:NODE with a node ID 1–127, got '{}' ({})", text, why));
  };
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) throw fail("no ':'");
  Jr3Node n;
  n.bus = text.substr(0, colon);
  if (n.bus.empty()) throw fail("empty bus name");
  const std::string_view id = std::string_view(text).substr(colon + 1);
  if (id.empty()) throw fail("empty node ID");
  const auto* end = id.data() + id.size();
  const auto r = std::from_chars(id.data(), end, n.node);
  if (r.ec != std::errc{} || r.ptr != end) throw fail("the node ID is not a whole number");
  if (n.node < 1 || n.node > drivers::kJr3MaxNodeId) throw fail("node ID out of range");
  return n;
}

// What the decoder knows about one bus of the capture.
struct BusMap {
  bool configured = false;  // a bus of --config (nodes not listed are unknown)
  std::array<bool, 128> jr3{};
  std::array<bool, 128> drive{};
  int controller_node = 0;  // teleassist-rt's own heartbeat on buses with drives (docs/can.md)
  drivers::CanopenDecodeContext canopen;
  drivers::Jr3DecodeContext jr3_context;
};

std::string describe_error_frame(const drivers::CanFrame& f) {
  using namespace drivers;  // NOLINT(google-build-using-namespace): the kCanErr* constants
  constexpr std::array<std::pair<std::uint32_t, std::string_view>, 10> kClasses{{
      {kCanErrTxTimeout, "TX timeout"},
      {kCanErrLostArb, "lost arbitration"},
      {kCanErrCrtl, "controller problem"},
      {kCanErrProt, "protocol violation"},
      {kCanErrTrx, "transceiver"},
      {kCanErrAck, "no ACK"},
      {kCanErrBusOff, "bus-off"},
      {kCanErrBusError, "bus error"},
      {kCanErrRestarted, "restarted"},
      {kCanErrCnt, "error counters"},
  }};
  std::string out = "CAN error frame:";
  const std::uint32_t classes = f.id & kCanErrMask;
  bool any = false;
  for (const auto& [bit, name] : kClasses) {
    if ((classes & bit) != 0) {
      out += fmt::format("{} {}", any ? "," : "", name);
      any = true;
    }
  }
  if (!any) out += fmt::format(" classes 0x{:08X}", classes);
  if ((classes & kCanErrCrtl) != 0 && f.length > 1) {
    const std::uint8_t c = f.data[1];
    if ((c & (kCanErrCrtlRxPassive | kCanErrCrtlTxPassive)) != 0)
      out += " (error passive)";
    else if ((c & (kCanErrCrtlRxWarning | kCanErrCrtlTxWarning)) != 0)
      out += " (error warning)";
    else if ((c & kCanErrCrtlActive) != 0)
      out += " (error active)";
  }
  if (f.length == kCanErrDlc) out += fmt::format(" tec={} rec={}", f.data[6], f.data[7]);
  return out;
}

int run_decode(const DecodeArgs& a) {
  std::vector<Jr3Node> extra;
  for (const auto& j : a.jr3) extra.push_back(parse_jr3_option(j));

  // Interface name in the log → bus map. A configured bus answers to its name and to the name
  // of its URI (socketcan:can0 → can0, as candump writes it on the robot).
  std::map<std::string, std::shared_ptr<BusMap>, std::less<>> buses;
  if (!a.config.empty()) {
    const auto cfg = config::load_configuration(a.config);
    for (const auto& b : cfg.can.buses) {
      auto map = std::make_shared<BusMap>();
      map->configured = true;
      map->canopen = drivers::CanopenDecodeContext::from_drives(cfg.can.drives, b.name);
      for (const auto& d : cfg.can.drives) {
        if (d.bus == b.name) {
          map->drive[static_cast<std::size_t>(d.node_id)] = true;
          map->controller_node = cfg.can.controller_node_id;
        }
      }
      for (const auto& j : cfg.can.jr3) {
        if (j.bus != b.name) continue;
        map->jr3[static_cast<std::size_t>(j.node_id)] = true;
        // Full scales from the config until (unless) the capture holds the GET_FS_* answers.
        const auto as_fs = [](const std::vector<int>& v) {
          return std::array<std::uint16_t, 3>{static_cast<std::uint16_t>(v[0]),
                                              static_cast<std::uint16_t>(v[1]),
                                              static_cast<std::uint16_t>(v[2])};
        };
        if (j.full_scale_forces_n.size() == 3) {
          map->jr3_context.set_force_full_scales(j.node_id, as_fs(j.full_scale_forces_n));
        }
        if (j.full_scale_moments_nm.size() == 3) {
          // The configuration has N·m, the firmware (and the decoder) 0.1 N·m.
          const auto& m = j.full_scale_moments_nm;
          map->jr3_context.set_moment_full_scales(j.node_id,
                                                  {drivers::jr3_moment_full_scale_units(m[0]),
                                                   drivers::jr3_moment_full_scale_units(m[1]),
                                                   drivers::jr3_moment_full_scale_units(m[2])});
        }
      }
      buses[b.name] = map;
      const auto uri = drivers::parse_can_uri(b.uri, b.name);
      buses.emplace(std::string(uri.name), map);
    }
  }
  const auto bus_for = [&](const std::string& name) -> BusMap& {
    auto it = buses.find(name);
    if (it == buses.end()) it = buses.emplace(name, std::make_shared<BusMap>()).first;
    return *it->second;
  };
  for (const auto& j : extra) bus_for(j.bus).jr3[static_cast<std::size_t>(j.node)] = true;

  if (!std::filesystem::is_regular_file(a.log)) {
    throw std::invalid_argument(
        fmt::format("--log: expected a readable candump log file, got '{}'", a.log));
  }
  // Read the whole log first: a malformed line is reported before any output.
  std::vector<drivers::CandumpRecord> records;
  try {
    records = drivers::read_candump_file(a.log);
  } catch (const drivers::CandumpError& e) {
    throw std::invalid_argument(e.what());
  }

  for (const auto& r : records) {
    BusMap& bus = bus_for(r.interface);
    const auto& f = r.frame;
    const std::int64_t us = r.timestamp_ns / 1000;
    std::string node = "-";
    std::string text;
    if (f.error()) {
      text = describe_error_frame(f);
    } else if (f.extended()) {
      text = fmt::format("UNKNOWN: 29-bit identifier 0x{:08X} (neither JR3 nor CANopen)",
                         f.identifier());
    } else {
      const auto id = static_cast<std::size_t>(f.identifier() & 0x7F);
      const bool broadcast = id == 0;
      if (!broadcast) node = fmt::format("{}", id);
      if (!broadcast && bus.jr3[id]) {
        text = drivers::describe_jr3_frame(f, bus.jr3_context);
      } else {
        text = drivers::describe_canopen_frame(f, bus.canopen);
        if (!broadcast && bus.configured && !bus.drive[id] &&
            static_cast<int>(id) != bus.controller_node) {
          text = fmt::format("UNKNOWN node {} (not in {}): {}", id, a.config, text);
        }
      }
    }
    std::cout << fmt::format("({}.{:06}) {} {} {}\n", us / 1'000'000, us % 1'000'000, r.interface,
                             node, text);
  }
  return 0;
}

}  // namespace

void add_can_commands(CLI::App& app, std::function<int()>& run) {
  auto* can = app.add_subcommand("can", "CAN bus tools");
  can->require_subcommand(1);
  auto decode_args = std::make_shared<DecodeArgs>();
  auto* d = can->add_subcommand(
      "decode", "Decode a candump -L log per protocol (JR3, CANopen/CiA 402), one line per frame");
  d->add_option("--config", decode_args->config,
                "configuration whose can section gives the buses, nodes and PDO mappings");
  d->add_option("--jr3", decode_args->jr3,
                "BUS:NODE of a JR3 sensor (repeatable); other nodes decode as CiA 402 drives");
  d->add_option("--log", decode_args->log, "candump log file (candump -L format)")->required();
  d->callback([&run, decode_args] { run = [decode_args] { return run_decode(*decode_args); }; });
}

}  // namespace teleassist::app
