#pragma once
// Worst-case bus load of a configuration [DESIGN §5: every default bus under 70 % at 1 kHz],
// from the bit-time model of can_bit_timing.hpp and the cyclic traffic of the devices:
//  - per bus with drives: one SYNC (0 bytes) per control cycle;
//  - per CiA 402 drive and cycle: RPDO1 = controlword + target position (6 bytes), TPDO1 =
//    statusword + position actual value (6 bytes), TPDO2 = velocity actual value (4 bytes);
//    plus its heartbeat (1 byte) every heartbeat_period_s;
//  - per JR3, FORCES and MOMENTS (8 bytes each): the firmware answers every SYNC with a pair
//    while acquisition runs, in START_ASYNC mode too (main.cpp keeps a "SYNC received" flag and
//    serves it in its loop), so on a bus with a SYNC producer there is one pair per cycle in
//    either mode, and in async mode one more every sample_period_s. The loader therefore makes
//    a JR3 on a drive bus synchronous (docs/jr3.md, docs/decisions.md).
// SDO, NMT and EMCY traffic is event-driven (start-up, faults) and not part of the cyclic load.

#include <cstdint>
#include <string>
#include <vector>

#include "teleassist/config/can.hpp"

namespace teleassist::drivers {

inline constexpr std::uint32_t kCia402Rpdo1Bytes = 6;
inline constexpr std::uint32_t kCia402Tpdo1Bytes = 6;
inline constexpr std::uint32_t kCia402Tpdo2Bytes = 4;
inline constexpr std::uint32_t kJr3FrameBytes = 8;
inline constexpr double kCanLoadLimit = 0.70;

struct CanBusLoad {
  std::string bus;
  double wire_time_per_cycle_s = 0.0;  // worst-case stuffing
  double load = 0.0;                   // wire time / cycle time
  int drives = 0;
  int jr3 = 0;
};

// One entry per bus of `can`, in configuration order.
[[nodiscard]] std::vector<CanBusLoad> estimate_can_bus_load(const config::CanParameters& can,
                                                            double cycle_rate_hz);

}  // namespace teleassist::drivers
