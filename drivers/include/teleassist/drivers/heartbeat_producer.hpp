#pragma once
// The controller's own CiA 301 heartbeat (CiA 301 §7.2.8.3.2.1): NMT state `operational` on
// COB-ID 0x700 + node ID, every producer time. Each drive's heartbeat consumer (object 0x1016)
// watches it and, when it stops, reacts as configured in 0x6007 (abort connection option code,
// CiA 402 §6.2.1), so a controller that dies or hangs stops the drives from their side
// (docs/can.md "Controller heartbeat"). Attach it to the bus's CanNodeRouter after the SYNC
// producer. RT-safe: on_cycle() sends at most one frame, non-blocking (CanPort::send).

#include <cstdint>

#include "teleassist/drivers/can_node.hpp"

namespace teleassist::drivers {

class HeartbeatProducer final : public CanNode {
 public:
  // node_id [1, 127]; producer_time_ns > 0 (the first heartbeat goes out at the first cycle).
  HeartbeatProducer(int node_id, std::int64_t producer_time_ns);

  [[nodiscard]] bool accepts(const CanFrame& /*frame*/) const noexcept override { return false; }
  void on_frame(const CanFrame& /*frame*/, std::int64_t /*now_ns*/) noexcept override {}
  void on_cycle(std::int64_t now_ns, CanPort& tx) noexcept override;

  [[nodiscard]] int node_id() const noexcept { return node_id_; }
  [[nodiscard]] std::uint64_t sent() const noexcept { return sent_; }
  [[nodiscard]] std::uint64_t failed() const noexcept { return failed_; }

 private:
  int node_id_;
  std::int64_t producer_time_ns_;
  std::int64_t last_ns_ = 0;
  bool any_ = false;
  std::uint64_t sent_ = 0;
  std::uint64_t failed_ = 0;
};

}  // namespace teleassist::drivers
