#pragma once
// Scheduled fault injection for teleassist-hil (`--inject KIND[:BUS]@SECONDS`, docs/hil.md):
// the test hook through which a controller in another process is shown a fault at a known time.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "teleassist/hil_mocks/hil_node_host.hpp"

namespace teleassist::hil_mocks {

enum class HilFaultKind : std::uint8_t {
  drive_fault,      // SimulatedDrive::inject_fault (EMCY 0x2310, fault until a fault reset)
  following_error,  // SimulatedDrive::inject_following_error (statusword bit 13)
  heartbeat_loss,   // SimulatedDrive::set_heartbeat_enabled(false)
  drive_silence,    // SimulatedDrive::set_silent(true)
  jr3_silence,      // SimulatedJr3::set_silent(true)
  jr3_reboot,       // SimulatedJr3::reboot()
  jr3_frozen,       // SimulatedJr3::set_frozen(true): same values and counter from then on
  bus_off,          // the bus goes bus-off (every endpoint)
  bus_restart,      // the bus is error-active again
  error_passive,    // an error-passive error frame to every endpoint
  malformed,        // each drive sends a TPDO1 of 3 bytes, each JR3 a FORCES of 5 bytes
  jr3_resume,       // SimulatedJr3::set_silent(false), set_frozen(false): the sensor is back
  recover,          // the simulated operator requests a recovery (OperatorInput
                    // recovery_requests + 1); not a node fault: teleassist-hil applies it
};

struct HilFault {
  HilFaultKind kind = HilFaultKind::drive_fault;
  std::string bus;  // empty: every bus / every node of the kind
  double at_s = 0.0;
};

// "KIND[:BUS]@SECONDS", KIND one of the names above with '-' for '_' (drive-fault, …).
// Returns nullopt and sets `expected` ("expected …, got …") when malformed.
[[nodiscard]] std::optional<HilFault> parse_hil_fault(std::string_view text, std::string& expected);
[[nodiscard]] std::string_view to_string(HilFaultKind kind) noexcept;

// Applies the fault to every matching node or bus of `host`; returns how many it touched
// (0 when BUS names no bus, and for `recover`, which is the operator's, not the host's). RT-safe.
std::size_t apply_hil_fault(HilNodeHost& host, const HilFault& fault) noexcept;

}  // namespace teleassist::hil_mocks
