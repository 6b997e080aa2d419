// describe_jr3_frame: protocol-level text for candump captures [DESIGN §5, §10].
#include "teleassist/drivers/jr3_decode.hpp"

#include <fmt/format.h>

#include <string_view>

namespace teleassist::drivers {
namespace {

bool valid_node(int node_id) noexcept {
  return node_id >= kJr3MinNodeId && node_id <= kJr3MaxNodeId;
}

std::string node_prefix(std::uint8_t node_id) {
  return fmt::format("JR3 node {} ", node_id);
}

std::string kind_of(const CanFrame& f) {
  if (f.error()) return "an error frame";
  if (f.remote()) return "a remote frame";
  if (f.extended()) return "an extended-ID frame";
  return "a CAN FD frame";
}

std::string describe_malformed(const CanFrame& frame, const Jr3Decoded& d) {
  const std::uint32_t id = frame.identifier();
  const std::uint8_t node = d.message.node_id;
  switch (d.error) {
    case Jr3Malformed::not_classic_data:
      return fmt::format("JR3 MALFORMED: {} (ID 0x{:03X}) is not a JR3 message", kind_of(frame),
                         id);
    case Jr3Malformed::unknown_opcode:
      return fmt::format("JR3 MALFORMED: unknown opcode 0x{:03X} (ID 0x{:03X})",
                         id & kJr3OpcodeMask, id);
    case Jr3Malformed::sync_with_node_id:
      return fmt::format(
          "JR3 MALFORMED: ID 0x{:03X} is not a JR3 message (SYNC is the broadcast 0x080)", id);
    case Jr3Malformed::node_id_zero: {
      Jr3Opcode op{};
      const std::string_view name =
          jr3_opcode_from_base(id & kJr3OpcodeMask, op) ? jr3_opcode_name(op) : "?";
      return fmt::format("JR3 MALFORMED: {} with node ID 0 (ID 0x{:03X})", name, id);
    }
    case Jr3Malformed::wrong_length: {
      const std::string_view name = jr3_opcode_name(d.message.opcode);
      if (d.message.opcode == Jr3Opcode::ack) {
        return node_prefix(node) +
               fmt::format("MALFORMED: ACK needs 1 or 7 data bytes, got {}", frame.length);
      }
      return node_prefix(node) + fmt::format("MALFORMED: {} needs {} data bytes, got {}", name,
                                             d.expected_length, frame.length);
    }
    case Jr3Malformed::invalid_ack_state:
      return node_prefix(node) +
             fmt::format(
                 "MALFORMED: ACK state 0x{:02X} is neither 0x00 (ready) nor 0x01 (not "
                 "initialised)",
                 frame.data[0]);
    case Jr3Malformed::zero_full_scale:
      return node_prefix(node) + fmt::format("MALFORMED: ACK with a zero full scale ({} {} {})",
                                             frame.data[1] | (frame.data[2] << 8),
                                             frame.data[3] | (frame.data[4] << 8),
                                             frame.data[5] | (frame.data[6] << 8));
    case Jr3Malformed::zero_period:
      return node_prefix(node) + "MALFORMED: START_ASYNC with a period of 0 us";
    case Jr3Malformed::none:
      break;
  }
  return "JR3 MALFORMED";
}

std::string describe_ack(const Jr3Message& m, std::optional<Jr3Opcode> answered) {
  std::string s = node_prefix(m.node_id) + "ACK " +
                  (m.state == Jr3AckState::ready ? "ready" : "not initialised");
  if (!m.has_full_scales) return s;
  const auto& fs = m.full_scales;
  if (answered == Jr3Opcode::get_fs_forces) {
    s += fmt::format(" full scales fx={} fy={} fz={} N", jr3_force_full_scale_n(fs[0]),
                     jr3_force_full_scale_n(fs[1]), jr3_force_full_scale_n(fs[2]));
  } else if (answered == Jr3Opcode::get_fs_moments) {
    s += fmt::format(" full scales mx={} my={} mz={} Nm", jr3_moment_full_scale_nm(fs[0]),
                     jr3_moment_full_scale_nm(fs[1]), jr3_moment_full_scale_nm(fs[2]));
  } else {
    s += fmt::format(" full scales {} {} {} (request not seen)", fs[0], fs[1], fs[2]);
  }
  return s;
}

std::string describe_data(const Jr3Message& m,
                          const std::optional<std::array<std::uint16_t, 3>>& fs) {
  const bool forces = m.opcode == Jr3Opcode::forces;
  const char axis = forces ? 'f' : 'm';
  std::string s = node_prefix(m.node_id) + (forces ? "FORCES" : "MOMENTS");
  bool saturated = false;
  for (std::size_t i = 0; i < 3; ++i) {
    const char name = static_cast<char>('x' + i);
    const int raw = m.values[i];
    saturated = saturated || raw >= kJr3SaturationCounts || raw <= -kJr3SaturationCounts;
    if (!fs) {
      s += fmt::format(" {}{}={}", axis, name, raw);
    } else if (forces) {
      s += fmt::format(" {}{}={:.3f} N", axis, name, jr3_force_n(m.values[i], (*fs)[i]));
    } else {
      s += fmt::format(" {}{}={:.4f} Nm", axis, name, jr3_moment_nm(m.values[i], (*fs)[i]));
    }
  }
  s += fmt::format(" counter={}", m.counter);
  if (!fs) s += " (raw counts, full scales unknown)";
  if (saturated) s += " SATURATED";
  return s;
}

}  // namespace

void Jr3DecodeContext::set_force_full_scales(int node_id,
                                             const std::array<std::uint16_t, 3>& fs) noexcept {
  if (!valid_node(node_id)) return;
  auto& n = nodes_[static_cast<std::size_t>(node_id)];
  n.force_fs = fs;
  n.force_known = true;
}

void Jr3DecodeContext::set_moment_full_scales(int node_id,
                                              const std::array<std::uint16_t, 3>& fs) noexcept {
  if (!valid_node(node_id)) return;
  auto& n = nodes_[static_cast<std::size_t>(node_id)];
  n.moment_fs = fs;
  n.moment_known = true;
}

std::optional<std::array<std::uint16_t, 3>> Jr3DecodeContext::force_full_scales(
    int node_id) const noexcept {
  if (!valid_node(node_id)) return std::nullopt;
  const auto& n = nodes_[static_cast<std::size_t>(node_id)];
  if (!n.force_known) return std::nullopt;
  return n.force_fs;
}

std::optional<std::array<std::uint16_t, 3>> Jr3DecodeContext::moment_full_scales(
    int node_id) const noexcept {
  if (!valid_node(node_id)) return std::nullopt;
  const auto& n = nodes_[static_cast<std::size_t>(node_id)];
  if (!n.moment_known) return std::nullopt;
  return n.moment_fs;
}

std::optional<Jr3Opcode> Jr3DecodeContext::awaited_full_scales(int node_id) const noexcept {
  if (!valid_node(node_id)) return std::nullopt;
  const Jr3Opcode last = nodes_[static_cast<std::size_t>(node_id)].last_command;
  if (last == Jr3Opcode::get_fs_forces || last == Jr3Opcode::get_fs_moments) return last;
  return std::nullopt;
}

void Jr3DecodeContext::observe(const Jr3Message& m) noexcept {
  if (m.opcode == Jr3Opcode::sync || !valid_node(m.node_id)) return;
  Node& n = nodes_[m.node_id];
  if (m.opcode == Jr3Opcode::ack) {
    // The firmware answers commands in order and the host waits for each answer, so an ACK
    // answers the last command sent to that node.
    if (m.has_full_scales && n.last_command == Jr3Opcode::get_fs_forces) {
      set_force_full_scales(m.node_id, m.full_scales);
    } else if (m.has_full_scales && n.last_command == Jr3Opcode::get_fs_moments) {
      set_moment_full_scales(m.node_id, m.full_scales);
    }
    n.last_command = Jr3Opcode::sync;
  } else if (!jr3_is_node_output(m.opcode)) {
    n.last_command = m.opcode;
  }
}

std::string describe_jr3_frame(const CanFrame& frame, Jr3DecodeContext& context) {
  const Jr3Decoded d = decode_jr3(frame);
  if (!d.ok()) return describe_malformed(frame, d);
  const Jr3Message& m = d.message;
  const std::optional<Jr3Opcode> answered =
      m.opcode == Jr3Opcode::ack ? context.awaited_full_scales(m.node_id) : std::nullopt;
  context.observe(m);
  switch (m.opcode) {
    case Jr3Opcode::sync:
      return "JR3 SYNC";
    case Jr3Opcode::ack:
      return describe_ack(m, answered);
    case Jr3Opcode::start_sync:
    case Jr3Opcode::set_filter:
      return node_prefix(m.node_id) + fmt::format("{} cutoff={:.2f} Hz", jr3_opcode_name(m.opcode),
                                                  jr3_cutoff_hz(m.cutoff_centihz));
    case Jr3Opcode::start_async:
      return node_prefix(m.node_id) + fmt::format("START_ASYNC cutoff={:.2f} Hz period={} us",
                                                  jr3_cutoff_hz(m.cutoff_centihz), m.period_us);
    case Jr3Opcode::forces:
      return describe_data(m, context.force_full_scales(m.node_id));
    case Jr3Opcode::moments:
      return describe_data(m, context.moment_full_scales(m.node_id));
    default:
      return node_prefix(m.node_id) + std::string(jr3_opcode_name(m.opcode));
  }
}

}  // namespace teleassist::drivers
