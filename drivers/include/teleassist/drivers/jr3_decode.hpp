#pragma once
// Human-readable decoding of JR3 frames for `teleassist can decode` [DESIGN §5, §10]. Non-RT
// (builds strings).
//
// A capture carries the full scales only in the 7-byte ACK that answers a GET_FS_FORCES or
// GET_FS_MOMENTS request, so the context remembers, per node, the last command the host sent and
// learns the full scales from the ACK that follows it. Until it knows them (or they are seeded,
// e.g. from a previous capture or the sensor's data sheet) FORCES/MOMENTS print raw counts.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "teleassist/drivers/can_frame.hpp"
#include "teleassist/drivers/jr3_protocol.hpp"

namespace teleassist::drivers {

class Jr3DecodeContext {
 public:
  // Full scales as the firmware sends them (forces N, moments 0.1 N·m). node_id 1–127; other
  // IDs are ignored.
  void set_force_full_scales(int node_id, const std::array<std::uint16_t, 3>& fs) noexcept;
  void set_moment_full_scales(int node_id, const std::array<std::uint16_t, 3>& fs) noexcept;
  [[nodiscard]] std::optional<std::array<std::uint16_t, 3>> force_full_scales(
      int node_id) const noexcept;
  [[nodiscard]] std::optional<std::array<std::uint16_t, 3>> moment_full_scales(
      int node_id) const noexcept;

  // Updates the context with one decoded message (what describe_jr3_frame does first).
  void observe(const Jr3Message& message) noexcept;

  // The full-scale request (GET_FS_FORCES / GET_FS_MOMENTS) the next ACK of this node answers,
  // if the host's last command to it was one.
  [[nodiscard]] std::optional<Jr3Opcode> awaited_full_scales(int node_id) const noexcept;

 private:
  struct Node {
    bool force_known = false;
    bool moment_known = false;
    std::array<std::uint16_t, 3> force_fs{};
    std::array<std::uint16_t, 3> moment_fs{};
    Jr3Opcode last_command = Jr3Opcode::sync;  // sync = none
  };
  std::array<Node, kJr3MaxNodeId + 1> nodes_{};
};

// One line describing the frame, e.g.
//   "JR3 node 3 FORCES fx=1.234 N fy=-0.500 N fz=12.000 N counter=17"
//   "JR3 node 3 ACK ready full scales fx=200 fy=200 fz=400 N"
//   "JR3 node 3 START_ASYNC cutoff=100.00 Hz period=1000 us"
//   "JR3 node 3 MALFORMED: FORCES needs 8 data bytes, got 5"
// Malformed and unknown frames start their description with "MALFORMED: ". The ACK that answers
// a full-scale request updates `context` before it is described.
[[nodiscard]] std::string describe_jr3_frame(const CanFrame& frame, Jr3DecodeContext& context);

}  // namespace teleassist::drivers
