// JR3 Mbed CAN firmware protocol: encoding and validating decoding [DESIGN §5].
#include "teleassist/drivers/jr3_protocol.hpp"

#include <cmath>

namespace teleassist::drivers {
namespace {

void put_u16(CanFrame& f, std::size_t at, std::uint16_t v) noexcept {
  f.data[at] = static_cast<std::uint8_t>(v & 0xFFU);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> 8U);
}
void put_u32(CanFrame& f, std::size_t at, std::uint32_t v) noexcept {
  for (std::size_t i = 0; i < 4; ++i) f.data[at + i] = static_cast<std::uint8_t>(v >> (8U * i));
}
std::uint16_t get_u16(const CanFrame& f, std::size_t at) noexcept {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8U));
}
std::uint32_t get_u32(const CanFrame& f, std::size_t at) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(f.data[at + i]) << (8U * i);
  return v;
}
// Two's complement reinterpretation, well defined in C++20.
std::int16_t get_i16(const CanFrame& f, std::size_t at) noexcept {
  return static_cast<std::int16_t>(get_u16(f, at));
}

Jr3Message addressed(Jr3Opcode opcode, std::uint8_t node_id) noexcept {
  Jr3Message m;
  m.opcode = opcode;
  m.node_id = node_id;
  return m;
}

Jr3Decoded malformed(Jr3Decoded d, Jr3Malformed reason) noexcept {
  d.error = reason;
  return d;
}

}  // namespace

Jr3Message jr3_sync() noexcept {
  return addressed(Jr3Opcode::sync, 0);
}

Jr3Message jr3_ack(std::uint8_t node_id, Jr3AckState state) noexcept {
  Jr3Message m = addressed(Jr3Opcode::ack, node_id);
  m.state = state;
  return m;
}

Jr3Message jr3_ack_full_scales(std::uint8_t node_id, Jr3AckState state,
                               const std::array<std::uint16_t, 3>& fs) noexcept {
  Jr3Message m = jr3_ack(node_id, state);
  m.has_full_scales = true;
  m.full_scales = fs;
  return m;
}

Jr3Message jr3_start_sync(std::uint8_t node_id, std::uint16_t cutoff) noexcept {
  Jr3Message m = addressed(Jr3Opcode::start_sync, node_id);
  m.cutoff_centihz = cutoff;
  return m;
}

Jr3Message jr3_start_async(std::uint8_t node_id, std::uint16_t cutoff,
                           std::uint32_t period_us) noexcept {
  Jr3Message m = addressed(Jr3Opcode::start_async, node_id);
  m.cutoff_centihz = cutoff;
  m.period_us = period_us;
  return m;
}

Jr3Message jr3_set_filter(std::uint8_t node_id, std::uint16_t cutoff) noexcept {
  Jr3Message m = addressed(Jr3Opcode::set_filter, node_id);
  m.cutoff_centihz = cutoff;
  return m;
}

Jr3Message jr3_command(Jr3Opcode opcode, std::uint8_t node_id) noexcept {
  return addressed(opcode, node_id);
}

Jr3Message jr3_forces(std::uint8_t node_id, const std::array<std::int16_t, 3>& raw,
                      std::uint16_t counter) noexcept {
  Jr3Message m = addressed(Jr3Opcode::forces, node_id);
  m.values = raw;
  m.counter = counter;
  return m;
}

Jr3Message jr3_moments(std::uint8_t node_id, const std::array<std::int16_t, 3>& raw,
                       std::uint16_t counter) noexcept {
  Jr3Message m = addressed(Jr3Opcode::moments, node_id);
  m.values = raw;
  m.counter = counter;
  return m;
}

std::uint8_t jr3_payload_length(Jr3Opcode opcode) noexcept {
  switch (opcode) {
    case Jr3Opcode::ack:
      return kJr3AckLength;
    case Jr3Opcode::start_sync:
    case Jr3Opcode::set_filter:
      return kJr3CutoffLength;
    case Jr3Opcode::start_async:
      return kJr3StartAsyncLength;
    case Jr3Opcode::forces:
    case Jr3Opcode::moments:
      return kJr3DataLength;
    case Jr3Opcode::sync:
    case Jr3Opcode::stop:
    case Jr3Opcode::zero_offsets:
    case Jr3Opcode::get_state:
    case Jr3Opcode::get_fs_forces:
    case Jr3Opcode::get_fs_moments:
    case Jr3Opcode::reset:
    case Jr3Opcode::bootup:
      return 0;
  }
  return 0;
}

CanFrame encode_jr3(const Jr3Message& m) noexcept {
  CanFrame f;
  const std::uint32_t node = m.opcode == Jr3Opcode::sync ? 0U : (m.node_id & kJr3NodeIdMask);
  f.id = static_cast<std::uint32_t>(m.opcode) + node;
  f.length = jr3_payload_length(m.opcode);
  switch (m.opcode) {
    case Jr3Opcode::ack:
      f.data[0] = static_cast<std::uint8_t>(m.state);
      if (m.has_full_scales) {
        f.length = kJr3AckFullScalesLength;
        for (std::size_t i = 0; i < 3; ++i) put_u16(f, 1 + 2 * i, m.full_scales[i]);
      }
      break;
    case Jr3Opcode::start_sync:
    case Jr3Opcode::set_filter:
      put_u16(f, 0, m.cutoff_centihz);
      break;
    case Jr3Opcode::start_async:
      put_u16(f, 0, m.cutoff_centihz);
      put_u32(f, 2, m.period_us);
      break;
    case Jr3Opcode::forces:
    case Jr3Opcode::moments:
      for (std::size_t i = 0; i < 3; ++i)
        put_u16(f, 2 * i, static_cast<std::uint16_t>(m.values[i]));
      put_u16(f, 6, m.counter);
      break;
    default:
      break;
  }
  return f;
}

