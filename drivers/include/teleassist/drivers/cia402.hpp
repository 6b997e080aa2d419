#pragma once
// The CiA 402 (IEC 61800-7-201) drive state machine [DESIGN §5]: statusword decoding with the
// standard masks, controlword commands, and the device-side transitions (used by the simulated
// drive, and by the driver to know which command leads towards a wanted state). All RT-safe
// (constexpr / noexcept, no allocation).

#include <cstdint>
#include <string_view>

namespace teleassist::drivers::cia402 {

// Objects of the CiA 402 profile used here.
inline constexpr std::uint16_t kControlword = 0x6040;
inline constexpr std::uint16_t kStatusword = 0x6041;
inline constexpr std::uint16_t kModesOfOperation = 0x6060;
inline constexpr std::uint16_t kModesOfOperationDisplay = 0x6061;
inline constexpr std::uint16_t kPositionActual = 0x6064;
inline constexpr std::uint16_t kVelocityActual = 0x606C;
inline constexpr std::uint16_t kTargetPosition = 0x607A;
inline constexpr std::uint16_t kInterpolationTimePeriod = 0x60C2;
inline constexpr std::uint16_t kErrorCode = 0x603F;
inline constexpr std::int8_t kModeCyclicSynchronousPosition = 8;
// 0x1000 device type: low 16 bits = device profile number.
inline constexpr std::uint32_t kDeviceProfile402 = 402;

enum class State : std::uint8_t {
  not_ready_to_switch_on,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
  unknown,  // no statusword received yet
};
[[nodiscard]] std::string_view to_string(State s) noexcept;

// Statusword bits (CiA 402 §6.4.2).
namespace sw {
inline constexpr std::uint16_t kReadyToSwitchOn = 1U << 0U;
inline constexpr std::uint16_t kSwitchedOn = 1U << 1U;
inline constexpr std::uint16_t kOperationEnabled = 1U << 2U;
inline constexpr std::uint16_t kFault = 1U << 3U;
inline constexpr std::uint16_t kVoltageEnabled = 1U << 4U;
inline constexpr std::uint16_t kQuickStop = 1U << 5U;  // 0 = quick stop active
inline constexpr std::uint16_t kSwitchOnDisabled = 1U << 6U;
inline constexpr std::uint16_t kWarning = 1U << 7U;
inline constexpr std::uint16_t kRemote = 1U << 9U;
inline constexpr std::uint16_t kTargetReached = 1U << 10U;
inline constexpr std::uint16_t kInternalLimitActive = 1U << 11U;
inline constexpr std::uint16_t kFollowsCommand = 1U << 12U;  // CSP: target position followed
inline constexpr std::uint16_t kFollowingError = 1U << 13U;
}  // namespace sw

// Statusword → state, with the masks of CiA 402 Table 30:
//   xxxx xxxx x0xx 0000  not ready to switch on   (mask 0x004F, value 0x0000)
//   xxxx xxxx x1xx 0000  switch on disabled       (0x004F, 0x0040)
//   xxxx xxxx x01x 0001  ready to switch on       (0x006F, 0x0021)
//   xxxx xxxx x01x 0011  switched on              (0x006F, 0x0023)
//   xxxx xxxx x01x 0111  operation enabled        (0x006F, 0x0027)
//   xxxx xxxx x00x 0111  quick stop active        (0x006F, 0x0007)
//   xxxx xxxx x0xx 1111  fault reaction active    (0x004F, 0x000F)
//   xxxx xxxx x0xx 1000  fault                    (0x004F, 0x0008)
// Patterns in none of these (e.g. 0x0041) give State::unknown.
[[nodiscard]] constexpr State decode_statusword(std::uint16_t s) noexcept {
  switch (s & 0x004FU) {
    case 0x0000:
      return State::not_ready_to_switch_on;
    case 0x0040:
      return State::switch_on_disabled;
    case 0x000F:
      return State::fault_reaction_active;
    case 0x0008:
      return State::fault;
    default:
      break;
  }
  switch (s & 0x006FU) {
    case 0x0021:
      return State::ready_to_switch_on;
    case 0x0023:
      return State::switched_on;
    case 0x0027:
      return State::operation_enabled;
    case 0x0007:
      return State::quick_stop_active;
    default:
      break;
  }
  return State::unknown;
}

// The state bits a device reports in each state (bits 0–6; voltage enabled set where the power
// stage is on). decode_statusword(statusword_bits(s)) == s for every real state.
[[nodiscard]] constexpr std::uint16_t statusword_bits(State s) noexcept {
  switch (s) {
    case State::not_ready_to_switch_on:
      return 0x0000;
    case State::switch_on_disabled:
      return 0x0040;
    case State::ready_to_switch_on:
      return 0x0031;
    case State::switched_on:
      return 0x0033;
    case State::operation_enabled:
      return 0x0037;
    case State::quick_stop_active:
      return 0x0017;
    case State::fault_reaction_active:
      return 0x001F;
    case State::fault:
      return 0x0008;
    case State::unknown:
      break;
  }
  return 0x0000;
}

// Controlword bits and the device control commands (CiA 402 §6.4.1, Table 28).
namespace cw {
inline constexpr std::uint16_t kSwitchOn = 1U << 0U;
inline constexpr std::uint16_t kEnableVoltage = 1U << 1U;
inline constexpr std::uint16_t kQuickStop = 1U << 2U;  // 0 = quick stop
inline constexpr std::uint16_t kEnableOperation = 1U << 3U;
inline constexpr std::uint16_t kFaultReset = 1U << 7U;  // acts on the rising edge
inline constexpr std::uint16_t kHalt = 1U << 8U;

inline constexpr std::uint16_t kShutdown = 0x0006;
inline constexpr std::uint16_t kSwitchOnCmd = 0x0007;
inline constexpr std::uint16_t kDisableOperation = 0x0007;
inline constexpr std::uint16_t kEnableOperationCmd = 0x000F;
inline constexpr std::uint16_t kQuickStopCmd = 0x0002;
inline constexpr std::uint16_t kDisableVoltage = 0x0000;
}  // namespace cw

enum class Command : std::uint8_t {
  none,              // bit patterns that encode no command (e.g. 0x0005)
  shutdown,          // 0xxx x110
  switch_on,         // 0xxx 0111 (also "disable operation" from operation enabled)
  enable_operation,  // 0xxx 1111 (also "switch on + enable operation")
  disable_voltage,   // 0xxx xx0x
  quick_stop,        // 0xxx x01x
};
[[nodiscard]] std::string_view to_string(Command c) noexcept;

// Controlword → command, ignoring bit 7 (the fault reset is an edge, see fault_reset_edge).
[[nodiscard]] constexpr Command decode_controlword(std::uint16_t c) noexcept {
  if ((c & 0x0002U) == 0) return Command::disable_voltage;
  if ((c & 0x0006U) == 0x0002U) return Command::quick_stop;
  if ((c & 0x0007U) == 0x0006U) return Command::shutdown;
  if ((c & 0x000FU) == 0x0007U) return Command::switch_on;
  if ((c & 0x000FU) == 0x000FU) return Command::enable_operation;
  return Command::none;
}

// Fault reset happens on the 0 → 1 transition of controlword bit 7 (CiA 402 transition 15).
[[nodiscard]] constexpr bool fault_reset_edge(std::uint16_t previous,
                                              std::uint16_t current) noexcept {
  return (previous & cw::kFaultReset) == 0 && (current & cw::kFaultReset) != 0;
}

// Device-side transition for a command (CiA 402 Figure 20, transitions 2–12, 16). Faults and
// the fault reset are handled by the caller (they do not come from the command decoding).
[[nodiscard]] constexpr State transition(State s, Command c) noexcept {
  switch (s) {
    case State::switch_on_disabled:
      return c == Command::shutdown ? State::ready_to_switch_on : s;  // 2
    case State::ready_to_switch_on:
      if (c == Command::switch_on || c == Command::enable_operation)
        return State::switched_on;  // 3
      if (c == Command::disable_voltage || c == Command::quick_stop) {
        return State::switch_on_disabled;  // 7
      }
      return s;
    case State::switched_on:
      if (c == Command::enable_operation) return State::operation_enabled;  // 4
      if (c == Command::shutdown) return State::ready_to_switch_on;         // 6
      if (c == Command::disable_voltage || c == Command::quick_stop) {
        return State::switch_on_disabled;  // 10
      }
      return s;
    case State::operation_enabled:
      if (c == Command::switch_on) return State::switched_on;               // 5
      if (c == Command::shutdown) return State::ready_to_switch_on;         // 8
      if (c == Command::disable_voltage) return State::switch_on_disabled;  // 9
      if (c == Command::quick_stop) return State::quick_stop_active;        // 11
      return s;
    case State::quick_stop_active:
      if (c == Command::disable_voltage) return State::switch_on_disabled;  // 12
      if (c == Command::enable_operation) return State::operation_enabled;  // 16
      return s;
    default:
      return s;
  }
}

// The controlword a master sends to move a drive from state `s` towards operation enabled
// (one transition per cycle). In fault states it returns disable voltage: leaving a fault needs
// the explicit fault-reset edge.
[[nodiscard]] constexpr std::uint16_t controlword_towards_enabled(State s) noexcept {
  switch (s) {
    case State::switch_on_disabled:
      return cw::kShutdown;
    case State::ready_to_switch_on:
      return cw::kSwitchOnCmd;
    case State::switched_on:
    case State::operation_enabled:
      return cw::kEnableOperationCmd;
    // Everything else, quick stop active included, goes through switch on disabled first
    // (transition 12 from quick stop): a recovery is a fresh enable.
    default:
      return cw::kDisableVoltage;
  }
}

}  // namespace teleassist::drivers::cia402
