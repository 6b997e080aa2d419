// `teleassist preflight`'s CAN, shm, DDS and deadman checks (preflight_checks.hpp).

#include "preflight_checks.hpp"

#include <fmt/format.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "teleassist/drivers/can_link.hpp"
#include "teleassist/ipc/dds.hpp"

namespace teleassist::app {

namespace fs = std::filesystem;
using rt_core::CheckVerdict;
using rt_core::SystemCheck;

namespace {

// The value after the first `"key":` of `json` at or after `from`: a string without its quotes,
// or the text of a number/array up to the next ',' or '}'; nullopt when the key is absent.
std::optional<std::string> json_field(const std::string& json, std::string_view key,
                                      std::size_t from = 0) {
  const std::string needle = fmt::format("\"{}\":", key);
  const std::size_t p = json.find(needle, from);
  if (p == std::string::npos) return std::nullopt;
  std::size_t b = p + needle.size();
  if (b < json.size() && json[b] == '"') {
    const std::size_t e = json.find('"', b + 1);
    if (e == std::string::npos) return std::nullopt;
    return json.substr(b + 1, e - b - 1);
  }
  if (b < json.size() && json[b] == '[') {
    const std::size_t e = json.find(']', b);
    if (e == std::string::npos) return std::nullopt;
    return json.substr(b, e - b + 1);
  }
  const std::size_t e = json.find_first_of(",}", b);
  return json.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

std::optional<std::int64_t> json_integer(const std::string& json, std::string_view key,
                                         std::size_t from = 0) {
  const auto v = json_field(json, key, from);
  if (!v || v->empty()) return std::nullopt;
  try {
    return std::stoll(*v);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

bool valid_interface_name(const std::string& name) {
  // IFNAMSIZ − 1 characters, and nothing a shell would interpret.
  return !name.empty() && name.size() <= 15 && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '_' || c == '.';
  });
}

// The link_type names of ip(8) for the ARPHRD_* numbers (linux/if_arp.h) preflight may meet.
std::uint32_t hardware_type(const std::string& link_type) {
  if (link_type == "can") return drivers::kArphrdCan;
  if (link_type == "ether") return 1;       // ARPHRD_ETHER
  if (link_type == "loopback") return 772;  // ARPHRD_LOOPBACK
  return 0xFFFF;                            // ARPHRD_VOID: none CAN has
}

// The `ip -details -json link` output as the drivers' CanLinkStatus, for can_link_problems.
drivers::CanLinkStatus link_status(const std::optional<std::string>& json) {
  drivers::CanLinkStatus link;
  if (!json || json->find("\"ifname\"") == std::string::npos) return link;
  link.exists = true;
  link.up = json_field(*json, "flags").value_or("").find("\"UP\"") != std::string::npos;
  link.hardware_type = hardware_type(json_field(*json, "link_type").value_or(""));
  link.kind = json_field(*json, "info_kind").value_or("");
  const std::size_t info = json->find("\"info_data\"");
  if (info != std::string::npos) {
    if (const auto bitrate = json_integer(*json, "bitrate", info); bitrate && *bitrate > 0) {
      link.bitrate_bps = static_cast<std::uint32_t>(*bitrate);
    }
  }
  return link;
}

SystemCheck check_socketcan_bus(const config::CanBusParameters& bus, const std::string& interface,
                                const LinkQuery& query) {
  SystemCheck c{fmt::format("can.{}", bus.name), CheckVerdict::pass, "", ""};
  const auto json = valid_interface_name(interface) ? query(interface) : std::nullopt;
  const drivers::CanLinkStatus link = link_status(json);
  // What teleassist-rt's SocketCanPort refuses at open (exists, CAN, up, bit rate).
  const auto refused =
      drivers::can_link_problems(link, interface, static_cast<std::uint32_t>(bus.bitrate_bps));
  if (!link.exists) {
    c.verdict = CheckVerdict::fail;
    c.detail = fmt::format("{}: {}", bus.uri, refused.at(0).problem);
    c.fix = refused.at(0).fix;
    return c;
  }
  std::vector<std::string> problems;
  std::vector<std::string> fixes;
  auto fail = [&](std::string problem, std::string fix) {
    c.verdict = CheckVerdict::fail;
    problems.push_back(std::move(problem));
    if (std::find(fixes.begin(), fixes.end(), fix) == fixes.end()) fixes.push_back(std::move(fix));
  };
  auto warn = [&](std::string problem, std::string fix) {
    if (c.verdict == CheckVerdict::pass) c.verdict = CheckVerdict::warn;
    problems.push_back(std::move(problem));
    fixes.push_back(std::move(fix));
  };
  for (const auto& r : refused) fail(r.problem, r.fix);
  const std::string kind = link.kind;
  const std::string link_type = json_field(*json, "link_type").value_or("");
  if (link.hardware_type == drivers::kArphrdCan && kind == "vcan") {
    fail("a virtual CAN bus (vcan): no drive or sensor can be on it",
         fmt::format("use the adapter's channel, or run the HIL bench with its own config "
                     "(docs/hil.md)"));
  }
  const std::size_t info = json->find("\"info_data\"");
  if (link_type == "can" && kind == "can" && info != std::string::npos) {
    const auto bitrate = link.bitrate_bps;
    const std::string state = json_field(*json, "state", info).value_or("?");
    const std::size_t berr = json->find("\"berr_counter\"", info);
    const std::string counters =
        berr == std::string::npos
            ? ""
            : fmt::format(", TEC {} REC {}", json_integer(*json, "tx", berr).value_or(-1),
                          json_integer(*json, "rx", berr).value_or(-1));
    const std::string state_fix =
        "check the bus: both ends terminated (about 60 Ω between CAN_H and CAN_L with the power "
        "off), every node at the same bitrate, cabling and ground (docs/deploy.md \"CAN "
        "commissioning\")";
    if (state == "ERROR-ACTIVE") {
      c.detail =
          fmt::format("{}: up, {} bit/s, ERROR-ACTIVE{}", interface, bitrate.value_or(0), counters);
    } else if (state == "ERROR-WARNING" || state == "ERROR-PASSIVE") {
      warn(fmt::format("controller {}{}: frames are being lost or not acknowledged", state,
                       counters),
           state_fix);
    } else {
      fail(fmt::format("controller {}{}", state, counters), state_fix);
    }
  }
  // A kernel queue longer than the port's own bound (tx_queue_frames) holds old setpoints after
  // a bus stall and sends them late: at 1 kHz about two frames a cycle, so 1000 frames replay
  // ~500 cycles (docs/can.md "Drop, never replay on SocketCAN": both one cycle's frames).
  if (const auto txqlen = json_integer(*json, "txqlen"); txqlen && *txqlen > bus.tx_queue_frames) {
    warn(fmt::format("txqueuelen {} > tx_queue_frames {}: after a stall the queue replays about {} "
                     "cycles of old setpoints",
                     *txqlen, bus.tx_queue_frames, *txqlen / 2),
         fmt::format("ip link set {} txqueuelen N (TransmitQueueLength=N in the .link file) and "
                     "tx_queue_frames: N, N = one cycle's frames, e.g. 4",
                     interface));
  }
  if (!problems.empty()) {
    c.detail = fmt::format("{}: {}", interface, fmt::join(problems, "; "));
    c.fix = fmt::format("{}", fmt::join(fixes, "; "));
  } else if (c.detail.empty()) {
    c.detail = fmt::format("{}: up, {}", interface, kind);
  }
  return c;
}

}  // namespace

std::optional<std::string> ip_link_json(const std::string& interface) {
  if (!valid_interface_name(interface)) return std::nullopt;
  const std::string command = "ip -details -json link show dev " + interface + " 2>/dev/null";
  FILE* pipe = ::popen(command.c_str(), "r");  // NOLINT(cert-env33-c): the name is checked above
  if (pipe == nullptr) return std::nullopt;
  std::string out;
  std::array<char, 4096> buffer{};
  for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) {
    out.append(buffer.data(), n);
  }
  const int status = ::pclose(pipe);
  if (status != 0 || out.empty()) return std::nullopt;
  return out;
}

std::vector<SystemCheck> check_can(const config::CanParameters& can, const LinkQuery& query) {
  std::vector<SystemCheck> checks;
  for (const auto& bus : can.buses) {
    constexpr std::string_view kSocketCan = "socketcan:";
    if (bus.uri.rfind(kSocketCan, 0) == 0) {
      checks.push_back(check_socketcan_bus(bus, bus.uri.substr(kSocketCan.size()), query));
    } else {
      checks.push_back(
          {fmt::format("can.{}", bus.name), CheckVerdict::warn,
           fmt::format("{}: a simulated bus, no real drive or sensor is on it", bus.uri),
           "on the robot PC every bus is socketcan:IFACE"});
    }
  }
  return checks;
}

std::vector<SystemCheck> check_shm(const config::IpcParameters& ipc, const fs::path& shm_dir) {
  if (ipc.event_stream.transport != config::EventStreamTransport::shm) return {};
  SystemCheck c{"shm.event_stream", CheckVerdict::pass, "", ""};
  // The segment: a header page and the two rings of 56-byte records (ipc/messages.hpp).
  constexpr std::uint64_t kRecordBytes = 56;
  const std::uint64_t need =
      4096 + kRecordBytes * static_cast<std::uint64_t>(ipc.event_stream.event_capacity +
                                                       ipc.event_stream.sample_capacity);
  struct statvfs fs_info {};
  if (::statvfs(shm_dir.c_str(), &fs_info) != 0) {
    c.verdict = CheckVerdict::fail;
    c.detail = fmt::format("cannot read {} (not mounted?)", shm_dir.string());
    c.fix = "mount a tmpfs on /dev/shm (systemd does by default)";
    return {c};
  }
  const std::uint64_t free_bytes =
      static_cast<std::uint64_t>(fs_info.f_bavail) * static_cast<std::uint64_t>(fs_info.f_frsize);
  const fs::path segment = shm_dir / ipc.event_stream.name.substr(1);
  if (free_bytes < need) {
    c.verdict = CheckVerdict::fail;
    c.detail = fmt::format("{} has {} KiB free, the event stream {} needs {} KiB", shm_dir.string(),
                           free_bytes / 1024, ipc.event_stream.name, need / 1024);
    c.fix = "free /dev/shm (ls -l /dev/shm) or lower ipc.event_stream.*_capacity";
  } else if (fs::exists(segment)) {
    c.verdict = CheckVerdict::warn;
    c.detail =
        fmt::format("{} exists: a teleassist-rt is running, or a run left it", segment.string());
    c.fix = fmt::format(
        "fuser -v {} shows its user; a second controller on one config must not be started",
        segment.string());
  } else {
    c.detail = fmt::format("{}: {} KiB free, {} needs {} KiB", shm_dir.string(), free_bytes / 1024,
                           ipc.event_stream.name, need / 1024);
  }
  return {c};
}

std::vector<SystemCheck> check_dds(const config::DdsParameters& dds) {
  std::vector<SystemCheck> checks;
  SystemCheck domain{"dds.domain", CheckVerdict::pass,
                     fmt::format("ipc.dds.domain_id {}", dds.domain_id), ""};
  if (dds.domain_id == 0) {
    domain.verdict = CheckVerdict::fail;
    domain.detail =
        "ipc.dds.domain_id 0 is ROS 2's default domain: any ROS 2 node started without "
        "ROS_DOMAIN_ID joins the controller's topics";
    domain.fix =
        "a site-specific ipc.dds.domain_id (1–232, one no other DDS system of the site uses), "
        "the same in the console's and the classifier's config";
  }
  checks.push_back(domain);

  SystemCheck profile{"dds.profile", CheckVerdict::pass, "", ""};
  std::ifstream in(dds.profile);
  if (dds.profile.empty()) {
    profile.detail = "the shipped loopback profile";
  } else if (!in) {
    profile.verdict = CheckVerdict::fail;
    profile.detail = fmt::format("cannot read {}", dds.profile.string());
    profile.fix = "ipc.dds.profile must name a Cyclone DDS XML file (relative to the config)";
  } else {
    std::stringstream text;
    text << in.rdbuf();
    const std::string xml = text.str();
    const bool loopback = xml.find("<NetworkInterface name=\"lo\"") != std::string::npos ||
                          xml.find("<NetworkInterfaceAddress>127.0.0.1<") != std::string::npos;
    const bool multicast_off =
        xml.find("<AllowMulticast>false</AllowMulticast>") != std::string::npos;
    if (loopback) {
      profile.detail =
          fmt::format("{}: loopback only, no other host reaches the topics", dds.profile.string());
    } else {
      profile.verdict = CheckVerdict::warn;
      profile.detail = fmt::format(
          "{}: DDS on a network interface: anyone on that network can publish OperatorInput",
          dds.profile.string());
      profile.fix =
          "a dedicated link between the two hosts, the firewall and IPAddressAllow= of "
          "docs/deploy.md \"DDS on a real network\"";
    }
    if (!multicast_off) {
      profile.verdict = std::max(profile.verdict, CheckVerdict::warn);
      profile.detail += "; multicast is allowed";
      profile.fix += std::string(profile.fix.empty() ? "" : "; ") +
                     "<AllowMulticast>false</AllowMulticast> with unicast <Peers>";
    }
  }
  checks.push_back(profile);
  return checks;
}

std::vector<SystemCheck> check_deadman(const config::SafetyParameters& s) {
  std::vector<SystemCheck> checks;
  if (s.require_deadman) {
    checks.push_back({"safety.deadman", CheckVerdict::pass,
                      "safety.require_deadman: a released deadman is a safe stop", ""});
  } else {
    checks.push_back(
        {"safety.deadman", CheckVerdict::fail,
         "safety.require_deadman is false: the robot moves with nobody holding the deadman",
         "safety.require_deadman: true, and an operator console holding it (teleassist "
         "console); the E-stop must also be wired into the drives' STO (docs/safety.md)"});
  }
  // The simulator's operator model holds the deadman for ever: accepting it on a robot PC is
  // finding 1 of issue 17 again.
  if (s.console_writer == ipc::dds::kHilWriterIdentity) {
    checks.push_back({"safety.console_writer", CheckVerdict::fail,
                      fmt::format("safety.console_writer is '{}': the controller accepts the "
                                  "simulator's operator input, whose deadman is always held",
                                  s.console_writer),
                      fmt::format("safety.console_writer: {} on the robot (the HIL bench keeps "
                                  "its own config)",
                                  ipc::dds::kConsoleWriterIdentity)});
  } else {
    checks.push_back({"safety.console_writer", CheckVerdict::pass,
                      fmt::format("only '{}' may publish the operator input, lease {:.0f} ms",
                                  s.console_writer, s.operator_input_lease_s * 1e3),
                      ""});
  }
  return checks;
}

}  // namespace teleassist::app
