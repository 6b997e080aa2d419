#pragma once
// `teleassist preflight`'s checks of a configuration against the robot PC (docs/cli.md,
// docs/deploy.md "Commissioning checklist"), beyond the kernel and limits of
// rt_core/system_checks.hpp: the CAN interfaces, shared memory, DDS and the deadman. Each
// input (the `ip -details -json link` output, the shm directory) is a parameter, so the checks
// are tested on made-up inputs. Non-RT.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "teleassist/config/parameters.hpp"
#include "teleassist/rt_core/system_checks.hpp"

namespace teleassist::app {

// `ip -details -json link show dev IFACE` for an interface, nullopt when it does not exist.
using LinkQuery = std::function<std::optional<std::string>(const std::string& interface)>;
// The live query (runs ip(8) of iproute2).
[[nodiscard]] std::optional<std::string> ip_link_json(const std::string& interface);

// can.<bus>: per bus, a socketcan: interface exists, is up, is CAN (not vcan: no drive is on a
// virtual bus), runs the configured bitrate, is error-active (warning/passive and TEC/REC are
// reported; bus-off and stopped fail) and has a short transmit queue; shm:/mem: buses are
// simulated (a warning on a robot PC).
[[nodiscard]] std::vector<rt_core::SystemCheck> check_can(const config::CanParameters& can,
                                                          const LinkQuery& query);
// shm.event_stream: the segment fits into the free space of `shm_dir` (/dev/shm) and no segment
// of that name exists yet.
[[nodiscard]] std::vector<rt_core::SystemCheck> check_shm(const config::IpcParameters& ipc,
                                                          const std::filesystem::path& shm_dir);
// dds.domain (not ROS 2's default 0) and dds.profile (loopback only, or an interface that needs
// the firewall and IPAddressAllow= of docs/deploy.md; multicast off).
[[nodiscard]] std::vector<rt_core::SystemCheck> check_dds(const config::DdsParameters& dds);
// safety.deadman: safety.require_deadman is true; safety.console_writer: not the simulator.
[[nodiscard]] std::vector<rt_core::SystemCheck> check_deadman(const config::SafetyParameters& s);

}  // namespace teleassist::app
