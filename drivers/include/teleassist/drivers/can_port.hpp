#pragma once
// The CAN transport seen by every driver [DESIGN §5]: a non-blocking port that sends and
// receives CanFrames. Implementations: SocketCanPort (Linux raw socket, `socketcan:can0`) and
// ShmCanPort (userspace bus in shared memory, `shm:NAME`; or in-process `mem:NAME`).
//
// RT contract: send(), receive(), state() and counters() are noexcept, never block, never
// allocate. Opening and configuring a port is non-RT and may throw.

#include <cstdint>
#include <span>
#include <string_view>

#include "teleassist/drivers/can_frame.hpp"

namespace teleassist::drivers {

enum class CanIo : std::uint8_t {
  ok,        // one frame sent / received
  empty,     // receive: nothing pending
  busy,      // send: TX queue full (SocketCAN ENOBUFS/EAGAIN, userspace budget exhausted)
  bus_off,   // the controller is bus-off; nothing is sent
  invalid,   // send: the frame is malformed (length, FD on a classic port)
  error,     // any other failure (the port is unusable until reopened)
  consumed,  // receive: the port consumed a frame itself (an error frame into state() and
             // counters(), the echo of an own frame); more may be pending, call again
};

// ISO 11898 fault confinement states, as decoded from error frames / the controller.
enum class CanBusState : std::uint8_t { error_active, error_warning, error_passive, bus_off };

struct CanPortCounters {
  std::uint64_t tx_frames = 0;
  std::uint64_t rx_frames = 0;     // data frames delivered by receive()
  std::uint64_t tx_busy = 0;       // send() returned busy
  std::uint64_t rx_dropped = 0;    // frames lost because the RX queue was full
  std::uint64_t tx_delayed = 0;    // frames delayed by the bit-time budget (userspace bus)
  std::uint64_t error_frames = 0;  // error frames received (decoded into state())
  std::uint64_t bus_off_events = 0;
  std::uint64_t rx_overruns = 0;  // shared-memory bus: frames overwritten before this reader
                                  // saw them (counted in rx_dropped too)
  // Controller error counters as last reported by an error frame (CAN_ERR_CNT, data[6]/[7]).
  std::uint8_t tx_error_count = 0;
  std::uint8_t rx_error_count = 0;
};

// Which error-frame classes a port subscribes to (CAN_RAW_ERR_FILTER): the CAN_ERR_* class bits
// of linux/can/error.h. Subscribed error frames are decoded into state() and counters().
inline constexpr std::uint32_t kCanErrAllClasses = 0x1FFFFFFFU;

class CanPort {
 public:
  CanPort() = default;
  CanPort(const CanPort&) = delete;
  CanPort& operator=(const CanPort&) = delete;
  CanPort(CanPort&&) = delete;
  CanPort& operator=(CanPort&&) = delete;
  virtual ~CanPort() = default;

  // RT-safe. Queues one frame for transmission.
  virtual CanIo send(const CanFrame& frame) noexcept = 0;
  // RT-safe. Takes the oldest received data frame (with timestamp_ns set). Error frames are
  // consumed by the port: they update state() and counters() and are not returned; a port may
  // report each as `consumed` (SocketCanPort does), so callers bound the work per cycle.
  virtual CanIo receive(CanFrame& frame) noexcept = 0;
  [[nodiscard]] virtual CanBusState state() const noexcept = 0;
  [[nodiscard]] virtual CanPortCounters counters() const noexcept = 0;
  // Whether CAN FD frames (length > 8 or kCanFdFrame) may be sent.
  [[nodiscard]] virtual bool fd_enabled() const noexcept = 0;
  // The URI the port was opened with, e.g. "socketcan:can0" or "shm:teleassist-can0".
  [[nodiscard]] virtual std::string_view uri() const noexcept = 0;
  // Non-RT. Replaces the receive filters (kernel CAN_RAW_FILTER semantics, see CanFilter; an
  // empty list receives nothing, the default after opening is one accept-all filter) and the
  // error-frame subscription. Throws std::invalid_argument for more than kCanMaxFilters
  // filters and std::runtime_error when the kernel refuses them. Ports without filtering
  // (test doubles) return false and keep receiving everything.
  virtual bool set_filters(std::span<const CanFilter> filters,
                           std::uint32_t error_mask = kCanErrAllClasses) {
    (void)filters;
    (void)error_mask;
    return false;
  }
};

}  // namespace teleassist::drivers
