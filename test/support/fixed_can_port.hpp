#pragma once
// Test double: a CanPort over two fixed-capacity rings (no allocation after construction), for
// malloc-counting tests of code that sends and receives. Frames sent land in the TX ring; the
// test moves them to another port's RX ring with forward() (also allocation-free).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "teleassist/drivers/can_port.hpp"

namespace teleassist::test {

template <std::size_t Capacity = 256>
class FixedCanPort final : public drivers::CanPort {
 public:
  drivers::CanIo send(const drivers::CanFrame& frame) noexcept override {
    if (state_ == drivers::CanBusState::bus_off) return drivers::CanIo::bus_off;
    if (frame.length > drivers::kCanMaxClassicData) return drivers::CanIo::invalid;
    if (!tx_.push(frame)) {
      ++counters_.tx_busy;
      return drivers::CanIo::busy;
    }
    ++counters_.tx_frames;
    return drivers::CanIo::ok;
  }
  drivers::CanIo receive(drivers::CanFrame& frame) noexcept override {
    if (!rx_.pop(frame)) return drivers::CanIo::empty;
    ++counters_.rx_frames;
    return drivers::CanIo::ok;
  }
  [[nodiscard]] drivers::CanBusState state() const noexcept override { return state_; }
  [[nodiscard]] drivers::CanPortCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] bool fd_enabled() const noexcept override { return false; }
  [[nodiscard]] std::string_view uri() const noexcept override { return "test:fixed"; }

  void set_state(drivers::CanBusState s) noexcept { state_ = s; }
  // Delivers a frame to this port's receiver, stamped with `timestamp_ns`.
  bool deliver(drivers::CanFrame frame, std::int64_t timestamp_ns) noexcept {
    frame.timestamp_ns = timestamp_ns;
    if (rx_.push(frame)) return true;
    ++counters_.rx_dropped;
    return false;
  }
  // Moves everything sent on this port to `to`'s receiver; returns the number of frames.
  template <std::size_t N>
  std::size_t forward(FixedCanPort<N>& to, std::int64_t timestamp_ns) noexcept {
    std::size_t n = 0;
    drivers::CanFrame f;
    while (tx_.pop(f)) {
      to.deliver(f, timestamp_ns);
      ++n;
    }
    return n;
  }
  // Takes one sent frame (for assertions).
  bool take_sent(drivers::CanFrame& frame) noexcept { return tx_.pop(frame); }

 private:
  struct Ring {
    std::array<drivers::CanFrame, Capacity> frames{};
    std::size_t head = 0;
    std::size_t size = 0;
    bool push(const drivers::CanFrame& f) noexcept {
      if (size == Capacity) return false;
      frames[(head + size) % Capacity] = f;
      ++size;
      return true;
    }
    bool pop(drivers::CanFrame& f) noexcept {
      if (size == 0) return false;
      f = frames[head];
      head = (head + 1) % Capacity;
      --size;
      return true;
    }
  };
  Ring tx_;
  Ring rx_;
  drivers::CanBusState state_ = drivers::CanBusState::error_active;
  drivers::CanPortCounters counters_;
};

}  // namespace teleassist::test
