#pragma once
// The CAN protocol of the JR3 Mbed CAN firmware [DESIGN §5 table]: frame ID = opcode + node ID
// (1–127), little-endian payloads. SYNC is the one exception: it is the CANopen broadcast 0x080
// with node ID 0 (0x080 + n is a CANopen EMCY, not a JR3 message).
//
// Everything here is RT-safe: noexcept, no allocation, no exceptions. Decoding never trusts the
// frame: a wrong length, an unknown opcode, node ID 0 or an impossible value (ACK state other
// than 0/1, a zero full scale, a zero period) gives a Jr3Malformed reason instead of a message.

#include <array>
#include <cstdint>
#include <string_view>

#include "teleassist/drivers/can_frame.hpp"

namespace teleassist::drivers {

// Opcodes = the ID base of each message (the low 7 bits carry the node ID).
enum class Jr3Opcode : std::uint16_t {
  sync = 0x080,            // in (host → node), broadcast, no payload
  ack = 0x100,             // out: state byte [+ 3×uint16 full scales]
  start_sync = 0x180,      // in: uint16 cutoff (0.01 Hz); data on every SYNC
  start_async = 0x200,     // in: uint16 cutoff (0.01 Hz) + uint32 period (µs)
  stop = 0x280,            // in
  zero_offsets = 0x300,    // in: subtract the current reading from later ones
  set_filter = 0x380,      // in: uint16 cutoff (0.01 Hz)
  get_state = 0x400,       // in: a no-op that is acknowledged (ping)
  get_fs_forces = 0x480,   // in: answered by the 7-byte ACK with Fx, Fy, Fz full scales
  get_fs_moments = 0x500,  // in: answered by the 7-byte ACK with Mx, My, Mz full scales
  reset = 0x580,           // in: re-initialise the firmware (a BOOTUP follows)
  forces = 0x600,          // out: 3×int16 Fx, Fy, Fz + uint16 frame counter
  moments = 0x680,         // out: 3×int16 Mx, My, Mz + uint16 frame counter
  bootup = 0x700,          // out: the firmware has (re)started
};

inline constexpr std::uint32_t kJr3NodeIdMask = 0x07F;
inline constexpr std::uint32_t kJr3OpcodeMask = 0x780;
inline constexpr int kJr3MinNodeId = 1;
inline constexpr int kJr3MaxNodeId = 127;

// Raw counts that correspond to the full scale (firmware README: divide by 2^14 for forces,
// by 2^14·10 for moments, whose full scales are in 0.1 N·m).
inline constexpr double kJr3ForceCountsPerFullScale = 16384.0;
inline constexpr double kJr3MomentCountsPerFullScale = 163840.0;
// |raw| at which the firmware output is saturated (the measurement is at or beyond full scale).
inline constexpr std::int16_t kJr3SaturationCounts = 16384;

// Payload sizes of the table.
inline constexpr std::uint8_t kJr3AckLength = 1;
inline constexpr std::uint8_t kJr3AckFullScalesLength = 7;
inline constexpr std::uint8_t kJr3CutoffLength = 2;
inline constexpr std::uint8_t kJr3StartAsyncLength = 6;
inline constexpr std::uint8_t kJr3DataLength = 8;

// ACK byte 0.
enum class Jr3AckState : std::uint8_t {
  ready = 0x00,            // the firmware has initialised the sensor
  not_initialised = 0x01,  // it has not (yet)
};

// Why a frame is not a valid JR3 message.
enum class Jr3Malformed : std::uint8_t {
  none,
  not_classic_data,   // extended ID, remote, error or CAN FD frame
  unknown_opcode,     // ID base is none of the table (0x000, 0x780)
  node_id_zero,       // a node-addressed opcode with node ID 0
  sync_with_node_id,  // 0x080 + n, n ≠ 0: a CANopen EMCY, not the JR3 SYNC broadcast
  wrong_length,       // payload length differs from the table
  invalid_ack_state,  // ACK byte 0 is neither 0x00 nor 0x01
  zero_full_scale,    // a 7-byte ACK with a full scale of 0 (scaling would give 0 N for all)
  zero_period,        // START_ASYNC with a period of 0 µs
};

// One decoded message; only the fields of its opcode are set, the others stay zero (so two
// messages compare equal when they encode to the same frame).
struct Jr3Message {
  Jr3Opcode opcode = Jr3Opcode::sync;
  std::uint8_t node_id = 0;
  // ACK
  Jr3AckState state = Jr3AckState::ready;
  bool has_full_scales = false;                // the 7-byte ACK
  std::array<std::uint16_t, 3> full_scales{};  // forces in N, moments in 0.1 N·m
  std::uint16_t cutoff_centihz = 0;            // START_SYNC, START_ASYNC, SET_FILTER
  std::uint32_t period_us = 0;                 // START_ASYNC
  std::array<std::int16_t, 3> values{};        // FORCES / MOMENTS raw counts
  std::uint16_t counter = 0;                   // FORCES / MOMENTS frame counter
  friend constexpr bool operator==(const Jr3Message&, const Jr3Message&) = default;
};

struct Jr3Decoded {
  Jr3Malformed error = Jr3Malformed::none;
  // Set when the ID is a JR3 ID even if the payload is malformed (opcode and node ID are then
  // known; the payload fields are zero).
  bool id_known = false;
  Jr3Message message;
  std::uint8_t expected_length = 0;  // for wrong_length: the table's length (ACK: 1 or 7)
  std::uint8_t actual_length = 0;
  [[nodiscard]] constexpr bool ok() const noexcept { return error == Jr3Malformed::none; }
};

// --- message constructors (RT-safe) --------------------------------------------------------
[[nodiscard]] Jr3Message jr3_sync() noexcept;
[[nodiscard]] Jr3Message jr3_ack(std::uint8_t node_id, Jr3AckState state) noexcept;
[[nodiscard]] Jr3Message jr3_ack_full_scales(std::uint8_t node_id, Jr3AckState state,
                                             const std::array<std::uint16_t, 3>& fs) noexcept;
[[nodiscard]] Jr3Message jr3_start_sync(std::uint8_t node_id, std::uint16_t cutoff) noexcept;
[[nodiscard]] Jr3Message jr3_start_async(std::uint8_t node_id, std::uint16_t cutoff,
                                         std::uint32_t period_us) noexcept;
[[nodiscard]] Jr3Message jr3_set_filter(std::uint8_t node_id, std::uint16_t cutoff) noexcept;
// STOP, ZERO_OFFS, GET_STATE, GET_FS_FORCES, GET_FS_MOMENTS, RESET, BOOTUP (no payload).
[[nodiscard]] Jr3Message jr3_command(Jr3Opcode opcode, std::uint8_t node_id) noexcept;
[[nodiscard]] Jr3Message jr3_forces(std::uint8_t node_id, const std::array<std::int16_t, 3>& raw,
                                    std::uint16_t counter) noexcept;
[[nodiscard]] Jr3Message jr3_moments(std::uint8_t node_id, const std::array<std::int16_t, 3>& raw,
                                     std::uint16_t counter) noexcept;

// --- frames (RT-safe) -----------------------------------------------------------------------
// The frame of a message (classic CAN, 11-bit ID, little-endian payload).
[[nodiscard]] CanFrame encode_jr3(const Jr3Message& message) noexcept;
[[nodiscard]] Jr3Decoded decode_jr3(const CanFrame& frame) noexcept;

// Opcode of an ID base, or false when 0x000..0x780 is not in the table.
[[nodiscard]] bool jr3_opcode_from_base(std::uint32_t base, Jr3Opcode& opcode) noexcept;
// Payload length of a message (ACK: kJr3AckLength; the 7-byte form is kJr3AckFullScalesLength).
[[nodiscard]] std::uint8_t jr3_payload_length(Jr3Opcode opcode) noexcept;
// "SYNC", "ACK", "START_ASYNC", ... as in the DESIGN table.
[[nodiscard]] std::string_view jr3_opcode_name(Jr3Opcode opcode) noexcept;
[[nodiscard]] std::string_view jr3_malformed_name(Jr3Malformed reason) noexcept;
// Whether the opcode travels node → host (ACK, FORCES, MOMENTS, BOOTUP).
[[nodiscard]] constexpr bool jr3_is_node_output(Jr3Opcode opcode) noexcept {
  return opcode == Jr3Opcode::ack || opcode == Jr3Opcode::forces || opcode == Jr3Opcode::moments ||
         opcode == Jr3Opcode::bootup;
}

// --- units (RT-safe) ------------------------------------------------------------------------
// DESIGN §5: force N = raw·FS/16384, moment N·m = raw·FS/163840 (FS as sent by the firmware).
[[nodiscard]] constexpr double jr3_force_n(std::int16_t raw, std::uint16_t full_scale) noexcept {
  return static_cast<double>(raw) * static_cast<double>(full_scale) / kJr3ForceCountsPerFullScale;
}
[[nodiscard]] constexpr double jr3_moment_nm(std::int16_t raw, std::uint16_t full_scale) noexcept {
  return static_cast<double>(raw) * static_cast<double>(full_scale) / kJr3MomentCountsPerFullScale;
}
// Full scale in SI units: forces in N, moments in N·m (the firmware sends 0.1 N·m).
[[nodiscard]] constexpr double jr3_force_full_scale_n(std::uint16_t fs) noexcept {
  return static_cast<double>(fs);
}
[[nodiscard]] constexpr double jr3_moment_full_scale_nm(std::uint16_t fs) noexcept {
  return static_cast<double>(fs) * kJr3ForceCountsPerFullScale / kJr3MomentCountsPerFullScale;
}
// A moment full scale given in N·m (configuration) in the firmware's unit, 0.1 N·m.
[[nodiscard]] constexpr std::uint16_t jr3_moment_full_scale_units(int full_scale_nm) noexcept {
  return static_cast<std::uint16_t>(full_scale_nm * 10);
}
// Cutoff in 0.01 Hz, rounded; values outside [0, 655.35] Hz (and NaN) are clamped into it
// (the config validates the range before anything runs).
[[nodiscard]] std::uint16_t jr3_cutoff_centihz(double cutoff_hz) noexcept;
[[nodiscard]] constexpr double jr3_cutoff_hz(std::uint16_t centihz) noexcept {
  return static_cast<double>(centihz) / 100.0;
}

}  // namespace teleassist::drivers
