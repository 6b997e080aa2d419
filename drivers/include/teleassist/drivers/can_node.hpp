#pragma once
// A protocol endpoint on a CAN bus (a JR3 driver, a CiA 402 drive driver, or — in hil_mocks — a
// simulated node), and the router that shares one CanPort between several of them.
//
// Each control cycle the owner calls CanNodeRouter::receive_all() (drain the port, hand every
// frame to every node that accepts it — broadcasts such as SYNC and NMT reach all of them), runs
// its control step, then CanNodeRouter::transmit_all() (every node queues its frames for this
// cycle). All of it is RT-safe: noexcept, fixed capacity, no allocation.

#include <array>
#include <cstddef>
#include <cstdint>

#include "teleassist/drivers/can_frame.hpp"
#include "teleassist/drivers/can_port.hpp"

namespace teleassist::drivers {

class CanNode {
 public:
  CanNode() = default;
  CanNode(const CanNode&) = delete;
  CanNode& operator=(const CanNode&) = delete;
  CanNode(CanNode&&) = delete;
  CanNode& operator=(CanNode&&) = delete;
  virtual ~CanNode() = default;

  // RT-safe. Whether this frame belongs to this node (by identifier).
  [[nodiscard]] virtual bool accepts(const CanFrame& frame) const noexcept = 0;
  // RT-safe. Consumes one accepted frame; now_ns is CLOCK_MONOTONIC (or the simulation clock).
  virtual void on_frame(const CanFrame& frame, std::int64_t now_ns) noexcept = 0;
  // RT-safe. Once per cycle after the frames: advance timers and state machines, queue the
  // frames of this cycle on `tx`.
  virtual void on_cycle(std::int64_t now_ns, CanPort& tx) noexcept = 0;
};

// Counters of frames nobody accepted (a protocol endpoint that is not configured, or noise).
struct CanRouterCounters {
  std::uint64_t frames = 0;
  std::uint64_t unclaimed = 0;
  std::uint64_t consumed = 0;  // taken by the port itself (error frames, TX echoes)
};

template <std::size_t Capacity = 16>
class CanNodeRouter {
 public:
  explicit CanNodeRouter(CanPort& port) noexcept : port_(&port) {}

  // Non-RT (set-up). Returns false when full.
  bool attach(CanNode& node) noexcept {
    if (count_ == Capacity) return false;
    nodes_[count_++] = &node;
    return true;
  }

  // RT-safe. Drains the port (at most max_frames, so a babbling bus cannot stall the cycle);
  // frames the port consumed itself (error frames, TX echoes: CanIo::consumed) count too, so
  // a bus-error storm is bounded here as well. Returns the frames taken, consumed included.
  std::size_t receive_all(std::int64_t now_ns, std::size_t max_frames = 1024) noexcept {
    std::size_t n = 0;
    CanFrame frame;
    while (n < max_frames) {
      const CanIo io = port_->receive(frame);
      if (io == CanIo::consumed) {
        ++n;
        ++counters_.consumed;
        continue;
      }
      if (io != CanIo::ok) break;
      ++n;
      ++counters_.frames;
      bool claimed = false;
      for (std::size_t i = 0; i < count_; ++i) {
        if (nodes_[i]->accepts(frame)) {
          nodes_[i]->on_frame(frame, now_ns);
          claimed = true;
        }
      }
      if (!claimed) ++counters_.unclaimed;
    }
    return n;
  }

  // RT-safe. Lets every node queue its frames for this cycle, in attach order.
  void transmit_all(std::int64_t now_ns) noexcept {
    for (std::size_t i = 0; i < count_; ++i) nodes_[i]->on_cycle(now_ns, *port_);
  }

  [[nodiscard]] CanPort& port() const noexcept { return *port_; }
  [[nodiscard]] const CanRouterCounters& counters() const noexcept { return counters_; }

 private:
  CanPort* port_;
  std::array<CanNode*, Capacity> nodes_{};
  std::size_t count_ = 0;
  CanRouterCounters counters_;
};

}  // namespace teleassist::drivers
