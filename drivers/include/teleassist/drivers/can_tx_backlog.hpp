#pragma once
// Two pieces of SocketCanPort's bookkeeping, kept free of the kernel so they are unit-tested on
// any machine (docs/can.md "Drop, never replay" and "Bus-off"):
//  - CanTxBacklog: frames handed to the kernel but not yet on the wire. send() == ok only means
//    "queued in the qdisc"; the echo of the own frame (CAN_RAW_RECV_OWN_MSGS, received with
//    MSG_CONFIRM) comes when the controller has sent it. More than `limit` unconfirmed frames
//    means the queue backs up (congestion, a missing ACK): further frames would go out late.
//  - CanLinkRecovery: the way out of bus-off that sends no error frame. With the kernel's
//    default restart-ms 0, `ip link set canN down && ip link set canN up` restarts the
//    controller (and purges the qdisc) silently; the port sees it in the interface flags.
//
// RT-safe: noexcept, no allocation.

#include <cstdint>

#include "teleassist/drivers/can_port.hpp"

namespace teleassist::drivers {

class CanTxBacklog {
 public:
  // limit 0: unbounded (no echo needed).
  explicit constexpr CanTxBacklog(std::uint32_t limit = 0) noexcept : limit_(limit) {}

  [[nodiscard]] constexpr bool bounded() const noexcept { return limit_ != 0; }
  [[nodiscard]] constexpr std::uint32_t limit() const noexcept { return limit_; }
  [[nodiscard]] constexpr std::uint64_t in_flight() const noexcept {
    return sent_ > confirmed_ ? sent_ - confirmed_ : 0;
  }
  // Whether one more frame may be queued without exceeding the bound.
  [[nodiscard]] constexpr bool may_send() const noexcept {
    return !bounded() || in_flight() < limit_;
  }
  constexpr void on_sent() noexcept { ++sent_; }
  constexpr void on_confirmed() noexcept {
    if (confirmed_ < sent_) ++confirmed_;
  }
  // Echoes may have been dropped with the RX queue (SO_RXQ_OVFL grew): count every sent frame as
  // confirmed rather than block sending for good.
  constexpr void on_rx_overflow() noexcept { confirmed_ = sent_; }
  // The qdisc was purged (link down): nothing is in flight any more.
  constexpr void on_link_down() noexcept { confirmed_ = sent_; }

 private:
  std::uint32_t limit_;
  std::uint64_t sent_ = 0;
  std::uint64_t confirmed_ = 0;
};

// The interface flags of SIOCGIFFLAGS that matter here.
struct CanLinkFlags {
  bool up = false;       // IFF_UP
  bool running = false;  // IFF_RUNNING (carrier: the controller is not bus-off)
};

class CanLinkRecovery {
 public:
  // A send or receive failed with ENETDOWN: the link was down.
  constexpr void link_down() noexcept { saw_down_ = true; }
  [[nodiscard]] constexpr bool saw_down() const noexcept { return saw_down_; }
  // The state after reading the flags: bus-off ends when the link was seen down and is now up
  // and running (the controller was restarted by the down/up); every other state is left to
  // the error frames.
  constexpr CanBusState observe(CanBusState state, CanLinkFlags flags) noexcept {
    if (state != CanBusState::bus_off) {
      saw_down_ = false;
      return state;
    }
    if (!flags.up) saw_down_ = true;
    if (saw_down_ && flags.up && flags.running) {
      saw_down_ = false;
      return CanBusState::error_active;
    }
    return state;
  }

 private:
  bool saw_down_ = false;
};

}  // namespace teleassist::drivers
