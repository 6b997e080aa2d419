#pragma once
// A CAN network interface as the kernel reports it, and whether it can carry a configured bus:
// SocketCanPort refuses a link that cannot at open, and `teleassist preflight` reports the same
// verdicts with their fixes (docs/can.md "Link checks at open"). Non-RT.
//
// Where each value comes from:
//   exists, up (IFF_UP), hardware type (ARPHRD_*)   /sys/class/net/IF/{flags,type}
//   kind ("can", "vcan", "vxcan"), bitrate          rtnetlink RTM_GETLINK: IFLA_LINKINFO →
//                                                   IFLA_INFO_KIND, IFLA_INFO_DATA →
//                                                   IFLA_CAN_BITTIMING (linux/can/netlink.h)

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace teleassist::drivers {

// ARPHRD_CAN (linux/if_arp.h): the hardware type of every CAN interface, real or virtual.
inline constexpr std::uint32_t kArphrdCan = 280;
// The rtnetlink link kind of a CAN controller's driver (as opposed to vcan / vxcan).
inline constexpr std::string_view kCanControllerKind = "can";

struct CanLinkStatus {
  bool exists = false;
  bool up = false;                  // IFF_UP: administratively up
  std::uint32_t hardware_type = 0;  // ARPHRD_*; kArphrdCan for CAN
  std::string kind;                 // "can" for a controller, "vcan", "vxcan"; "" if unknown
  std::optional<std::uint32_t> bitrate_bps;  // a controller's bit timing; none when not set
};

struct CanLinkProblem {
  std::string problem;  // what is wrong, e.g. "the interface is down"
  std::string fix;      // what to do about it
};

// What keeps `link` (named `interface`) from carrying a bus at `bitrate_bps`: it does not
// exist, is not CAN, is down, or is a controller (kind "can") with another bit rate or none set.
// A virtual bus (vcan, vxcan) has no bit rate and is not checked for one. Empty when nothing.
[[nodiscard]] std::vector<CanLinkProblem> can_link_problems(const CanLinkStatus& link,
                                                            std::string_view interface,
                                                            std::uint32_t bitrate_bps);

// exists, up and hardware_type from `sysfs_net` (/sys/class/net, or a test's fake of it):
// `IF/type` is the ARPHRD_* number, `IF/flags` the interface flags in hex ("0x1" = IFF_UP).
// Throws std::runtime_error naming the file when a file of an existing interface is malformed.
[[nodiscard]] CanLinkStatus read_can_link_sysfs(const std::filesystem::path& sysfs_net,
                                                std::string_view interface);
// The live status: read_can_link_sysfs("/sys/class/net") and, for an existing CAN interface,
// kind and bitrate over rtnetlink (left empty where the query fails).
[[nodiscard]] CanLinkStatus read_can_link(std::string_view interface);

}  // namespace teleassist::drivers
