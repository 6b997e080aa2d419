#pragma once
// teleassist-hil must never put simulated drives and JR3s on a robot's real buses (docs/hil.md
// "Real hardware is refused"). A socketcan: interface is accepted only when it is a virtual
// CAN interface: link type ARPHRD_CAN (280, /sys/class/net/IF/type) and no hardware device
// behind it (no /sys/class/net/IF/device, i.e. a vcan or vxcan under /sys/devices/virtual).
// A real controller has a device link whose driver is named in the refusal.

#include <filesystem>
#include <string>
#include <vector>

#include "teleassist/config/parameters.hpp"

namespace teleassist::hil_mocks {

// "" when `iface` is a virtual CAN interface, else why not (names the interface, its type or
// driver, and the flag that overrides it). `sys_class_net`: for tests.
[[nodiscard]] std::string virtual_can_problem(
    const std::string& iface, const std::filesystem::path& sys_class_net = "/sys/class/net");

// The problems of every socketcan: bus of `config` (empty: all virtual, or none is socketcan:).
[[nodiscard]] std::vector<std::string> real_can_buses(
    const config::Configuration& config,
    const std::filesystem::path& sys_class_net = "/sys/class/net");

}  // namespace teleassist::hil_mocks
