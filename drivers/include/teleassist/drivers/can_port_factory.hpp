#pragma once
// Opening a CanPort from the configuration (`can.buses[]`) by URI scheme [DESIGN §5]:
//   socketcan:IFACE  SocketCanPort on a kernel interface (the robot)
//   shm:NAME         ShmCanPort, a userspace bus shared between processes (HIL)
//   mem:NAME         a VirtualCanBus endpoint in this process (lock-step simulation, tests)

#include <cstdint>
#include <memory>
#include <string_view>

#include "teleassist/config/can.hpp"
#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_port.hpp"
#include "teleassist/drivers/virtual_can_bus.hpp"

namespace teleassist::drivers {

enum class CanUriScheme : std::uint8_t { socketcan, shm, mem };

struct CanUri {
  CanUriScheme scheme = CanUriScheme::mem;
  std::string_view name;  // interface or bus name (a view into the parsed text)
};

// Splits "scheme:name"; throws std::invalid_argument "CAN bus 'BUS': uri 'URI' …, expected
// socketcan:IFACE, shm:NAME or mem:NAME".
[[nodiscard]] CanUri parse_can_uri(std::string_view uri, std::string_view bus_name);

// The userspace-bus options a bus configuration implies (budget period = the control period).
[[nodiscard]] CanBusOptions can_bus_options(const config::CanBusParameters& bus,
                                            std::int64_t budget_period_ns = 1'000'000);

// Non-RT. Opens the bus's port; errors (std::invalid_argument for the URI, std::runtime_error
// for the rest) name the bus and the URI. `clock` is the time base of mem: and shm: buses.
[[nodiscard]] std::unique_ptr<CanPort> open_can_port(const config::CanBusParameters& bus,
                                                     CanClock& clock = monotonic_can_clock(),
                                                     std::int64_t budget_period_ns = 1'000'000);

}  // namespace teleassist::drivers
