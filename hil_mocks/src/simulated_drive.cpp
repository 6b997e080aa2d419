#include "teleassist/hil_mocks/simulated_drive.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>

namespace teleassist::hil_mocks {

namespace co = drivers::canopen;
namespace ab = drivers::canopen::sdo_abort_code;
namespace c402 = drivers::cia402;
using drivers::CanFrame;
using drivers::CanIo;

namespace {
constexpr std::uint16_t kRpdoComm = 0x1400;
constexpr std::uint16_t kRpdoMap = 0x1600;
constexpr std::uint16_t kTpdoComm = 0x1800;
constexpr std::uint16_t kTpdoMap = 0x1A00;
constexpr std::uint32_t kDeviceType = 0x00020192;  // CiA 402, servo drive (type 2)

bool pdo_valid(std::uint32_t cob) noexcept {
  return (cob & co::kPdoCobIdInvalid) == 0;
}
}  // namespace

SimulatedDrive::SimulatedDrive(const SimulatedDriveParameters& parameters) : params_(parameters) {
  const auto& p = params_;
  if (p.node_id < co::kMinNodeId || p.node_id > co::kMaxNodeId) {
    throw std::invalid_argument("SimulatedDrive: node_id outside 1–127");
  }
  if (!(p.counts_per_unit > 0.0) || !(p.natural_frequency_hz > 0.0) || !(p.damping_ratio > 0.0) ||
      !(p.max_velocity > 0.0) || !(p.min_position < p.max_position) ||
      !(p.quick_stop_deceleration > 0.0) || !(p.fault_reaction_s >= 0.0)) {
    throw std::invalid_argument("SimulatedDrive: parameters out of range");
  }
  if (p.device_name.size() > kMaxDeviceNameBytes) {
    throw std::invalid_argument("SimulatedDrive: device_name longer than 255 bytes");
  }
  if (p.follow_delay_syncs < 0 || p.follow_delay_syncs > 1000) {
    throw std::invalid_argument("SimulatedDrive: follow_delay_syncs outside [0, 1000]");
  }
  if (p.heartbeat_consumer_node < 0 || p.heartbeat_consumer_node > co::kMaxNodeId ||
      p.heartbeat_consumer_ms < 0 || p.heartbeat_consumer_ms > 0xFFFF ||
      p.abort_connection_option < 0 || p.abort_connection_option > 3) {
    throw std::invalid_argument(
        "SimulatedDrive: heartbeat_consumer_node outside [0, 127], heartbeat_consumer_ms outside "
        "[0, 65535] or abort_connection_option outside [0, 3]");
  }
  build_dictionary();
  position_ = std::clamp(p.initial_position, p.min_position, p.max_position);
  hold_position_ = position_;
}

void SimulatedDrive::add(std::uint16_t index, std::uint8_t sub, Type type, Access access,
                         std::uint32_t value, bool mappable) {
  if (od_size_ == kMaxEntries) throw std::logic_error("SimulatedDrive: dictionary full");
  od_[od_size_++] = {index, sub, type, access, mappable, value, value};
  // Appended at the end of its probe sequence: a lookup meets the first entry of an
  // (index, sub) first, as the linear search did.
  std::size_t slot = lookup_slot(index, sub);
  while (od_lookup_[slot] != 0) slot = (slot + 1) & (kLookupSlots - 1);
  od_lookup_[slot] = static_cast<std::uint8_t>(od_size_);
}

std::size_t SimulatedDrive::lookup_slot(std::uint16_t index, std::uint8_t sub) noexcept {
  // Fibonacci hashing of the 24-bit key (Knuth, TAOCP vol. 3 §6.4): the top bits of key × 2³²/φ.
  const std::uint32_t key = (static_cast<std::uint32_t>(index) << 8U) | sub;
  constexpr int kSlotBits = std::countr_zero(kLookupSlots);
  return static_cast<std::size_t>((key * 2654435769U) >> (32 - kSlotBits));
}

void SimulatedDrive::build_dictionary() {
  const int n = params_.node_id;
  add(0x1000, 0, Type::u32, Access::constant, kDeviceType);
  add(0x1001, 0, Type::u8, Access::ro, 0);
  add(0x1008, 0, Type::visible_string, Access::constant, 0);
  add(0x1016, 0, Type::u8, Access::constant, 1);
  add(0x1016, 1, Type::u32, Access::rw,
      (static_cast<std::uint32_t>(
           static_cast<std::uint32_t>(params_.heartbeat_consumer_node & 0x7F))
       << 16U) |
          static_cast<std::uint32_t>(params_.heartbeat_consumer_ms & 0xFFFF));
  add(0x1017, 0, Type::u16, Access::rw, 0);
  add(0x1018, 0, Type::u8, Access::constant, 4);
  add(0x1018, 1, Type::u32, Access::constant, params_.vendor_id);
  add(0x1018, 2, Type::u32, Access::constant, params_.product_code);
  add(0x1018, 3, Type::u32, Access::constant, params_.revision_number);
  add(0x1018, 4, Type::u32, Access::constant, params_.serial_number);
  for (int k = 1; k <= co::kPdoCount; ++k) {
    const auto off = static_cast<std::uint16_t>(k - 1);
    add(static_cast<std::uint16_t>(kRpdoComm + off), 0, Type::u8, Access::constant, 2);
    add(static_cast<std::uint16_t>(kRpdoComm + off), 1, Type::u32, Access::rw, co::cob_rpdo(k, n));
    add(static_cast<std::uint16_t>(kRpdoComm + off), 2, Type::u8, Access::rw, 255);
    add(static_cast<std::uint16_t>(kTpdoComm + off), 0, Type::u8, Access::constant, 2);
    add(static_cast<std::uint16_t>(kTpdoComm + off), 1, Type::u32, Access::rw, co::cob_tpdo(k, n));
    add(static_cast<std::uint16_t>(kTpdoComm + off), 2, Type::u8, Access::rw, 255);
    // CiA 402 default mapping: RPDO1 = controlword, TPDO1 = statusword, the others empty.
    const co::PdoMapEntry rx{c402::kControlword, 0, 16};
    const co::PdoMapEntry tx{c402::kStatusword, 0, 16};
    add(static_cast<std::uint16_t>(kRpdoMap + off), 0, Type::u8, Access::rw, k == 1 ? 1U : 0U);
    add(static_cast<std::uint16_t>(kTpdoMap + off), 0, Type::u8, Access::rw, k == 1 ? 1U : 0U);
    for (std::uint8_t s = 1; s <= co::kMaxPdoEntries; ++s) {
      add(static_cast<std::uint16_t>(kRpdoMap + off), s, Type::u32, Access::rw,
          k == 1 && s == 1 ? rx.encoded() : 0U);
      add(static_cast<std::uint16_t>(kTpdoMap + off), s, Type::u32, Access::rw,
          k == 1 && s == 1 ? tx.encoded() : 0U);
    }
  }
  add(c402::kErrorCode, 0, Type::u16, Access::ro, 0, true);
  add(c402::kControlword, 0, Type::u16, Access::rw, 0, true);
  add(c402::kStatusword, 0, Type::u16, Access::ro, 0, true);
  add(c402::kModesOfOperation, 0, Type::i8, Access::rw, 0, true);
  add(c402::kModesOfOperationDisplay, 0, Type::i8, Access::ro, 0, true);
  add(c402::kPositionActual, 0, Type::i32, Access::ro, 0, true);
  add(c402::kVelocityActual, 0, Type::i32, Access::ro, 0, true);
  add(c402::kTargetPosition, 0, Type::i32, Access::rw, 0, true);
  add(0x6007, 0, Type::u16, Access::rw,
      static_cast<std::uint16_t>(static_cast<std::int16_t>(params_.abort_connection_option)));
  add(c402::kInterpolationTimePeriod, 0, Type::u8, Access::constant, 2);
  add(c402::kInterpolationTimePeriod, 1, Type::u8, Access::rw, 1);
  add(c402::kInterpolationTimePeriod, 2, Type::i8, Access::rw,
      static_cast<std::uint8_t>(std::int8_t{-3}));
}

SimulatedDrive::Entry* SimulatedDrive::find(std::uint16_t index, std::uint8_t sub) noexcept {
  return const_cast<Entry*>(std::as_const(*this).find(index, sub));
}
const SimulatedDrive::Entry* SimulatedDrive::find(std::uint16_t index,
                                                  std::uint8_t sub) const noexcept {
  for (std::size_t slot = lookup_slot(index, sub); od_lookup_[slot] != 0;
       slot = (slot + 1) & (kLookupSlots - 1)) {
    const Entry& e = od_[od_lookup_[slot] - 1U];
    if (e.index == index && e.sub == sub) return &e;
  }
  return nullptr;
}
bool SimulatedDrive::index_exists(std::uint16_t index) const noexcept {
  for (std::size_t i = 0; i < od_size_; ++i) {
    if (od_[i].index == index) return true;
  }
  return false;
}
std::uint32_t SimulatedDrive::get(std::uint16_t index, std::uint8_t sub) const noexcept {
  const Entry* e = find(index, sub);
  return e == nullptr ? 0U : e->value;
}
void SimulatedDrive::set(std::uint16_t index, std::uint8_t sub, std::uint32_t value) noexcept {
  Entry* e = find(index, sub);
  if (e != nullptr) e->value = value;
}

namespace {
std::size_t type_size(int type) noexcept {
  switch (type) {
    case 0:
    case 1:
      return 1;
    case 2:
      return 2;
    case 3:
    case 4:
      return 4;
    default:
      return 0;
  }
}
}  // namespace

std::uint32_t SimulatedDrive::od_read(std::uint16_t index, std::uint8_t sub,
                                      std::span<std::uint8_t> out,
                                      std::size_t& length) const noexcept {
  length = 0;
  const Entry* e = find(index, sub);
  if (e == nullptr) return index_exists(index) ? ab::kNoSubIndex : ab::kNoObject;
  if (e->type == Type::visible_string) {
    const std::size_t n = std::min(out.size(), params_.device_name.size());
    std::copy_n(params_.device_name.begin(), n, out.begin());
    length = n;
    return 0;
  }
  const std::size_t size = type_size(static_cast<int>(e->type));
  if (out.size() < size) return ab::kOutOfMemory;
  co::write_le(e->value, out.first(size));
  length = size;
  return 0;
}

std::uint32_t SimulatedDrive::check_mapping(std::uint16_t map_index, int count) const noexcept {
  const bool receive = map_index < kTpdoMap;
  int bits = 0;
  for (int i = 1; i <= count; ++i) {
    const auto entry = co::PdoMapEntry::decode(get(map_index, static_cast<std::uint8_t>(i)));
    const Entry* obj = find(entry.index, entry.sub_index);
    if (obj == nullptr) return ab::kNoObject;
    if (!obj->mappable || entry.bits != 8 * type_size(static_cast<int>(obj->type)) ||
        (receive && obj->access != Access::rw)) {
      return ab::kCannotMap;
    }
    bits += entry.bits;
  }
  return bits > 64 ? ab::kPdoLength : 0U;
}

std::uint32_t SimulatedDrive::od_write(std::uint16_t index, std::uint8_t sub,
                                       std::span<const std::uint8_t> data,
                                       bool size_known) noexcept {
  Entry* e = find(index, sub);
  if (e == nullptr) return index_exists(index) ? ab::kNoSubIndex : ab::kNoObject;
  if (e->access != Access::rw) return ab::kReadOnly;
  const std::size_t size = type_size(static_cast<int>(e->type));
  if (size == 0) return ab::kUnsupportedAccess;
  if (size_known && data.size() > size) return ab::kLengthTooHigh;
  if (data.size() < size) return ab::kLengthTooLow;
  const std::uint32_t value = co::read_le(data.first(size));

  const bool rpdo_comm = index >= kRpdoComm && index < kRpdoComm + co::kPdoCount;
  const bool tpdo_comm = index >= kTpdoComm && index < kTpdoComm + co::kPdoCount;
  const bool rpdo_map = index >= kRpdoMap && index < kRpdoMap + co::kPdoCount;
  const bool tpdo_map = index >= kTpdoMap && index < kTpdoMap + co::kPdoCount;
  if (rpdo_comm || tpdo_comm) {
    if (sub == 1) {
      if ((value & 0x20000000U) != 0) return ab::kValueRange;  // 29-bit COB-IDs not supported
      // CiA 301: the COB-ID of an existing PDO may not change; make it invalid first.
      if (pdo_valid(e->value) && pdo_valid(value) && (value & 0x7FFU) != (e->value & 0x7FFU)) {
        return ab::kValueRange;
      }
      if (pdo_valid(value)) {
        const int k = (index & 0x3) + 1;
        tpdo_sync_count_[static_cast<std::size_t>(k - 1)] = 0;
        tpdo_sent_once_[static_cast<std::size_t>(k - 1)] = false;
      }
    } else if (sub == 2) {
      const bool ok = value <= 240 || value >= 254 || (tpdo_comm && value >= 252);
      if (!ok) return ab::kValueRange;
    }
  } else if (rpdo_map || tpdo_map) {
    const std::uint16_t comm =
        static_cast<std::uint16_t>((rpdo_map ? kRpdoComm : kTpdoComm) + (index & 0x3));
    // As CANopenNode: the mapping of an existing PDO, or its entries while sub-index 0 ≠ 0,
    // cannot be changed (CiA 301 §7.5.2.36 steps 1–2 come first).
    if (pdo_valid(get(comm, 1))) return ab::kUnsupportedAccess;
    if (sub == 0) {
      if (value > co::kMaxPdoEntries) return ab::kValueTooHigh;
      const std::uint32_t code = check_mapping(index, static_cast<int>(value));
      if (code != 0) return code;
    } else {
      if (get(index, 0) != 0) return ab::kUnsupportedAccess;
      if (value != 0) {
        const auto entry = co::PdoMapEntry::decode(value);
        const Entry* obj = find(entry.index, entry.sub_index);
        if (obj == nullptr) return ab::kNoObject;
        if (!obj->mappable || entry.bits != 8 * type_size(static_cast<int>(obj->type)) ||
            (rpdo_map && obj->access != Access::rw)) {
          return ab::kCannotMap;
        }
      }
    }
  } else if (index == c402::kModesOfOperation) {
    // Only cyclic synchronous position is implemented.
    if (static_cast<std::int8_t>(value & 0xFFU) != c402::kModeCyclicSynchronousPosition) {
      return ab::kValueRange;
    }
    set(c402::kModesOfOperationDisplay, 0, value);
  } else if (index == 0x1017) {
    next_heartbeat_ns_ = last_now_ns_ + static_cast<std::int64_t>(value) * 1000000;
  }
  e->value = value;
  if (index == c402::kControlword) apply_controlword(static_cast<std::uint16_t>(value));
  return 0;
}

// ---- NMT -----------------------------------------------------------------------------------
void SimulatedDrive::reset_communication() noexcept {
  for (std::size_t i = 0; i < od_size_; ++i) {
    if (od_[i].index < 0x2000) od_[i].value = od_[i].reset_value;
  }
  rpdo_pending_.fill(false);
  tpdo_sync_count_.fill(0);
  tpdo_sent_once_.fill(false);
  sdo_step_ = SdoStep::idle;
}

void SimulatedDrive::reset_application() noexcept {
  for (std::size_t i = 0; i < od_size_; ++i) {
    if (od_[i].index >= 0x2000) od_[i].value = od_[i].reset_value;
  }
  state_ = c402::State::not_ready_to_switch_on;
  fault_pending_ = false;
  fault_persistent_ = false;
  velocity_ = 0.0;
  hold_position_ = position_;
  last_controlword_ = 0;
}

void SimulatedDrive::boot() noexcept {
  booted_ = true;
  nmt_ = co::NmtState::pre_operational;
  // Self-test done: not ready to switch on → switch on disabled (CiA 402 transition 1).
  if (state_ == c402::State::not_ready_to_switch_on) state_ = c402::State::switch_on_disabled;
  update_statusword();
  send(co::encode_heartbeat(params_.node_id, co::NmtState::boot_up));
  ++counters_.heartbeats;
  next_heartbeat_ns_ = last_now_ns_ + static_cast<std::int64_t>(heartbeat_ms()) * 1000000;
}

void SimulatedDrive::power_cycle() noexcept {
  reset_application();
  reset_communication();
  booted_ = false;
  nmt_ = co::NmtState::boot_up;
  tx_count_ = 0;
}

void SimulatedDrive::on_nmt(const CanFrame& frame) noexcept {
  const co::NmtMessage m = co::decode_nmt(frame);
  if (m.error != co::Malformed::none) {
    ++counters_.malformed_received;
    return;
  }
  if (m.node != 0 && m.node != params_.node_id) return;
  switch (m.command) {
    case co::NmtCommand::start:
      nmt_ = co::NmtState::operational;
      break;
    case co::NmtCommand::stop:
      nmt_ = co::NmtState::stopped;
      break;
    case co::NmtCommand::enter_pre_operational:
      nmt_ = co::NmtState::pre_operational;
      break;
    case co::NmtCommand::reset_node:
      reset_application();
      reset_communication();
      booted_ = false;
      break;
    case co::NmtCommand::reset_communication:
      reset_communication();
      booted_ = false;
      break;
  }
}

// ---- Frames ---------------------------------------------------------------------------------
bool SimulatedDrive::accepts(const CanFrame& frame) const noexcept {
  if (frame.extended() || frame.error()) return false;
  const std::uint32_t id = frame.identifier();
  if (id == co::kCobNmt || id == co::kCobSync) return true;
  if (id == co::cob_sdo_request(params_.node_id)) return true;
  if (consumer_time_ns() > 0 && id == co::cob_heartbeat(consumed_node())) return true;
  for (int k = 1; k <= co::kPdoCount; ++k) {
    const std::uint32_t cob = get(static_cast<std::uint16_t>(kRpdoComm + k - 1), 1);
    if (pdo_valid(cob) && (cob & 0x7FFU) == id) return true;
    if (id == co::cob_rpdo(k, params_.node_id)) return true;
  }
  return false;
}

void SimulatedDrive::on_frame(const CanFrame& frame, std::int64_t now_ns) noexcept {
  const std::uint32_t id = frame.identifier();
  if (id == co::kCobNmt) {
    on_nmt(frame);
    return;
  }
  if (consumer_time_ns() > 0 && id == co::cob_heartbeat(consumed_node())) {
    // CiA 301 §7.2.8.3.2.2: monitoring starts with the first heartbeat received.
    if (co::decode_heartbeat(frame).error == co::Malformed::none) {
      consumer_armed_ = true;
      consumer_last_ns_ = now_ns;
    }
    return;
  }
  if (!booted_ || nmt_ == co::NmtState::stopped) return;  // only NMT while initialising/stopped
  if (id == co::kCobSync) {
    if (co::decode_sync(frame).error != co::Malformed::none) {
      ++counters_.malformed_received;
      send(co::encode_emcy(params_.node_id, 0x8240, 0x11));  // unexpected SYNC data length
      return;
    }
    on_sync();
    return;
  }
  if (id == co::cob_sdo_request(params_.node_id)) {
    on_sdo(frame);
    return;
  }
  for (int k = 1; k <= co::kPdoCount; ++k) {
    const std::uint32_t cob = get(static_cast<std::uint16_t>(kRpdoComm + k - 1), 1);
    if (pdo_valid(cob) && (cob & 0x7FFU) == id) {
      on_rpdo(k, frame);
      return;
    }
  }
  // A predefined RPDO identifier whose PDO is disabled: ignored like a real drive does.
}

void SimulatedDrive::send(const CanFrame& frame) noexcept {
  if (tx_count_ == tx_.size()) {
    ++counters_.tx_dropped;
    return;
  }
  tx_[tx_count_++] = frame;
}

// ---- SDO server -----------------------------------------------------------------------------
void SimulatedDrive::sdo_abort(std::uint16_t index, std::uint8_t sub, std::uint32_t code) noexcept {
  ++counters_.sdo_aborts;
  sdo_step_ = SdoStep::idle;
  send(co::encode_sdo_response(params_.node_id, co::sdo_abort(index, sub, code)));
}

void SimulatedDrive::on_sdo(const CanFrame& frame) noexcept {
  const int n = params_.node_id;
  const co::SdoMessage m = co::decode_sdo_request(frame);
  if (m.error != co::Malformed::none) {
    ++counters_.malformed_received;
    if (m.error == co::Malformed::bad_sdo_command) {
      sdo_abort(static_cast<std::uint16_t>(co::read_le(frame.payload().subspan(1, 2))),
                frame.data[3], ab::kBadCommand);
    }
    return;
  }
  ++counters_.sdo_requests;
  switch (m.service) {
    case co::SdoService::abort:
      sdo_step_ = SdoStep::idle;
      return;
    case co::SdoService::initiate_download: {
      sdo_step_ = SdoStep::idle;
      if (m.expedited) {
        const std::uint32_t code = od_write(
            m.index, m.sub_index, std::span(m.data).first(m.data_length), m.size_indicated);
        if (code != 0) {
          sdo_abort(m.index, m.sub_index, code);
        } else {
          send(
              co::encode_sdo_response(n, co::sdo_initiate_download_response(m.index, m.sub_index)));
        }
        return;
      }
      const Entry* e = find(m.index, m.sub_index);
      if (e == nullptr) {
        sdo_abort(m.index, m.sub_index, index_exists(m.index) ? ab::kNoSubIndex : ab::kNoObject);
        return;
      }
      if (e->access != Access::rw) {
        sdo_abort(m.index, m.sub_index, ab::kReadOnly);
        return;
      }
      if (m.size_indicated && m.size > kMaxSdoData) {
        sdo_abort(m.index, m.sub_index, ab::kOutOfMemory);
        return;
      }
      sdo_step_ = SdoStep::download;
      sdo_index_ = m.index;
      sdo_sub_ = m.sub_index;
      sdo_toggle_ = false;
      sdo_length_ = 0;
      sdo_expected_ = m.size_indicated ? m.size : 0;
      send(co::encode_sdo_response(n, co::sdo_initiate_download_response(m.index, m.sub_index)));
      return;
    }
    case co::SdoService::download_segment: {
      if (sdo_step_ != SdoStep::download) {
        sdo_abort(sdo_index_, sdo_sub_, ab::kBadCommand);
        return;
      }
      if (m.toggle != sdo_toggle_) {
        sdo_abort(sdo_index_, sdo_sub_, ab::kToggleBit);
        return;
      }
      if (sdo_length_ + m.data_length > kMaxSdoData) {
        sdo_abort(sdo_index_, sdo_sub_, ab::kOutOfMemory);
        return;
      }
      std::copy_n(m.data.begin(), m.data_length,
                  sdo_buffer_.begin() + static_cast<std::ptrdiff_t>(sdo_length_));
      sdo_length_ += m.data_length;
      if (m.last) {
        if (sdo_expected_ != 0 && sdo_length_ != sdo_expected_) {
          sdo_abort(sdo_index_, sdo_sub_, ab::kLengthMismatch);
          return;
        }
        const std::uint32_t code =
            od_write(sdo_index_, sdo_sub_, std::span(sdo_buffer_).first(sdo_length_), true);
        if (code != 0) {
          sdo_abort(sdo_index_, sdo_sub_, code);
          return;
        }
        sdo_step_ = SdoStep::idle;
      }
      send(co::encode_sdo_response(
          n, co::sdo_segment(co::SdoService::download_segment, sdo_toggle_, {}, false)));
      sdo_toggle_ = !sdo_toggle_;
      return;
    }
    case co::SdoService::initiate_upload: {
      sdo_step_ = SdoStep::idle;
      std::size_t length = 0;
      const std::uint32_t code = od_read(m.index, m.sub_index, sdo_buffer_, length);
      if (code != 0) {
        sdo_abort(m.index, m.sub_index, code);
        return;
      }
      co::SdoMessage response = co::sdo_initiate_upload_response(
          m.index, m.sub_index, std::span(sdo_buffer_).first(length),
          static_cast<std::uint32_t>(length));
      if (response.expedited && !params_.expedited_size_indicated) {
        // CiA 301 §7.2.4.3.6: e = 1, s = 0, the 4 data bytes carry the value, zero-padded.
        response.size_indicated = false;
        response.data_length = static_cast<std::uint8_t>(co::kSdoExpeditedBytes);
      }
      send(co::encode_sdo_response(n, response));
      if (length > co::kSdoExpeditedBytes) {
        sdo_step_ = SdoStep::upload;
        sdo_index_ = m.index;
        sdo_sub_ = m.sub_index;
        sdo_toggle_ = false;
        sdo_length_ = length;
        sdo_offset_ = 0;
      }
      return;
    }
    case co::SdoService::upload_segment: {
      if (sdo_step_ != SdoStep::upload) {
        sdo_abort(sdo_index_, sdo_sub_, ab::kBadCommand);
        return;
      }
      if (m.toggle != sdo_toggle_) {
        sdo_abort(sdo_index_, sdo_sub_, ab::kToggleBit);
        return;
      }
      const std::size_t count =
          std::min<std::size_t>(sdo_length_ - sdo_offset_, co::kSdoSegmentBytes);
      const bool last = sdo_offset_ + count == sdo_length_;
      send(co::encode_sdo_response(
          n, co::sdo_segment(co::SdoService::upload_segment, sdo_toggle_,
                             std::span(sdo_buffer_).subspan(sdo_offset_, count), last)));
      sdo_offset_ += count;
      sdo_toggle_ = !sdo_toggle_;
      if (last) sdo_step_ = SdoStep::idle;
      return;
    }
  }
}

// ---- PDOs ------------------------------------------------------------------------------------
co::PdoMapping SimulatedDrive::pdo_mapping(bool transmit, int pdo) const noexcept {
  co::PdoMapping m;
  const auto map = static_cast<std::uint16_t>((transmit ? kTpdoMap : kRpdoMap) + pdo - 1);
  m.count = static_cast<int>(std::min<std::uint32_t>(get(map, 0), co::kMaxPdoEntries));
  for (int i = 0; i < m.count; ++i) {
    m.entries[static_cast<std::size_t>(i)] =
        co::PdoMapEntry::decode(get(map, static_cast<std::uint8_t>(i + 1)));
  }
  return m;
}
std::uint32_t SimulatedDrive::pdo_cob_id(bool transmit, int pdo) const noexcept {
  return get(static_cast<std::uint16_t>((transmit ? kTpdoComm : kRpdoComm) + pdo - 1), 1);
}
std::uint8_t SimulatedDrive::pdo_transmission_type(bool transmit, int pdo) const noexcept {
  return static_cast<std::uint8_t>(
      get(static_cast<std::uint16_t>((transmit ? kTpdoComm : kRpdoComm) + pdo - 1), 2));
}

void SimulatedDrive::on_rpdo(int pdo, const CanFrame& frame) noexcept {
  if (nmt_ != co::NmtState::operational) return;  // PDOs only in operational
  const co::PdoMapping m = pdo_mapping(false, pdo);
  const auto k = static_cast<std::size_t>(pdo - 1);
  if (co::check_classic(frame, 0, 8) != co::Malformed::none || frame.length != m.length_bytes()) {
    ++counters_.malformed_received;
    // CiA 301 EMCY 0x8210 (too short) / 0x8220 (too long); the PDO is not processed.
    const auto code = static_cast<std::uint16_t>(frame.length < m.length_bytes() ? 0x8210 : 0x8220);
    send(co::encode_emcy(params_.node_id, code, 0x11));
    return;
  }
  ++counters_.rpdos;
  std::copy_n(frame.data.begin(), 8, rpdo_data_[k].begin());
  if (pdo_transmission_type(false, pdo) >= 254) {
    apply_rpdo(pdo);
  } else {
    rpdo_pending_[k] = true;  // synchronous: actuated at the next SYNC
  }
}

void SimulatedDrive::apply_rpdo(int pdo) noexcept {
  const co::PdoMapping m = pdo_mapping(false, pdo);
  const auto& data = rpdo_data_[static_cast<std::size_t>(pdo - 1)];
  std::size_t offset = 0;
  for (int i = 0; i < m.count; ++i) {
    const auto& e = m.entries[static_cast<std::size_t>(i)];
    const std::size_t bytes = e.bits / 8U;
    const std::uint32_t value = co::read_le(std::span(data).subspan(offset, bytes));
    offset += bytes;
    set(e.index, e.sub_index, value);
    if (e.index == c402::kControlword) apply_controlword(static_cast<std::uint16_t>(value));
  }
}

CanFrame SimulatedDrive::tpdo_frame(int pdo) const noexcept {
  const co::PdoMapping m = pdo_mapping(true, pdo);
  std::array<std::uint8_t, 8> b{};
  std::size_t offset = 0;
  for (int i = 0; i < m.count; ++i) {
    const auto& e = m.entries[static_cast<std::size_t>(i)];
    const std::size_t bytes = e.bits / 8U;
    if (offset + bytes > b.size()) break;
    co::write_le(get(e.index, e.sub_index), std::span(b).subspan(offset, bytes));
    offset += bytes;
  }
  return drivers::make_can_frame(pdo_cob_id(true, pdo) & 0x7FFU, std::span(b).first(offset));
}

void SimulatedDrive::send_tpdo(int pdo) noexcept {
  const CanFrame f = tpdo_frame(pdo);
  send(f);
  ++counters_.tpdos;
  tpdo_last_[static_cast<std::size_t>(pdo - 1)] = f;
  tpdo_sent_once_[static_cast<std::size_t>(pdo - 1)] = true;
}

void SimulatedDrive::on_sync() noexcept {
  ++counters_.syncs;
  if (nmt_ != co::NmtState::operational) return;
  if (state_ == c402::State::operation_enabled &&
      syncs_since_enabled_ < params_.follow_delay_syncs) {
    ++syncs_since_enabled_;
    update_statusword();
  }
  for (int k = 1; k <= co::kPdoCount; ++k) {
    const auto i = static_cast<std::size_t>(k - 1);
    if (rpdo_pending_[i] && pdo_valid(pdo_cob_id(false, k))) apply_rpdo(k);
    rpdo_pending_[i] = false;
  }
  // TPDOs sample the state after the SYNC's setpoints were taken (CiA 301 synchronous window).
  for (int k = 1; k <= co::kPdoCount; ++k) {
    const auto i = static_cast<std::size_t>(k - 1);
    const std::uint8_t type = pdo_transmission_type(true, k);
    if (!pdo_valid(pdo_cob_id(true, k)) || type > 240) continue;
    if (type == 0) {  // acyclic synchronous: on SYNC when the data changed
      const CanFrame f = tpdo_frame(k);
      const auto& last = tpdo_last_[i];
      if (!tpdo_sent_once_[i] || f.length != last.length ||
          !std::equal(f.data.begin(), f.data.begin() + f.length, last.data.begin())) {
        send_tpdo(k);
      }
      continue;
    }
    if (++tpdo_sync_count_[i] >= type) {
      tpdo_sync_count_[i] = 0;
      send_tpdo(k);
    }
  }
}

// ---- CiA 402 ---------------------------------------------------------------------------------
std::uint16_t SimulatedDrive::statusword() const noexcept {
  return static_cast<std::uint16_t>(get(c402::kStatusword, 0));
}
std::uint16_t SimulatedDrive::controlword() const noexcept {
  return static_cast<std::uint16_t>(get(c402::kControlword, 0));
}
std::int32_t SimulatedDrive::position_counts() const noexcept {
  return static_cast<std::int32_t>(get(c402::kPositionActual, 0));
}
std::int32_t SimulatedDrive::target_counts() const noexcept {
  return static_cast<std::int32_t>(get(c402::kTargetPosition, 0));
}
std::int8_t SimulatedDrive::mode_of_operation() const noexcept {
  return static_cast<std::int8_t>(get(c402::kModesOfOperation, 0) & 0xFFU);
}
int SimulatedDrive::consumed_node() const noexcept {
  return static_cast<int>((get(0x1016, 1) >> 16U) & 0x7FU);
}
std::int64_t SimulatedDrive::consumer_time_ns() const noexcept {
  if (consumed_node() == 0) return 0;
  return static_cast<std::int64_t>(get(0x1016, 1) & 0xFFFFU) * 1'000'000;
}

void SimulatedDrive::check_heartbeat_consumer(std::int64_t now_ns) noexcept {
  const std::int64_t time_ns = consumer_time_ns();
  if (!consumer_armed_ || time_ns <= 0 || now_ns - consumer_last_ns_ <= time_ns) return;
  // Heartbeat event: EMCY 0x8130 (life guard / heartbeat error, CiA 301 Table 21), then the
  // 0x6007 reaction (CiA 402 §6.2.1). Re-armed by the next heartbeat.
  consumer_armed_ = false;
  ++counters_.heartbeat_losses;
  const auto option = static_cast<std::int16_t>(get(0x6007, 0) & 0xFFFFU);
  if (option == 1) {
    inject_fault(0x8130, false);  // sends the EMCY itself
    return;
  }
  set(0x1001, 0, get(0x1001, 0) | 0x11U);  // generic | communication
  send(co::encode_emcy(params_.node_id, 0x8130, static_cast<std::uint8_t>(get(0x1001, 0))));
  ++counters_.emcys;
  if (state_ == c402::State::fault || state_ == c402::State::fault_reaction_active) return;
  if (option == 2) {
    state_ = c402::State::switch_on_disabled;  // disable voltage: the motor is free
    velocity_ = 0.0;
  } else if (option == 3 && state_ == c402::State::operation_enabled) {
    state_ = c402::State::quick_stop_active;
    hold_position_ = position_;
  }
  update_statusword();
}

std::uint16_t SimulatedDrive::heartbeat_ms() const noexcept {
  return static_cast<std::uint16_t>(get(0x1017, 0));
}

void SimulatedDrive::apply_controlword(std::uint16_t controlword) noexcept {
  const std::uint16_t previous = last_controlword_;
  last_controlword_ = controlword;
  if (state_ == c402::State::fault) {
    if (c402::fault_reset_edge(previous, controlword) && !fault_persistent_) {
      state_ = c402::State::switch_on_disabled;  // transition 15
      set(c402::kErrorCode, 0, 0);
      set(0x1001, 0, 0);
      send(co::encode_emcy(params_.node_id, 0x0000, 0));  // error reset
      ++counters_.emcys;
    }
    update_statusword();
    return;
  }
  if (state_ == c402::State::fault_reaction_active ||
      state_ == c402::State::not_ready_to_switch_on) {
    return;
  }
  const c402::State next = c402::transition(state_, c402::decode_controlword(controlword));
  if (next == c402::State::quick_stop_active && state_ != next) hold_position_ = position_;
  if (next == c402::State::operation_enabled && state_ != next) {
    // CSP: the drive takes the current position as its setpoint when it is enabled and ignores
    // the target (statusword bit 12 = 0) until its position loop runs.
    velocity_ = 0.0;
    hold_position_ = position_;
    syncs_since_enabled_ = 0;
  }
  if (next != c402::State::operation_enabled) following_error_ = false;
  state_ = next;
  update_statusword();
}

void SimulatedDrive::update_statusword() noexcept {
  std::uint16_t s = c402::statusword_bits(state_);
  s |= c402::sw::kRemote;
  if (state_ != c402::State::operation_enabled) following_error_ = false;
  if (following_error_) s |= c402::sw::kFollowingError;
  if (following_target()) {
    s |= c402::sw::kFollowsCommand;
    const double target = static_cast<double>(target_counts()) / params_.counts_per_unit;
    if (target < params_.min_position || target > params_.max_position) {
      s |= c402::sw::kInternalLimitActive;
    }
    if (std::abs(target - position_) * params_.counts_per_unit < 2.0) s |= c402::sw::kTargetReached;
  }
  set(c402::kStatusword, 0, s);
}

void SimulatedDrive::inject_fault(std::uint16_t error_code, bool persistent) noexcept {
  fault_persistent_ = persistent;
  if (state_ == c402::State::fault || state_ == c402::State::fault_reaction_active) return;
  state_ = c402::State::fault_reaction_active;
  fault_pending_ = true;
  fault_reaction_end_ns_ = last_now_ns_ + static_cast<std::int64_t>(params_.fault_reaction_s * 1e9);
  std::uint8_t reg = 0x01;  // generic
  switch (error_code >> 12U) {
    case 0x2:
      reg |= 0x02;
      break;  // current
    case 0x3:
      reg |= 0x04;
      break;  // voltage
    case 0x4:
      reg |= 0x08;
      break;  // temperature
    case 0x8:
      reg |= 0x10;
      break;  // communication
    case 0xF:
      reg |= 0x80;
      break;  // manufacturer specific
    default:
      reg |= 0x20;
      break;  // device profile specific
  }
  set(c402::kErrorCode, 0, error_code);
  set(0x1001, 0, reg);
  update_statusword();
  if (booted_ && nmt_ != co::NmtState::stopped) {
    const std::array<std::uint8_t, 5> vendor{0x54, 0x41, 0x00, 0x00, 0x00};  // "TA"
    send(co::encode_emcy(params_.node_id, error_code, reg, vendor));
    ++counters_.emcys;
  }
}

bool SimulatedDrive::following_target() const noexcept {
  return state_ == c402::State::operation_enabled &&
         mode_of_operation() == c402::kModeCyclicSynchronousPosition &&
         syncs_since_enabled_ >= params_.follow_delay_syncs;
}

void SimulatedDrive::inject_following_error() noexcept {
  if (state_ != c402::State::operation_enabled) return;
  following_error_ = true;
  update_statusword();
}

void SimulatedDrive::inject_malformed(MalformedFrame kind) noexcept {
  const int n = params_.node_id;
  const std::array<std::uint8_t, 8> junk{0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC, 0xDE, 0xF0};
  const std::span<const std::uint8_t> j(junk);
  switch (kind) {
    case MalformedFrame::short_tpdo1:
      send(drivers::make_can_frame(co::cob_tpdo(1, n), j.first(3)));
      break;
    case MalformedFrame::bad_heartbeat_state:
      send(drivers::make_can_frame(co::cob_heartbeat(n), j.first(1)));
      break;
    case MalformedFrame::short_emcy:
      send(drivers::make_can_frame(co::cob_emcy(n), j.first(4)));
      break;
    case MalformedFrame::short_sdo_response:
      send(drivers::make_can_frame(co::cob_sdo_response(n), j.first(5)));
      break;
  }
}

void SimulatedDrive::step_servo(double dt) noexcept {
  if (dt <= 0.0) return;
  const double wn = 2.0 * std::numbers::pi * params_.natural_frequency_hz;
  const double zeta = params_.damping_ratio;
  // Semi-implicit Euler in sub-steps well below 1/ω_n, so the servo is stable at any host rate.
  const int steps = std::max(1, static_cast<int>(std::ceil(dt * wn / 0.05)));
  const double h = dt / steps;
  // While bit 12 is clear the target is ignored: the drive holds the position it was enabled at.
  const double commanded = following_target()
                               ? static_cast<double>(target_counts()) / params_.counts_per_unit
                               : hold_position_;
  const double target = std::clamp(commanded, params_.min_position, params_.max_position);
  for (int i = 0; i < steps; ++i) {
    switch (state_) {
      case c402::State::operation_enabled: {
        // ẍ = ω_n² (x_target − x) − 2 ζ ω_n ẋ: the closed position loop of the drive.
        const double a = wn * wn * (target - position_) - 2.0 * zeta * wn * velocity_;
        velocity_ = std::clamp(velocity_ + a * h, -params_.max_velocity, params_.max_velocity);
        break;
      }
      case c402::State::quick_stop_active:
      case c402::State::fault_reaction_active: {
        const double dv = std::min(std::abs(velocity_), params_.quick_stop_deceleration * h);
        velocity_ -= std::copysign(dv, velocity_);
        break;
      }
      default:
        velocity_ = 0.0;  // power stage off, brake holds
        break;
    }
    position_ += velocity_ * h;
    if (position_ < params_.min_position || position_ > params_.max_position) {
      position_ = std::clamp(position_, params_.min_position, params_.max_position);
      velocity_ = 0.0;
    }
  }
  // Encoder quantisation: the drive reports whole counts.
  const auto counts = [&](double v) {
    const double c = std::round(v * params_.counts_per_unit);
    return static_cast<std::int32_t>(std::clamp(c, -2147483648.0, 2147483647.0));
  };
  set(c402::kPositionActual, 0, static_cast<std::uint32_t>(counts(position_)));
  set(c402::kVelocityActual, 0, static_cast<std::uint32_t>(counts(velocity_)));
  update_statusword();
}

void SimulatedDrive::on_cycle(std::int64_t now_ns, drivers::CanPort& tx) noexcept {
  const double dt = has_now_ ? static_cast<double>(now_ns - last_now_ns_) * 1e-9 : 0.0;
  last_now_ns_ = now_ns;
  has_now_ = true;
  if (!booted_) boot();
  if (fault_pending_ && now_ns >= fault_reaction_end_ns_) {
    fault_pending_ = false;
    state_ = c402::State::fault;
    velocity_ = 0.0;
  }
  check_heartbeat_consumer(now_ns);
  step_servo(dt);
  const std::uint16_t hb = heartbeat_ms();
  if (heartbeat_enabled_ && hb > 0 && now_ns >= next_heartbeat_ns_) {
    send(co::encode_heartbeat(params_.node_id, nmt_));
    ++counters_.heartbeats;
    const std::int64_t period = static_cast<std::int64_t>(hb) * 1000000;
    next_heartbeat_ns_ += period;
    if (next_heartbeat_ns_ <= now_ns) next_heartbeat_ns_ = now_ns + period;
  }
  if (nmt_ == co::NmtState::operational) {
    for (int k = 1; k <= co::kPdoCount; ++k) {
      const auto i = static_cast<std::size_t>(k - 1);
      if (!pdo_valid(pdo_cob_id(true, k)) || pdo_transmission_type(true, k) < 254) continue;
      const CanFrame f = tpdo_frame(k);
      const auto& last = tpdo_last_[i];
      if (!tpdo_sent_once_[i] || f.length != last.length ||
          !std::equal(f.data.begin(), f.data.begin() + f.length, last.data.begin())) {
        send_tpdo(k);
      }
    }
  }
  if (!silent_) {
    for (std::size_t i = 0; i < tx_count_; ++i) {
      if (tx.send(tx_[i]) != CanIo::ok) ++counters_.tx_dropped;
    }
  } else {
    counters_.tx_dropped += tx_count_;
  }
  tx_count_ = 0;
}

}  // namespace teleassist::hil_mocks
