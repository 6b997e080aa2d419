#include "teleassist/drivers/canopen_decode.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "teleassist/drivers/cia402.hpp"
#include "teleassist/drivers/cia402_drive.hpp"

namespace teleassist::drivers {

namespace co = canopen;

CanopenDecodeContext::CanopenDecodeContext()
    : nodes_(static_cast<std::size_t>(co::kMaxNodeId) + 1, default_profile_mapping()) {}

NodePdoMappings CanopenDecodeContext::default_profile_mapping() {
  NodePdoMappings m;
  m.rpdo[0].count = 1;
  m.rpdo[0].entries[0] = {cia402::kControlword, 0, 16};
  m.tpdo[0].count = 1;
  m.tpdo[0].entries[0] = {cia402::kStatusword, 0, 16};
  return m;
}

NodePdoMappings CanopenDecodeContext::cia402_drive_mapping() {
  NodePdoMappings m;
  m.rpdo[0] = Cia402Drive::rpdo1_mapping();
  m.tpdo[0] = Cia402Drive::tpdo1_mapping();
  m.tpdo[1] = Cia402Drive::tpdo2_mapping();
  return m;
}

void CanopenDecodeContext::set_node(int node, const NodePdoMappings& mappings) {
  if (node < co::kMinNodeId || node > co::kMaxNodeId) {
    throw std::invalid_argument(fmt::format("CANopen node id {} outside 1–127", node));
  }
  nodes_[static_cast<std::size_t>(node)] = mappings;
}

void CanopenDecodeContext::set_cia402_drive(int node) {
  set_node(node, cia402_drive_mapping());
}

const NodePdoMappings& CanopenDecodeContext::node(int node) const {
  return nodes_.at(static_cast<std::size_t>(node));
}

CanopenDecodeContext CanopenDecodeContext::from_drives(
    const std::vector<config::DriveParameters>& drives, std::string_view bus) {
  CanopenDecodeContext c;
  for (const auto& d : drives) {
    if (bus.empty() || d.bus == bus) c.set_cia402_drive(d.node_id);
  }
  return c;
}

std::string_view canopen_object_name(std::uint16_t index, std::uint8_t sub) {
  switch (index) {
    case 0x1000:
      return "device type";
    case 0x1001:
      return "error register";
    case 0x1008:
      return "manufacturer device name";
    case 0x1017:
      return "heartbeat producer time";
    case 0x1018:
      return "identity";
    case 0x603F:
      return "error code";
    case 0x6040:
      return "controlword";
    case 0x6041:
      return "statusword";
    case 0x6060:
      return "modes of operation";
    case 0x6061:
      return "modes of operation display";
    case 0x6064:
      return "position actual value";
    case 0x606C:
      return "velocity actual value";
    case 0x607A:
      return "target position";
    case 0x60C2:
      return sub == 1   ? "interpolation time period value"
             : sub == 2 ? "interpolation time index"
                        : "interpolation time period";
    default:
      break;
  }
  static constexpr std::string_view kComm[] = {
      "RPDO1 communication", "RPDO2 communication", "RPDO3 communication", "RPDO4 communication",
      "TPDO1 communication", "TPDO2 communication", "TPDO3 communication", "TPDO4 communication"};
  static constexpr std::string_view kMap[] = {"RPDO1 mapping", "RPDO2 mapping", "RPDO3 mapping",
                                              "RPDO4 mapping", "TPDO1 mapping", "TPDO2 mapping",
                                              "TPDO3 mapping", "TPDO4 mapping"};
  if (index >= 0x1400 && index <= 0x1403) return kComm[index - 0x1400];
  if (index >= 0x1800 && index <= 0x1803) return kComm[4 + index - 0x1800];
  if (index >= 0x1600 && index <= 0x1603) return kMap[index - 0x1600];
  if (index >= 0x1A00 && index <= 0x1A03) return kMap[4 + index - 0x1A00];
  return {};
}

namespace {
std::string hex_bytes(std::span<const std::uint8_t> b) {
  std::string s;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (i != 0) s += ' ';
    s += fmt::format("{:02X}", b[i]);
  }
  return s;
}

std::string object_ref(std::uint16_t index, std::uint8_t sub) {
  std::string s = fmt::format("0x{:04X}:{:02X}", index, sub);
  const auto name = canopen_object_name(index, sub);
  if (!name.empty()) s += fmt::format(" ({})", name);
  return s;
}

std::string malformed(std::string_view what, co::Malformed why, const CanFrame& f) {
  return fmt::format("MALFORMED: {}: {} (id 0x{:03X}, {} bytes: {})", what, co::to_string(why),
                     f.identifier(), f.length, hex_bytes(f.payload()));
}

bool is_signed(std::uint16_t index) {
  return index == cia402::kPositionActual || index == cia402::kVelocityActual ||
         index == cia402::kTargetPosition || index == cia402::kModesOfOperation ||
         index == cia402::kModesOfOperationDisplay;
}

std::string value_text(std::uint16_t index, std::uint32_t v, int bits) {
  if (index == cia402::kStatusword) {
    return fmt::format("0x{:04X} ({})", v,
                       cia402::to_string(cia402::decode_statusword(static_cast<std::uint16_t>(v))));
  }
  if (index == cia402::kControlword) {
    std::string s =
        fmt::format("0x{:04X} ({}", v,
                    cia402::to_string(cia402::decode_controlword(static_cast<std::uint16_t>(v))));
    if ((v & cia402::cw::kFaultReset) != 0) s += ", fault reset bit";
    return s + ")";
  }
  if (is_signed(index)) {
    std::int64_t sv = v;
    if (bits < 32 && (v & (1U << (bits - 1))) != 0) sv -= std::int64_t{1} << bits;
    if (bits == 32) sv = static_cast<std::int32_t>(v);
    return fmt::format("{}", sv);
  }
  return fmt::format("0x{:0{}X}", v, (bits + 3) / 4);
}

std::string describe_emcy(const CanFrame& f) {
  const co::EmcyMessage e = co::decode_emcy(f);
  if (e.error != co::Malformed::none) return malformed("EMCY", e.error, f);
  std::string bits;
  for (int b = 0; b < 8; ++b) {
    if ((e.error_register & (1U << b)) != 0) {
      if (!bits.empty()) bits += ", ";
      bits += co::error_register_bit_text(b);
    }
  }
  return fmt::format("EMCY node {}: 0x{:04X} {}; register 0x{:02X} [{}]; vendor {}", e.node,
                     e.error_code, co::emcy_code_text(e.error_code), e.error_register, bits,
                     hex_bytes(e.vendor));
}

std::string describe_sdo(const CanFrame& f, bool request) {
  const co::SdoMessage m = request ? co::decode_sdo_request(f) : co::decode_sdo_response(f);
  const int node = co::classify_cob_id(f.identifier()).node;
  const std::string what = fmt::format("SDO {} node {}", request ? "request" : "response", node);
  if (m.error != co::Malformed::none) return malformed(what, m.error, f);
  std::string s = fmt::format("{}: {}", what, co::to_string(m.service));
  const std::span<const std::uint8_t> data(m.data.data(), m.data_length);
  switch (m.service) {
    case co::SdoService::initiate_download:
    case co::SdoService::initiate_upload: {
      s += ' ' + object_ref(m.index, m.sub_index);
      const bool with_data = (m.service == co::SdoService::initiate_download) == request;
      if (!with_data) break;
      if (m.expedited) {
        s += fmt::format(" expedited {} byte{}: {}", m.data_length, m.data_length == 1 ? "" : "s",
                         hex_bytes(data));
        if (m.index == cia402::kStatusword || m.index == cia402::kControlword ||
            is_signed(m.index)) {
          s += " = " + value_text(m.index, co::read_le(data), 8 * m.data_length);
        }
      } else {
        s += m.size_indicated ? fmt::format(" segmented, {} bytes", m.size) : " segmented";
      }
      break;
    }
    case co::SdoService::download_segment:
    case co::SdoService::upload_segment: {
      s += fmt::format(" toggle {}", m.toggle ? 1 : 0);
      const bool with_data = (m.service == co::SdoService::download_segment) == request;
      if (with_data) {
        s += fmt::format(" {} byte{}{}: {}", m.data_length, m.data_length == 1 ? "" : "s",
                         m.last ? " (last)" : "", hex_bytes(data));
      }
      break;
    }
    case co::SdoService::abort:
      s += fmt::format(" {} 0x{:08X} {}", object_ref(m.index, m.sub_index), m.abort_code,
                       co::sdo_abort_text(m.abort_code));
      break;
  }
  return s;
}

std::string describe_pdo(const CanFrame& f, const co::CobId& cob, const CanopenDecodeContext& ctx) {
  const bool transmit = cob.function == co::FunctionCode::tpdo;
  const std::string what =
      fmt::format("{}{} node {}", transmit ? "TPDO" : "RPDO", cob.pdo, cob.node);
  const co::Malformed m = co::check_classic(f, 0, 8);
  if (m != co::Malformed::none) return malformed(what, m, f);
  const NodePdoMappings& node = ctx.node(cob.node);
  const co::PdoMapping& map =
      (transmit ? node.tpdo : node.rpdo)[static_cast<std::size_t>(cob.pdo - 1)];
  if (map.count == 0) {
    return fmt::format("{}: {} (no mapping known): {}", what, f.length, hex_bytes(f.payload()));
  }
  if (f.length != map.length_bytes()) {
    return fmt::format("MALFORMED: {}: {} bytes, the mapping needs {} (id 0x{:03X}: {})", what,
                       f.length, map.length_bytes(), f.identifier(), hex_bytes(f.payload()));
  }
  std::string s = what + ':';
  std::size_t offset = 0;
  for (int i = 0; i < map.count; ++i) {
    const auto& e = map.entries[static_cast<std::size_t>(i)];
    const std::size_t bytes = (e.bits + 7U) / 8U;
    const std::uint32_t v =
        co::read_le(f.payload().subspan(offset, std::min<std::size_t>(bytes, 4)));
    offset += bytes;
    const auto name = canopen_object_name(e.index, e.sub_index);
    s += ' ';
    s += name.empty() ? fmt::format("0x{:04X}:{:02X}", e.index, e.sub_index) : std::string(name);
    s += '=' + value_text(e.index, v, e.bits);
  }
  return s;
}
}  // namespace

