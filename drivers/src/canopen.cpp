#include "teleassist/drivers/canopen.hpp"

#include <algorithm>

namespace teleassist::drivers::canopen {

CobId classify_cob_id(std::uint32_t id11) noexcept {
  id11 &= kCanSffMask;
  if (id11 == kCobNmt) return {FunctionCode::nmt, 0, 0};
  if (id11 == kCobSync) return {FunctionCode::sync, 0, 0};
  const int node = static_cast<int>(id11 & 0x7FU);
  const std::uint32_t fn = id11 & 0x780U;
  if (node == 0) return {FunctionCode::unknown, 0, 0};
  switch (fn) {
    case 0x080:
      return {FunctionCode::emcy, node, 0};
    case 0x180:
    case 0x280:
    case 0x380:
    case 0x480:
      return {FunctionCode::tpdo, node, static_cast<int>((fn - 0x080U) >> 8U)};
    case 0x200:
    case 0x300:
    case 0x400:
    case 0x500:
      return {FunctionCode::rpdo, node, static_cast<int>((fn - 0x100U) >> 8U)};
    case 0x580:
      return {FunctionCode::sdo_response, node, 0};
    case 0x600:
      return {FunctionCode::sdo_request, node, 0};
    case 0x700:
      return {FunctionCode::heartbeat, node, 0};
    default:
      return {FunctionCode::unknown, node, 0};
  }
}

std::string_view to_string(FunctionCode f) noexcept {
  switch (f) {
    case FunctionCode::nmt:
      return "NMT";
    case FunctionCode::sync:
      return "SYNC";
    case FunctionCode::emcy:
      return "EMCY";
    case FunctionCode::tpdo:
      return "TPDO";
    case FunctionCode::rpdo:
      return "RPDO";
    case FunctionCode::sdo_response:
      return "SDO response";
    case FunctionCode::sdo_request:
      return "SDO request";
    case FunctionCode::heartbeat:
      return "heartbeat";
    case FunctionCode::unknown:
      break;
  }
  return "unknown";
}

std::string_view to_string(Malformed m) noexcept {
  switch (m) {
    case Malformed::none:
      return "none";
    case Malformed::wrong_length:
      return "wrong data length";
    case Malformed::remote_frame:
      return "remote frame";
    case Malformed::extended_id:
      return "29-bit identifier";
    case Malformed::fd_frame:
      return "CAN FD frame";
    case Malformed::error_frame:
      return "error frame";
    case Malformed::wrong_identifier:
      return "identifier of another function";
    case Malformed::bad_nmt_command:
      return "unknown NMT command specifier";
    case Malformed::bad_node_id:
      return "node id out of range";
    case Malformed::bad_nmt_state:
      return "impossible NMT state";
    case Malformed::bad_sdo_command:
      return "unknown SDO command specifier";
    case Malformed::bad_sdo_size:
      return "inconsistent SDO size bits";
  }
  return "unknown";
}

Malformed check_classic(const CanFrame& frame, std::uint8_t min_length,
                        std::uint8_t max_length) noexcept {
  if (frame.error()) return Malformed::error_frame;
  if (frame.extended()) return Malformed::extended_id;
  if (frame.remote()) return Malformed::remote_frame;
  if (frame.fd()) return Malformed::fd_frame;
  if (frame.length < min_length || frame.length > max_length) return Malformed::wrong_length;
  return Malformed::none;
}

namespace {
CanFrame frame_of(std::uint32_t id, std::span<const std::uint8_t> bytes) noexcept {
  return make_can_frame(id, bytes);
}
}  // namespace

// ---- NMT -----------------------------------------------------------------------------------
std::string_view to_string(NmtCommand c) noexcept {
  switch (c) {
    case NmtCommand::start:
      return "start remote node";
    case NmtCommand::stop:
      return "stop remote node";
    case NmtCommand::enter_pre_operational:
      return "enter pre-operational";
    case NmtCommand::reset_node:
      return "reset node";
    case NmtCommand::reset_communication:
      return "reset communication";
  }
  return "unknown";
}

std::string_view to_string(NmtState s) noexcept {
  switch (s) {
    case NmtState::boot_up:
      return "boot-up";
    case NmtState::stopped:
      return "stopped";
    case NmtState::operational:
      return "operational";
    case NmtState::pre_operational:
      return "pre-operational";
    case NmtState::unknown:
      break;
  }
  return "unknown";
}

CanFrame encode_nmt(NmtCommand command, int node) noexcept {
  const std::array<std::uint8_t, 2> b{static_cast<std::uint8_t>(command),
                                      static_cast<std::uint8_t>(node & 0x7F)};
  return frame_of(kCobNmt, b);
}

NmtMessage decode_nmt(const CanFrame& frame) noexcept {
  NmtMessage m;
  m.error = check_classic(frame, 2, 2);
  if (m.error != Malformed::none) return m;
  if (frame.identifier() != kCobNmt) {
    m.error = Malformed::wrong_identifier;
    return m;
  }
  switch (frame.data[0]) {
    case 0x01:
    case 0x02:
    case 0x80:
    case 0x81:
    case 0x82:
      m.command = static_cast<NmtCommand>(frame.data[0]);
      break;
    default:
      m.error = Malformed::bad_nmt_command;
      return m;
  }
  m.node = frame.data[1];
  if (m.node > kMaxNodeId) m.error = Malformed::bad_node_id;
  return m;
}

// ---- Heartbeat -----------------------------------------------------------------------------
CanFrame encode_heartbeat(int node, NmtState state) noexcept {
  const std::array<std::uint8_t, 1> b{static_cast<std::uint8_t>(state)};
  return frame_of(cob_heartbeat(node), b);
}

HeartbeatMessage decode_heartbeat(const CanFrame& frame) noexcept {
  HeartbeatMessage m;
  m.error = check_classic(frame, 1, 1);
  if (m.error != Malformed::none) return m;
  const CobId cob = classify_cob_id(frame.identifier());
  if (cob.function != FunctionCode::heartbeat) {
    m.error = Malformed::wrong_identifier;
    return m;
  }
  m.node = cob.node;
  // Bit 7 is the node-guarding toggle; heartbeat producers send it as 0 (CiA 301 §7.2.8.3.2.2).
  switch (frame.data[0]) {
    case 0x00:
    case 0x04:
    case 0x05:
    case 0x7F:
      m.state = static_cast<NmtState>(frame.data[0]);
      break;
    default:
      m.error = Malformed::bad_nmt_state;
  }
  return m;
}

// ---- SYNC ----------------------------------------------------------------------------------
CanFrame encode_sync() noexcept {
  return frame_of(kCobSync, {});
}

SyncMessage decode_sync(const CanFrame& frame) noexcept {
  SyncMessage m;
  m.error = check_classic(frame, 0, 1);
  if (m.error != Malformed::none) return m;
  if (frame.identifier() != kCobSync) {
    m.error = Malformed::wrong_identifier;
    return m;
  }
  if (frame.length == 1) {
    m.has_counter = true;
    m.counter = frame.data[0];
    if (m.counter == 0 || m.counter > 240) m.error = Malformed::wrong_length;
  }
  return m;
}

// ---- EMCY ----------------------------------------------------------------------------------
CanFrame encode_emcy(int node, std::uint16_t error_code, std::uint8_t error_register,
                     std::span<const std::uint8_t> vendor) noexcept {
  std::array<std::uint8_t, 8> b{};
  write_le(error_code, std::span(b).first(2));
  b[2] = error_register;
  for (std::size_t i = 0; i < vendor.size() && i < 5; ++i) b[3 + i] = vendor[i];
  return frame_of(cob_emcy(node), b);
}

EmcyMessage decode_emcy(const CanFrame& frame) noexcept {
  EmcyMessage m;
  m.error = check_classic(frame, 8, 8);
  if (m.error != Malformed::none) return m;
  const CobId cob = classify_cob_id(frame.identifier());
  if (cob.function != FunctionCode::emcy) {
    m.error = Malformed::wrong_identifier;
    return m;
  }
  m.node = cob.node;
  m.error_code = static_cast<std::uint16_t>(read_le(frame.payload().first(2)));
  m.error_register = frame.data[2];
  std::copy_n(frame.data.begin() + 3, 5, m.vendor.begin());
  return m;
}

std::string_view emcy_code_text(std::uint16_t code) noexcept {
  // Specific codes first (CiA 301 Table 21, CiA 402 / CiA 301 communication codes).
  switch (code) {
    case 0x0000:
      return "error reset or no error";
    case 0x1000:
      return "generic error";
    case 0x2310:
      return "current, device output side: continuous over-current";
    case 0x3210:
      return "voltage inside the device: DC link over-voltage";
    case 0x3220:
      return "voltage inside the device: DC link under-voltage";
    case 0x4210:
      return "temperature, device: excess temperature";
    case 0x7305:
      return "additional modules: incremental sensor 1 fault";
    case 0x8110:
      return "communication: CAN overrun (objects lost)";
    case 0x8120:
      return "communication: CAN in error passive mode";
    case 0x8130:
      return "communication: life guard or heartbeat error";
    case 0x8140:
      return "communication: recovered from bus off";
    case 0x8150:
      return "communication: CAN-ID collision";
    case 0x8210:
      return "protocol error: PDO not processed due to length error";
    case 0x8220:
      return "protocol error: PDO length exceeded";
    case 0x8230:
      return "protocol error: DAM MPDO not processed, destination object not available";
    case 0x8240:
      return "protocol error: unexpected SYNC data length";
    case 0x8250:
      return "protocol error: RPDO timeout";
    case 0x8611:
      return "positioning controller: following error";
    case 0xFF00:
      return "device specific";
    default:
      break;
  }
  switch (code >> 8U) {
    case 0x00:
      return "error reset or no error";
    case 0x10:
      return "generic error";
    case 0x20:
      return "current";
    case 0x21:
      return "current, device input side";
    case 0x22:
      return "current inside the device";
    case 0x23:
      return "current, device output side";
    case 0x30:
      return "voltage";
    case 0x31:
      return "mains voltage";
    case 0x32:
      return "voltage inside the device";
    case 0x33:
      return "output voltage";
    case 0x40:
      return "temperature";
    case 0x41:
      return "ambient temperature";
    case 0x42:
      return "device temperature";
    case 0x50:
      return "device hardware";
    case 0x60:
      return "device software";
    case 0x61:
      return "internal software";
    case 0x62:
      return "user software";
    case 0x63:
      return "data set";
    case 0x70:
      return "additional modules";
    case 0x80:
      return "monitoring";
    case 0x81:
      return "communication";
    case 0x82:
      return "protocol error";
    case 0x86:
      return "positioning controller";
    case 0x90:
      return "external error";
    case 0xF0:
      return "additional functions";
    case 0xFF:
      return "device specific";
    default:
      break;
  }
  switch (code >> 12U) {
    case 0x2:
      return "current";
    case 0x3:
      return "voltage";
    case 0x4:
      return "temperature";
    case 0x8:
      return "monitoring";
    default:
      break;
  }
  return "unknown error code class";
}

std::string_view error_register_bit_text(int bit) noexcept {
  switch (bit) {
    case 0:
      return "generic";
    case 1:
      return "current";
    case 2:
      return "voltage";
    case 3:
      return "temperature";
    case 4:
      return "communication";
    case 5:
      return "device profile specific";
    case 6:
      return "reserved";
    case 7:
      return "manufacturer specific";
    default:
      return "invalid bit";
  }
}

// ---- SDO -----------------------------------------------------------------------------------
std::string_view to_string(SdoService s) noexcept {
  switch (s) {
    case SdoService::initiate_download:
      return "initiate download";
    case SdoService::download_segment:
      return "download segment";
    case SdoService::initiate_upload:
      return "initiate upload";
    case SdoService::upload_segment:
      return "upload segment";
    case SdoService::abort:
      return "abort";
  }
  return "unknown";
}

SdoMessage sdo_initiate_download_expedited(std::uint16_t index, std::uint8_t sub,
                                           std::span<const std::uint8_t> data) noexcept {
  SdoMessage m;
  m.service = SdoService::initiate_download;
  m.index = index;
  m.sub_index = sub;
  m.expedited = true;
  m.size_indicated = true;
  m.data_length = static_cast<std::uint8_t>(std::min<std::size_t>(data.size(), kSdoExpeditedBytes));
  m.size = m.data_length;
  std::copy_n(data.begin(), m.data_length, m.data.begin());
  return m;
}

SdoMessage sdo_initiate_download_segmented(std::uint16_t index, std::uint8_t sub,
                                           std::uint32_t size) noexcept {
  SdoMessage m;
  m.service = SdoService::initiate_download;
  m.index = index;
  m.sub_index = sub;
  m.size_indicated = true;
  m.size = size;
  return m;
}

SdoMessage sdo_initiate_upload(std::uint16_t index, std::uint8_t sub) noexcept {
  SdoMessage m;
  m.service = SdoService::initiate_upload;
  m.index = index;
  m.sub_index = sub;
  return m;
}

SdoMessage sdo_segment(SdoService service, bool toggle, std::span<const std::uint8_t> data,
                       bool last) noexcept {
  SdoMessage m;
  m.service = service;
  m.toggle = toggle;
  m.last = last;
  m.data_length = static_cast<std::uint8_t>(std::min<std::size_t>(data.size(), kSdoSegmentBytes));
  std::copy_n(data.begin(), m.data_length, m.data.begin());
  return m;
}

SdoMessage sdo_abort(std::uint16_t index, std::uint8_t sub, std::uint32_t abort_code) noexcept {
  SdoMessage m;
  m.service = SdoService::abort;
  m.index = index;
  m.sub_index = sub;
  m.abort_code = abort_code;
  return m;
}

SdoMessage sdo_initiate_download_response(std::uint16_t index, std::uint8_t sub) noexcept {
  SdoMessage m;
  m.service = SdoService::initiate_download;
  m.index = index;
  m.sub_index = sub;
  return m;
}

SdoMessage sdo_initiate_upload_response(std::uint16_t index, std::uint8_t sub,
                                        std::span<const std::uint8_t> data,
                                        std::uint32_t total_size) noexcept {
  SdoMessage m;
  if (total_size <= kSdoExpeditedBytes) {
    m = sdo_initiate_download_expedited(index, sub,
                                        data.first(std::min<std::size_t>(data.size(), total_size)));
  } else {
    m = sdo_initiate_download_segmented(index, sub, total_size);
  }
  m.service = SdoService::initiate_upload;
  return m;
}

namespace {
// Command specifier per service and direction (CiA 301 §7.2.4.3).
constexpr std::uint8_t kCcs[] = {1, 0, 2, 3, 4};  // request: by SdoService
constexpr std::uint8_t kScs[] = {3, 1, 2, 0, 4};  // response: by SdoService

CanFrame encode_sdo(std::uint32_t cob, const SdoMessage& m, bool request) noexcept {
  std::array<std::uint8_t, 8> b{};
  const auto svc = static_cast<std::size_t>(m.service);
  const std::uint8_t cs = request ? kCcs[svc] : kScs[svc];
  std::uint8_t byte0 = static_cast<std::uint8_t>(cs << 5U);
  const bool initiate_with_data = (m.service == SdoService::initiate_download && request) ||
                                  (m.service == SdoService::initiate_upload && !request);
  switch (m.service) {
    case SdoService::initiate_download:
    case SdoService::initiate_upload:
      write_le(m.index, std::span(b).subspan(1, 2));
      b[3] = m.sub_index;
      if (initiate_with_data) {
        if (m.expedited) {
          byte0 |= 0x02U;
          if (m.size_indicated) {
            byte0 |= static_cast<std::uint8_t>(0x01U | ((4U - m.data_length) << 2U));
          }
          std::copy_n(m.data.begin(), std::min<std::uint8_t>(m.data_length, 4), b.begin() + 4);
        } else if (m.size_indicated) {
          byte0 |= 0x01U;
          write_le(m.size, std::span(b).subspan(4, 4));
        }
      }
      break;
    case SdoService::download_segment:
    case SdoService::upload_segment: {
      if (m.toggle) byte0 |= 0x10U;
      const bool with_data = (m.service == SdoService::download_segment && request) ||
                             (m.service == SdoService::upload_segment && !request);
      if (with_data) {
        byte0 |= static_cast<std::uint8_t>((kSdoSegmentBytes - m.data_length) << 1U);
        if (m.last) byte0 |= 0x01U;
        std::copy_n(m.data.begin(), m.data_length, b.begin() + 1);
      }
      break;
    }
    case SdoService::abort:
      write_le(m.index, std::span(b).subspan(1, 2));
      b[3] = m.sub_index;
      write_le(m.abort_code, std::span(b).subspan(4, 4));
      break;
  }
  b[0] = byte0;
  return make_can_frame(cob, b);
}

SdoMessage decode_sdo(const CanFrame& frame, bool request) noexcept {
  SdoMessage m;
  m.error = check_classic(frame, 8, 8);
  if (m.error != Malformed::none) return m;
  const CobId cob = classify_cob_id(frame.identifier());
  if (cob.function != (request ? FunctionCode::sdo_request : FunctionCode::sdo_response)) {
    m.error = Malformed::wrong_identifier;
    return m;
  }
  const std::uint8_t byte0 = frame.data[0];
  const std::uint8_t cs = static_cast<std::uint8_t>(byte0 >> 5U);
  const auto* table = request ? kCcs : kScs;
  int service = -1;
  for (int i = 0; i < 5; ++i) {
    if (table[i] == cs) service = i;
  }
  if (service < 0) {
    m.error = Malformed::bad_sdo_command;  // 5/6 = block transfer, 7 = reserved
    return m;
  }
  m.service = static_cast<SdoService>(service);
  const auto p = frame.payload();
  switch (m.service) {
    case SdoService::initiate_download:
    case SdoService::initiate_upload: {
      m.index = static_cast<std::uint16_t>(read_le(p.subspan(1, 2)));
      m.sub_index = p[3];
      const bool with_data = (m.service == SdoService::initiate_download) == request;
      if (!with_data) break;
      m.expedited = (byte0 & 0x02U) != 0;
      m.size_indicated = (byte0 & 0x01U) != 0;
      if (m.expedited) {
        // Without the size bit the whole 4 bytes are data of unspecified length.
        m.data_length = m.size_indicated ? static_cast<std::uint8_t>(4U - ((byte0 >> 2U) & 0x03U))
                                         : std::uint8_t{4};
        m.size = m.data_length;
        std::copy_n(p.begin() + 4, m.data_length, m.data.begin());
      } else {
        if ((byte0 & 0x0CU) != 0) m.error = Malformed::bad_sdo_size;
        if (m.size_indicated) m.size = read_le(p.subspan(4, 4));
      }
      break;
    }
    case SdoService::download_segment:
    case SdoService::upload_segment: {
      m.toggle = (byte0 & 0x10U) != 0;
      const bool with_data = (m.service == SdoService::download_segment) == request;
      if (!with_data) break;
      m.last = (byte0 & 0x01U) != 0;
      m.data_length = static_cast<std::uint8_t>(kSdoSegmentBytes - ((byte0 >> 1U) & 0x07U));
      if (m.data_length == 0) m.error = Malformed::bad_sdo_size;  // n = 7 is not allowed
      std::copy_n(p.begin() + 1, m.data_length, m.data.begin());
      break;
    }
    case SdoService::abort:
      m.index = static_cast<std::uint16_t>(read_le(p.subspan(1, 2)));
      m.sub_index = p[3];
      m.abort_code = read_le(p.subspan(4, 4));
      break;
  }
  return m;
}
}  // namespace

CanFrame encode_sdo_request(int node, const SdoMessage& m) noexcept {
  return encode_sdo(cob_sdo_request(node), m, true);
}
CanFrame encode_sdo_response(int node, const SdoMessage& m) noexcept {
  return encode_sdo(cob_sdo_response(node), m, false);
}
SdoMessage decode_sdo_request(const CanFrame& frame) noexcept {
  return decode_sdo(frame, true);
}
SdoMessage decode_sdo_response(const CanFrame& frame) noexcept {
  return decode_sdo(frame, false);
}

std::string_view sdo_abort_text(std::uint32_t code) noexcept {
  switch (code) {
    case 0x05030000:
      return "toggle bit not alternated";
    case 0x05040000:
      return "SDO protocol timed out";
    case 0x05040001:
      return "client/server command specifier not valid or unknown";
    case 0x05040002:
      return "invalid block size";
    case 0x05040003:
      return "invalid sequence number";
    case 0x05040004:
      return "CRC error";
    case 0x05040005:
      return "out of memory";
    case 0x06010000:
      return "unsupported access to an object";
    case 0x06010001:
      return "attempt to read a write only object";
    case 0x06010002:
      return "attempt to write a read only object";
    case 0x06020000:
      return "object does not exist in the object dictionary";
    case 0x06040041:
      return "object cannot be mapped to the PDO";
    case 0x06040042:
      return "the number and length of the objects to be mapped would exceed PDO length";
    case 0x06040043:
      return "general parameter incompatibility reason";
    case 0x06040047:
      return "general internal incompatibility in the device";
    case 0x06060000:
      return "access failed due to a hardware error";
    case 0x06070010:
      return "data type does not match, length of service parameter does not match";
    case 0x06070012:
      return "data type does not match, length of service parameter too high";
    case 0x06070013:
      return "data type does not match, length of service parameter too low";
    case 0x06090011:
      return "sub-index does not exist";
    case 0x06090030:
      return "invalid value for parameter (download only)";
    case 0x06090031:
      return "value of parameter written too high (download only)";
    case 0x06090032:
      return "value of parameter written too low (download only)";
    case 0x06090036:
      return "maximum value is less than minimum value";
    case 0x060A0023:
      return "resource not available: SDO connection";
    case 0x08000000:
      return "general error";
    case 0x08000020:
      return "data cannot be transferred or stored to the application";
    case 0x08000021:
      return "data cannot be transferred or stored to the application because of local control";
    case 0x08000022:
      return "data cannot be transferred or stored to the application because of the present "
             "device state";
    case 0x08000023:
      return "object dictionary dynamic generation fails or no object dictionary is present";
    case 0x08000024:
      return "no data available";
    default:
      return "unknown abort code";
  }
}

// ---- SDO client ----------------------------------------------------------------------------
std::string_view to_string(SdoTransferState s) noexcept {
  switch (s) {
    case SdoTransferState::idle:
      return "idle";
    case SdoTransferState::busy:
      return "busy";
    case SdoTransferState::done:
      return "done";
    case SdoTransferState::aborted:
      return "aborted";
    case SdoTransferState::timed_out:
      return "timed out";
  }
  return "unknown";
}

bool SdoClient::start_download(std::uint16_t index, std::uint8_t sub,
                               std::span<const std::uint8_t> data) noexcept {
  if (state_ == SdoTransferState::busy || data.empty() || data.size() > buffer_.size()) {
    return false;
  }
  reset();
  index_ = index;
  sub_ = sub;
  std::copy(data.begin(), data.end(), buffer_.begin());
  length_ = data.size();
  state_ = SdoTransferState::busy;
  ++counters_.transfers;
  step_ = Step::download_initiate;
  if (length_ <= kSdoExpeditedBytes) {
    queue(sdo_initiate_download_expedited(index, sub, data), 0);
  } else {
    queue(sdo_initiate_download_segmented(index, sub, static_cast<std::uint32_t>(length_)), 0);
  }
  return true;
}

bool SdoClient::start_upload(std::uint16_t index, std::uint8_t sub, bool truncate) noexcept {
  if (state_ == SdoTransferState::busy) return false;
  reset();
  truncate_ = truncate;
  index_ = index;
  sub_ = sub;
  state_ = SdoTransferState::busy;
  ++counters_.transfers;
  step_ = Step::upload_initiate;
  queue(sdo_initiate_upload(index, sub), 0);
  return true;
}

void SdoClient::reset() noexcept {
  state_ = SdoTransferState::idle;
  step_ = Step::none;
  toggle_ = false;
  segment_last_ = false;
  length_ = 0;
  offset_ = 0;
  expected_ = 0;
  received_ = 0;
  size_indicated_ = false;
  truncate_ = false;
  truncated_ = false;
  has_pending_ = false;
  started_ = false;
  abort_code_ = 0;
  aborted_by_server_ = false;
}

void SdoClient::queue(const SdoMessage& m, std::int64_t /*now_ns*/) noexcept {
  pending_ = encode_sdo_request(node_, m);
  has_pending_ = true;
  started_ = false;  // the timeout runs from the moment the request is on the bus
}

void SdoClient::fail(std::uint32_t code) noexcept {
  abort_code_ = code;
  aborted_by_server_ = false;
  ++counters_.aborts_sent;
  queue(sdo_abort(index_, sub_, code), 0);
  state_ =
      code == sdo_abort_code::kTimeout ? SdoTransferState::timed_out : SdoTransferState::aborted;
  step_ = Step::none;
}

void SdoClient::next_download_segment() noexcept {
  const std::size_t n = std::min<std::size_t>(length_ - offset_, kSdoSegmentBytes);
  segment_last_ = offset_ + n == length_;
  queue(sdo_segment(SdoService::download_segment, toggle_,
                    std::span<const std::uint8_t>(buffer_).subspan(offset_, n), segment_last_),
        0);
  offset_ += n;
  step_ = Step::download_segment;
}

void SdoClient::on_response(const CanFrame& frame, std::int64_t now_ns) noexcept {
  const SdoMessage m = decode_sdo_response(frame);
  if (m.error != Malformed::none) {
    ++counters_.malformed;
    return;
  }
  if (state_ != SdoTransferState::busy || has_pending_) {
    // No request of ours is outstanding (a late answer after a timeout, or another client).
    ++counters_.unexpected;
    return;
  }
  deadline_ns_ = now_ns + timeout_ns_;
  if (m.service == SdoService::abort) {
    if (m.index != index_ || m.sub_index != sub_) {
      ++counters_.unexpected;
      return;
    }
    ++counters_.aborts_received;
    abort_code_ = m.abort_code;
    aborted_by_server_ = true;
    state_ = SdoTransferState::aborted;
    step_ = Step::none;
    return;
  }
  switch (step_) {
    case Step::download_initiate:
      if (m.service != SdoService::initiate_download || m.index != index_ || m.sub_index != sub_) {
        fail(sdo_abort_code::kBadCommand);
        return;
      }
      if (length_ <= kSdoExpeditedBytes) {
        state_ = SdoTransferState::done;
        step_ = Step::none;
      } else {
        next_download_segment();
      }
      return;
    case Step::download_segment:
      if (m.service != SdoService::download_segment) {
        fail(sdo_abort_code::kBadCommand);
        return;
      }
      if (m.toggle != toggle_) {
        fail(sdo_abort_code::kToggleBit);
        return;
      }
      toggle_ = !toggle_;
      if (segment_last_) {
        state_ = SdoTransferState::done;
        step_ = Step::none;
      } else {
        next_download_segment();
      }
      return;
    case Step::upload_initiate:
      if (m.service != SdoService::initiate_upload || m.index != index_ || m.sub_index != sub_) {
        fail(sdo_abort_code::kBadCommand);
        return;
      }
      size_indicated_ = m.size_indicated;
      if (m.expedited) {
        std::copy_n(m.data.begin(), m.data_length, buffer_.begin());
        length_ = m.data_length;
        state_ = SdoTransferState::done;
        step_ = Step::none;
        return;
      }
      expected_ = m.size_indicated ? m.size : 0;
      if (expected_ > buffer_.size() && !truncate_) {
        fail(sdo_abort_code::kOutOfMemory);
        return;
      }
      length_ = 0;
      received_ = 0;
      toggle_ = false;
      queue(sdo_segment(SdoService::upload_segment, toggle_, {}, false), now_ns);
      step_ = Step::upload_segment;
      return;
    case Step::upload_segment: {
      if (m.service != SdoService::upload_segment) {
        fail(sdo_abort_code::kBadCommand);
        return;
      }
      if (m.toggle != toggle_) {
        fail(sdo_abort_code::kToggleBit);
        return;
      }
      if (length_ + m.data_length > buffer_.size() && !truncate_) {
        fail(sdo_abort_code::kOutOfMemory);
        return;
      }
      {
        const std::size_t kept = std::min<std::size_t>(m.data_length, buffer_.size() - length_);
        std::copy_n(m.data.begin(), kept, buffer_.begin() + static_cast<long>(length_));
        length_ += kept;
        received_ += m.data_length;
        if (kept < m.data_length) truncated_ = true;
      }
      toggle_ = !toggle_;
      if (m.last) {
        if (expected_ != 0 && received_ != expected_) {
          fail(sdo_abort_code::kLengthMismatch);
          return;
        }
        state_ = SdoTransferState::done;
        step_ = Step::none;
      } else {
        queue(sdo_segment(SdoService::upload_segment, toggle_, {}, false), now_ns);
      }
      return;
    }
    case Step::none:
      ++counters_.unexpected;
      return;
  }
}

void SdoClient::on_cycle(std::int64_t now_ns, CanPort& tx) noexcept {
  if (has_pending_) {
    const CanIo io = tx.send(pending_);
    if (io == CanIo::ok) {
      has_pending_ = false;
      started_ = true;
      deadline_ns_ = now_ns + timeout_ns_;
    } else {
      ++counters_.tx_retries;
    }
    return;
  }
  if (state_ == SdoTransferState::busy && started_ && now_ns > deadline_ns_) {
    ++counters_.timeouts;
    fail(sdo_abort_code::kTimeout);
    const CanIo io = tx.send(pending_);  // best effort: tell the server the transfer is dead
    if (io == CanIo::ok) has_pending_ = false;
  }
}

}  // namespace teleassist::drivers::canopen
