#pragma once
// Error frames (linux/can/error.h layout) and their decoding into CanBusState and counters.
// SocketCAN delivers them from the controller driver; the userspace buses synthesise them for
// injected faults, so drivers see the same frames either way.

#include <cstdint>

#include "teleassist/drivers/can_frame.hpp"
#include "teleassist/drivers/can_port.hpp"

namespace teleassist::drivers {

// Error classes in the identifier (linux/can/error.h, checked in socketcan_port.cpp).
inline constexpr std::uint8_t kCanErrDlc = 8;
inline constexpr std::uint32_t kCanErrTxTimeout = 0x001U;
inline constexpr std::uint32_t kCanErrLostArb = 0x002U;
inline constexpr std::uint32_t kCanErrCrtl = 0x004U;
inline constexpr std::uint32_t kCanErrProt = 0x008U;
inline constexpr std::uint32_t kCanErrTrx = 0x010U;
inline constexpr std::uint32_t kCanErrAck = 0x020U;
inline constexpr std::uint32_t kCanErrBusOff = 0x040U;
inline constexpr std::uint32_t kCanErrBusError = 0x080U;
inline constexpr std::uint32_t kCanErrRestarted = 0x100U;
inline constexpr std::uint32_t kCanErrCnt = 0x200U;
// Controller problems, data[1].
inline constexpr std::uint8_t kCanErrCrtlRxOverflow = 0x01;
inline constexpr std::uint8_t kCanErrCrtlTxOverflow = 0x02;
inline constexpr std::uint8_t kCanErrCrtlRxWarning = 0x04;
inline constexpr std::uint8_t kCanErrCrtlTxWarning = 0x08;
inline constexpr std::uint8_t kCanErrCrtlRxPassive = 0x10;
inline constexpr std::uint8_t kCanErrCrtlTxPassive = 0x20;
inline constexpr std::uint8_t kCanErrCrtlActive = 0x40;

// An error frame with the given classes (kCanErrFlag added) and payload bytes.
[[nodiscard]] constexpr CanFrame make_can_error_frame(std::uint32_t classes,
                                                      std::uint8_t controller = 0,
                                                      std::uint8_t tx_errors = 0,
                                                      std::uint8_t rx_errors = 0) noexcept {
  CanFrame f;
  f.id = kCanErrFlag | (classes & kCanErrMask);
  f.length = kCanErrDlc;
  f.data[1] = controller;
  f.data[6] = tx_errors;
  f.data[7] = rx_errors;
  return f;
}

// The error frame that announces a transition into `state` (what a controller driver emits):
// bus-off → CAN_ERR_BUSOFF, passive/warning → CAN_ERR_CRTL with both RX and TX bits, active →
// CAN_ERR_RESTARTED | CAN_ERR_CRTL_ACTIVE. Error counters typical for the state are included.
[[nodiscard]] CanFrame make_can_state_frame(CanBusState state) noexcept;

// RT-safe. Applies an error frame: counts it, takes the error counters (CAN_ERR_CNT) and moves
// `state` (bus-off, restarted, and the controller's warning/passive/active reports).
void apply_can_error_frame(const CanFrame& frame, CanBusState& state,
                           CanPortCounters& counters) noexcept;

}  // namespace teleassist::drivers