std::string describe_canopen_frame(const CanFrame& f, const CanopenDecodeContext& context) {
  if (f.error()) return fmt::format("error frame 0x{:08X}", f.id & kCanErrMask);
  if (f.extended()) {
    return fmt::format("MALFORMED: 29-bit identifier 0x{:08X} (CANopen uses 11-bit identifiers)",
                       f.identifier());
  }
  const co::CobId cob = co::classify_cob_id(f.identifier());
  if (f.remote()) {
    return fmt::format("remote request id 0x{:03X} ({} node {})", f.identifier(),
                       co::to_string(cob.function), cob.node);
  }
  switch (cob.function) {
    case co::FunctionCode::nmt: {
      const co::NmtMessage m = co::decode_nmt(f);
      if (m.error != co::Malformed::none) return malformed("NMT", m.error, f);
      return m.node == 0 ? fmt::format("NMT {} → all nodes", co::to_string(m.command))
                         : fmt::format("NMT {} → node {}", co::to_string(m.command), m.node);
    }
    case co::FunctionCode::sync: {
      const co::SyncMessage m = co::decode_sync(f);
      if (m.error != co::Malformed::none) return malformed("SYNC", m.error, f);
      return m.has_counter ? fmt::format("SYNC counter {}", m.counter) : std::string("SYNC");
    }
    case co::FunctionCode::emcy:
      return describe_emcy(f);
    case co::FunctionCode::heartbeat: {
      const co::HeartbeatMessage m = co::decode_heartbeat(f);
      if (m.error == co::Malformed::bad_nmt_state) {
        return fmt::format("MALFORMED: heartbeat node {}: impossible NMT state 0x{:02X}", cob.node,
                           f.data[0]);
      }
      if (m.error != co::Malformed::none) return malformed("heartbeat", m.error, f);
      if (m.state == co::NmtState::boot_up) return fmt::format("boot-up node {}", m.node);
      return fmt::format("heartbeat node {}: {}", m.node, co::to_string(m.state));
    }
    case co::FunctionCode::sdo_request:
      return describe_sdo(f, true);
    case co::FunctionCode::sdo_response:
      return describe_sdo(f, false);
    case co::FunctionCode::tpdo:
    case co::FunctionCode::rpdo:
      return describe_pdo(f, cob, context);
    case co::FunctionCode::unknown:
      break;
  }
  return fmt::format("id 0x{:03X} (not a CANopen predefined identifier): {}", f.identifier(),
                     hex_bytes(f.payload()));
}

}  // namespace teleassist::drivers
