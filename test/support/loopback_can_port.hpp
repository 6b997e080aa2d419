#pragma once
// Test double: two CanPorts joined back to back (what one sends, the other receives, in order),
// with a settable bus state and a TX capacity to provoke `busy`. Tests only: it allocates on
// first use of its queues (reserve() up front for allocation-counting tests).
#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <string_view>
#include <utility>

#include "teleassist/drivers/can_port.hpp"

namespace teleassist::test {

class LoopbackCanPort final : public drivers::CanPort {
 public:
  explicit LoopbackCanPort(std::string uri = "test:loopback") : uri_(std::move(uri)) {}
  // Joins a and b: frames sent on one are received on the other.
  static void connect(LoopbackCanPort& a, LoopbackCanPort& b) {
    a.peer_ = &b;
    b.peer_ = &a;
  }

  drivers::CanIo send(const drivers::CanFrame& frame) noexcept override {
    if (state_ == drivers::CanBusState::bus_off) return drivers::CanIo::bus_off;
    if (frame.length > (frame.fd() ? drivers::kCanMaxFdData : drivers::kCanMaxClassicData)) {
      return drivers::CanIo::invalid;
    }
    if (peer_ == nullptr || peer_->rx_.size() >= tx_capacity_) {
      ++counters_.tx_busy;
      return drivers::CanIo::busy;
    }
    peer_->rx_.push_back(frame);
    peer_->rx_.back().timestamp_ns = now_ns;
    ++counters_.tx_frames;
    sent.push_back(frame);
    return drivers::CanIo::ok;
  }
  drivers::CanIo receive(drivers::CanFrame& frame) noexcept override {
    if (rx_.empty()) return drivers::CanIo::empty;
    frame = rx_.front();
    rx_.pop_front();
    ++counters_.rx_frames;
    return drivers::CanIo::ok;
  }
  [[nodiscard]] drivers::CanBusState state() const noexcept override { return state_; }
  [[nodiscard]] drivers::CanPortCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] bool fd_enabled() const noexcept override { return false; }
  [[nodiscard]] std::string_view uri() const noexcept override { return uri_; }

  void set_state(drivers::CanBusState s) noexcept { state_ = s; }
  void set_tx_capacity(std::size_t frames) noexcept { tx_capacity_ = frames; }
  // Frames waiting to be received on this side.
  [[nodiscard]] std::size_t pending() const noexcept { return rx_.size(); }
  // Injects a frame as if the peer had sent it.
  void inject(const drivers::CanFrame& frame) { rx_.push_back(frame); }

  std::int64_t now_ns = 0;             // stamped on frames delivered to the peer
  std::deque<drivers::CanFrame> sent;  // everything this side sent (for assertions)

 private:
  std::string uri_;
  LoopbackCanPort* peer_ = nullptr;
  std::deque<drivers::CanFrame> rx_;
  std::size_t tx_capacity_ = 1U << 20U;
  drivers::CanBusState state_ = drivers::CanBusState::error_active;
  drivers::CanPortCounters counters_;
};

}  // namespace teleassist::test
