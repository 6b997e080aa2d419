#pragma once
// Human-readable decoding of CANopen / CiA 402 frames for `teleassist can decode` (non-RT,
// allocates). One line per frame, e.g.
//   NMT start remote node → node 5
//   SYNC
//   EMCY node 5: 0x2310 current, device output side: continuous over-current; register 0x03
//     [generic, current]; vendor 54 41 00 00 00
//   heartbeat node 5: operational
//   SDO request node 5: initiate download 0x6060:00 (modes of operation) expedited 1 byte: 08
//   SDO response node 5: abort 0x6060:00 (modes of operation) 0x06090030 invalid value …
//   TPDO1 node 5: statusword=0x1237 (operation enabled) position actual value=12345
// Frames that break CiA 301 start with "MALFORMED: " and say why (wrong length, impossible NMT
// state, unknown SDO command specifier, PDO length not matching its mapping, …).

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/config/can.hpp"
#include "teleassist/drivers/can_frame.hpp"
#include "teleassist/drivers/canopen.hpp"

namespace teleassist::drivers {

// The PDO mappings of one node (index 0 = PDO1).
struct NodePdoMappings {
  std::array<canopen::PdoMapping, canopen::kPdoCount> tpdo{};
  std::array<canopen::PdoMapping, canopen::kPdoCount> rpdo{};
};

// What the decoder knows about the nodes of a bus: their PDO mappings. Every node starts with
// the CiA 402 default profile mapping (RPDO1 = controlword, TPDO1 = statusword, others empty).
class CanopenDecodeContext {
 public:
  CanopenDecodeContext();
  // The mapping the Cia402Drive driver configures (RPDO1 controlword + target position,
  // TPDO1 statusword + position actual, TPDO2 velocity actual).
  void set_cia402_drive(int node);
  void set_node(int node, const NodePdoMappings& mappings);
  [[nodiscard]] const NodePdoMappings& node(int node) const;
  // Every drive of the configuration (optionally only those on `bus`) with the driver mapping.
  [[nodiscard]] static CanopenDecodeContext from_drives(
      const std::vector<config::DriveParameters>& drives, std::string_view bus = {});
  [[nodiscard]] static NodePdoMappings default_profile_mapping();
  [[nodiscard]] static NodePdoMappings cia402_drive_mapping();

 private:
  std::vector<NodePdoMappings> nodes_;  // index = node id (0 unused)
};

// Name of a well-known object ("statusword", "target position", "heartbeat producer time",
// "RPDO2 mapping", …); empty when unknown.
[[nodiscard]] std::string_view canopen_object_name(std::uint16_t index, std::uint8_t sub);

// One line describing the frame (see the header comment). Never throws for any frame content.
[[nodiscard]] std::string describe_canopen_frame(const CanFrame& frame,
                                                 const CanopenDecodeContext& context);

}  // namespace teleassist::drivers
