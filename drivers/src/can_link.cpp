// CAN link status from sysfs and rtnetlink, and the verdicts on it (can_link.hpp).
#include "teleassist/drivers/can_link.hpp"

#include <fmt/format.h>
#include <linux/can/netlink.h>
#include <linux/if_link.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <array>
#include <cstring>
#include <stdexcept>

#include "teleassist/drivers/sysfs_file.hpp"

namespace teleassist::drivers {

namespace fs = std::filesystem;

std::vector<CanLinkProblem> can_link_problems(const CanLinkStatus& link, std::string_view interface,
                                              std::uint32_t bitrate_bps) {
  std::vector<CanLinkProblem> problems;
  if (!link.exists) {
    problems.push_back(
        {fmt::format("no network interface '{}'", interface),
         fmt::format("plug in the adapter and name its channel {} (the .link file of "
                     "docs/deploy.md \"CAN interfaces\"); ip link show lists the interfaces",
                     interface)});
    return problems;
  }
  const std::string bring_up = fmt::format(
      "ip link set {0} type can bitrate {1} restart-ms 100 && ip link set {0} up (or the "
      ".network file of docs/deploy.md)",
      interface, bitrate_bps);
  if (link.hardware_type != kArphrdCan) {
    problems.push_back({fmt::format("not a CAN interface (hardware type {}, CAN is ARPHRD_CAN {})",
                                    link.hardware_type, kArphrdCan),
                        fmt::format("uri socketcan:{} must name a CAN interface", interface)});
    return problems;
  }
  if (!link.up) problems.push_back({"the interface is down", bring_up});
  if (link.kind == kCanControllerKind) {
    if (!link.bitrate_bps) {
      problems.push_back({"no bit timing set", bring_up});
    } else if (*link.bitrate_bps != bitrate_bps) {
      problems.push_back(
          {fmt::format("bitrate {} bit/s, the config says {}", *link.bitrate_bps, bitrate_bps),
           bring_up});
    }
  }
  return problems;
}

namespace {

std::uint32_t parse_number(const fs::path& file, const std::string& text, int base) {
  try {
    std::size_t used = 0;
    const unsigned long value = std::stoul(text, &used, base);
    if (used == text.size() && value <= 0xFFFFFFFFUL) return static_cast<std::uint32_t>(value);
  } catch (const std::exception&) {
  }
  throw std::runtime_error(fmt::format("{}: expected a {} number, got '{}'", file.string(),
                                       base == 16 ? "hexadecimal" : "decimal", text));
}

constexpr std::size_t align4(std::size_t n) noexcept {
  return (n + 3U) & ~std::size_t{3};  // NLMSG_ALIGN, RTA_ALIGN
}

// Calls f(type, payload, payload_length) for each attribute in [data, data + length)
// (rtnetlink(7); what RTA_OK/RTA_NEXT do, without their signed arithmetic).
template <class F>
void for_each_attribute(const char* data, std::size_t length, F f) {
  constexpr std::size_t kHeader = align4(sizeof(rtattr));
  while (length >= sizeof(rtattr)) {
    rtattr a{};
    std::memcpy(&a, data, sizeof(a));
    if (a.rta_len < kHeader || a.rta_len > length) return;
    f(a.rta_type, data + kHeader, a.rta_len - kHeader);
    const std::size_t step = align4(a.rta_len);
    if (step >= length) return;
    data += step;
    length -= step;
  }
}

// IFLA_LINKINFO of an RTM_NEWLINK answer: the kind, and a controller's bit rate.
void parse_link_info(const char* info, std::size_t length, CanLinkStatus& link) {
  for_each_attribute(info, length, [&](unsigned type, const char* data, std::size_t size) {
    if (type == IFLA_INFO_KIND) {
      link.kind.assign(data, strnlen(data, size));
    } else if (type == IFLA_INFO_DATA) {
      for_each_attribute(data, size, [&](unsigned can_type, const char* value, std::size_t n) {
        if (can_type == IFLA_CAN_BITTIMING && n >= sizeof(can_bittiming)) {
          can_bittiming timing{};
          std::memcpy(&timing, value, sizeof(timing));
          if (timing.bitrate > 0) link.bitrate_bps = timing.bitrate;
        }
      });
    }
  });
}

// RTM_GETLINK for one interface (rtnetlink(7)); leaves `link` as it is when the query fails.
void read_link_netlink(std::string_view interface, CanLinkStatus& link) {
  const std::string name(interface);
  const unsigned index = ::if_nametoindex(name.c_str());
  if (index == 0) return;
  const int fd = ::socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
  if (fd < 0) return;
  const timeval timeout{.tv_sec = 1, .tv_usec = 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  struct {
    nlmsghdr header;
    ifinfomsg info;
  } request{};
  request.header.nlmsg_len = sizeof(request);
  request.header.nlmsg_type = RTM_GETLINK;
  request.header.nlmsg_flags = NLM_F_REQUEST;
  request.header.nlmsg_seq = 1;
  request.info.ifi_family = AF_UNSPEC;
  request.info.ifi_index = static_cast<int>(index);
  if (::send(fd, &request, sizeof(request), 0) < 0) {
    ::close(fd);
    return;
  }
  std::array<char, 16384> buffer{};
  const ssize_t got = ::recv(fd, buffer.data(), buffer.size(), 0);
  ::close(fd);
  if (got <= 0) return;
  const auto size = static_cast<std::size_t>(got);
  constexpr std::size_t kAttributes = align4(sizeof(nlmsghdr)) + align4(sizeof(ifinfomsg));
  for (std::size_t at = 0; at + sizeof(nlmsghdr) <= size;) {
    nlmsghdr h{};
    std::memcpy(&h, buffer.data() + at, sizeof(h));
    if (h.nlmsg_len < sizeof(nlmsghdr) || at + h.nlmsg_len > size) return;
    if (h.nlmsg_type == RTM_NEWLINK && h.nlmsg_len >= kAttributes) {
      for_each_attribute(buffer.data() + at + kAttributes, h.nlmsg_len - kAttributes,
                         [&](unsigned type, const char* data, std::size_t n) {
                           if (type == IFLA_LINKINFO) parse_link_info(data, n, link);
                         });
    }
    at += align4(h.nlmsg_len);
  }
}

}  // namespace

CanLinkStatus read_can_link_sysfs(const fs::path& sysfs_net, std::string_view interface) {
  CanLinkStatus link;
  const fs::path dir = sysfs_net / std::string(interface);
  std::error_code ec;
  if (interface.empty() || interface.find('/') != std::string_view::npos ||
      !fs::is_directory(dir, ec)) {
    return link;
  }
  link.exists = true;
  const auto type = read_first_line(dir / "type");
  const auto flags = read_first_line(dir / "flags");
  if (!type) throw std::runtime_error(fmt::format("{}: cannot read", (dir / "type").string()));
  if (!flags) throw std::runtime_error(fmt::format("{}: cannot read", (dir / "flags").string()));
  link.hardware_type = parse_number(dir / "type", *type, 10);
  link.up = (parse_number(dir / "flags", *flags, 16) & IFF_UP) != 0;
  return link;
}

CanLinkStatus read_can_link(std::string_view interface) {
  CanLinkStatus link = read_can_link_sysfs("/sys/class/net", interface);
  if (link.exists && link.hardware_type == kArphrdCan) read_link_netlink(interface, link);
  return link;
}

}  // namespace teleassist::drivers