bool jr3_opcode_from_base(std::uint32_t base, Jr3Opcode& opcode) noexcept {
  if (base < 0x080 || base > 0x700 || (base & kJr3NodeIdMask) != 0) return false;
  opcode = static_cast<Jr3Opcode>(base);
  return true;
}

Jr3Decoded decode_jr3(const CanFrame& frame) noexcept {
  Jr3Decoded d;
  d.actual_length = frame.length;
  if (frame.extended() || frame.remote() || frame.error() || frame.fd()) {
    return malformed(d, Jr3Malformed::not_classic_data);
  }
  const std::uint32_t id = frame.identifier();
  const auto node = static_cast<std::uint8_t>(id & kJr3NodeIdMask);
  d.message.node_id = node;
  Jr3Opcode op{};
  if (!jr3_opcode_from_base(id & kJr3OpcodeMask, op)) {
    return malformed(d, Jr3Malformed::unknown_opcode);
  }
  if (op == Jr3Opcode::sync && node != 0) return malformed(d, Jr3Malformed::sync_with_node_id);
  if (op != Jr3Opcode::sync && node == 0) return malformed(d, Jr3Malformed::node_id_zero);
  d.id_known = true;
  d.message.opcode = op;
  d.expected_length = jr3_payload_length(op);
  const bool ack_with_scales = op == Jr3Opcode::ack && frame.length == kJr3AckFullScalesLength;
  if (frame.length != d.expected_length && !ack_with_scales) {
    return malformed(d, Jr3Malformed::wrong_length);
  }
  if (ack_with_scales) d.expected_length = kJr3AckFullScalesLength;

  Jr3Message& m = d.message;
  switch (op) {
    case Jr3Opcode::ack:
      if (frame.data[0] > static_cast<std::uint8_t>(Jr3AckState::not_initialised)) {
        return malformed(d, Jr3Malformed::invalid_ack_state);
      }
      m.state = static_cast<Jr3AckState>(frame.data[0]);
      if (ack_with_scales) {
        m.has_full_scales = true;
        for (std::size_t i = 0; i < 3; ++i) {
          m.full_scales[i] = get_u16(frame, 1 + 2 * i);
          if (m.full_scales[i] == 0) {
            m = addressed(op, node);
            return malformed(d, Jr3Malformed::zero_full_scale);
          }
        }
      }
      break;
    case Jr3Opcode::start_sync:
    case Jr3Opcode::set_filter:
      m.cutoff_centihz = get_u16(frame, 0);
      break;
    case Jr3Opcode::start_async:
      m.cutoff_centihz = get_u16(frame, 0);
      m.period_us = get_u32(frame, 2);
      if (m.period_us == 0) {
        m = addressed(op, node);
        return malformed(d, Jr3Malformed::zero_period);
      }
      break;
    case Jr3Opcode::forces:
    case Jr3Opcode::moments:
      for (std::size_t i = 0; i < 3; ++i) m.values[i] = get_i16(frame, 2 * i);
      m.counter = get_u16(frame, 6);
      break;
    default:
      break;
  }
  return d;
}

std::string_view jr3_opcode_name(Jr3Opcode opcode) noexcept {
  switch (opcode) {
    case Jr3Opcode::sync:
      return "SYNC";
    case Jr3Opcode::ack:
      return "ACK";
    case Jr3Opcode::start_sync:
      return "START_SYNC";
    case Jr3Opcode::start_async:
      return "START_ASYNC";
    case Jr3Opcode::stop:
      return "STOP";
    case Jr3Opcode::zero_offsets:
      return "ZERO_OFFS";
    case Jr3Opcode::set_filter:
      return "SET_FILTER";
    case Jr3Opcode::get_state:
      return "GET_STATE";
    case Jr3Opcode::get_fs_forces:
      return "GET_FS_FORCES";
    case Jr3Opcode::get_fs_moments:
      return "GET_FS_MOMENTS";
    case Jr3Opcode::reset:
      return "RESET";
    case Jr3Opcode::forces:
      return "FORCES";
    case Jr3Opcode::moments:
      return "MOMENTS";
    case Jr3Opcode::bootup:
      return "BOOTUP";
  }
  return "?";
}

std::string_view jr3_malformed_name(Jr3Malformed reason) noexcept {
  switch (reason) {
    case Jr3Malformed::none:
      return "none";
    case Jr3Malformed::not_classic_data:
      return "not a classic data frame";
    case Jr3Malformed::unknown_opcode:
      return "unknown opcode";
    case Jr3Malformed::node_id_zero:
      return "node ID 0";
    case Jr3Malformed::sync_with_node_id:
      return "SYNC with a node ID";
    case Jr3Malformed::wrong_length:
      return "wrong length";
    case Jr3Malformed::invalid_ack_state:
      return "invalid ACK state";
    case Jr3Malformed::zero_full_scale:
      return "zero full scale";
    case Jr3Malformed::zero_period:
      return "zero period";
  }
  return "?";
}

std::uint16_t jr3_cutoff_centihz(double cutoff_hz) noexcept {
  if (!(cutoff_hz > 0.0)) return 0;  // also NaN
  const double c = std::round(cutoff_hz * 100.0);
  if (c >= 65535.0) return 65535;
  return static_cast<std::uint16_t>(c);
}

}  // namespace teleassist::drivers
