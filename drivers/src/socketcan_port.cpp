// SocketCAN raw socket port.
#include "teleassist/drivers/socketcan_port.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/drivers/can_link.hpp"

namespace teleassist::drivers {

// The portable constants of can_frame.hpp / can_error.hpp are the kernel's.
static_assert(kCanEffFlag == CAN_EFF_FLAG);
static_assert(kCanRtrFlag == CAN_RTR_FLAG);
static_assert(kCanErrFlag == CAN_ERR_FLAG);
static_assert(kCanSffMask == CAN_SFF_MASK);
static_assert(kCanEffMask == CAN_EFF_MASK);
static_assert(kCanErrMask == CAN_ERR_MASK);
static_assert(kCanInvFilter == CAN_INV_FILTER);
static_assert(kCanMaxClassicData == CAN_MAX_DLEN);
static_assert(kCanMaxFdData == CANFD_MAX_DLEN);
static_assert(kCanFdBrs == CANFD_BRS);
static_assert(kCanFdEsi == CANFD_ESI);
#ifdef CANFD_FDF
static_assert(kCanFdFdf == CANFD_FDF);
#endif
static_assert(kCanErrDlc == CAN_ERR_DLC);
static_assert(kCanErrTxTimeout == CAN_ERR_TX_TIMEOUT);
static_assert(kCanErrLostArb == CAN_ERR_LOSTARB);
static_assert(kCanErrCrtl == CAN_ERR_CRTL);
static_assert(kCanErrProt == CAN_ERR_PROT);
static_assert(kCanErrTrx == CAN_ERR_TRX);
static_assert(kCanErrAck == CAN_ERR_ACK);
static_assert(kCanErrBusOff == CAN_ERR_BUSOFF);
static_assert(kCanErrBusError == CAN_ERR_BUSERROR);
static_assert(kCanErrRestarted == CAN_ERR_RESTARTED);
static_assert(kCanErrCnt == CAN_ERR_CNT);
static_assert(kCanErrCrtlRxOverflow == CAN_ERR_CRTL_RX_OVERFLOW);
static_assert(kCanErrCrtlTxOverflow == CAN_ERR_CRTL_TX_OVERFLOW);
static_assert(kCanErrCrtlRxWarning == CAN_ERR_CRTL_RX_WARNING);
static_assert(kCanErrCrtlTxWarning == CAN_ERR_CRTL_TX_WARNING);
static_assert(kCanErrCrtlRxPassive == CAN_ERR_CRTL_RX_PASSIVE);
static_assert(kCanErrCrtlTxPassive == CAN_ERR_CRTL_TX_PASSIVE);
static_assert(kCanErrCrtlActive == CAN_ERR_CRTL_ACTIVE);
static_assert(sizeof(CanFilter) == sizeof(can_filter));
static_assert(offsetof(CanFilter, id) == offsetof(can_filter, can_id));
static_assert(offsetof(CanFilter, mask) == offsetof(can_filter, can_mask));

namespace {

std::int64_t clock_ns(clockid_t id) noexcept {
  timespec ts{};
  ::clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

[[noreturn]] void fail(const std::string& uri, std::string_view call, int e,
                       std::string_view hint = {}) {
  throw std::runtime_error(fmt::format("{}: {} failed: {} (errno {}){}", uri, call,
                                       std::error_code(e, std::generic_category()).message(), e,
                                       hint));
}

// Refuses a link that cannot carry the bus (can_link.hpp): down, not CAN, another bit rate.
void check_link(const std::string& uri, const std::string& interface, std::uint32_t bitrate_bps) {
  const std::vector<CanLinkProblem> problems =
      can_link_problems(read_can_link(interface), interface, bitrate_bps);
  if (problems.empty()) return;
  std::string what;
  std::string fixes;
  for (const auto& p : problems) {
    what += (what.empty() ? "" : "; ") + p.problem;
    if (fixes.find(p.fix) == std::string::npos) fixes += (fixes.empty() ? "" : "; ") + p.fix;
  }
  throw std::runtime_error(fmt::format("{}: {} — {}", uri, what, fixes));
}

bool fd_length_valid(std::uint8_t n) noexcept {
  return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
}

}  // namespace

bool SocketCanPort::available(std::string* reason) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    if (reason != nullptr) {
      const int e = errno;
      *reason =
          fmt::format("AF_CAN not available in this kernel (socket(PF_CAN) failed: {} (errno {}))",
                      std::error_code(e, std::generic_category()).message(), e);
    }
    return false;
  }
  ::close(fd);
  return true;
}

SocketCanPort::SocketCanPort(std::string_view interface, const SocketCanOptions& options)
    : uri_(fmt::format("socketcan:{}", interface)),
      interface_(interface),
      options_(options),
      backlog_(options.tx_backlog_limit_frames) {
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    throw std::invalid_argument(fmt::format(
        "{}: expected a network interface name of 1 to {} characters", uri_, IFNAMSIZ - 1));
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int e = errno;
    fail(uri_, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", e,
         e == EAFNOSUPPORT ? " — AF_CAN not available in this kernel (modprobe can-raw; "
                             "docs/can.md)"
                           : "");
  }
  try {
    const std::string name(interface);
    const unsigned index = ::if_nametoindex(name.c_str());
    if (index == 0) {
      fail(uri_, fmt::format("if_nametoindex(\"{}\")", name), errno,
           " — no such CAN interface (ip link add dev vcan0 type vcan, or check the cabling "
           "and driver)");
    }
    check_link(uri_, name, options_.bitrate_bps);
    const int on = 1;
    if (options_.fd && ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) != 0) {
      fail(uri_, "setsockopt(CAN_RAW_FD_FRAMES)", errno, " — kernel or interface without CAN FD");
    }
    if ((options_.receive_own || backlog_.bounded()) &&
        ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &on, sizeof(on)) != 0) {
      fail(uri_, "setsockopt(CAN_RAW_RECV_OWN_MSGS)", errno);
    }
    if (options_.rcvbuf_bytes > 0 &&
        ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &options_.rcvbuf_bytes,
                     sizeof(options_.rcvbuf_bytes)) != 0) {
      fail(uri_, "setsockopt(SO_RCVBUF)", errno);
    }
    if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on)) != 0) {
      fail(uri_, "setsockopt(SO_TIMESTAMPNS)", errno);
    }
    if (::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on)) != 0) {
      fail(uri_, "setsockopt(SO_RXQ_OVFL)", errno);
    }
    const can_err_mask_t err_mask = CAN_ERR_MASK;
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) != 0) {
      fail(uri_, "setsockopt(CAN_RAW_ERR_FILTER)", errno);
    }
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(index);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
      fail(uri_, "bind", errno);
    }
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  // SO_TIMESTAMPNS stamps in CLOCK_REALTIME; drivers reason in CLOCK_MONOTONIC. The offset is
  // taken once (a wall-clock step while running shifts RX timestamps by the step; see docs).
  realtime_to_monotonic_ns_ = clock_ns(CLOCK_MONOTONIC) - clock_ns(CLOCK_REALTIME);
}

SocketCanPort::~SocketCanPort() {
  if (fd_ >= 0) ::close(fd_);
}

bool SocketCanPort::set_filters(std::span<const CanFilter> filters, std::uint32_t error_mask) {
  if (filters.size() > kCanMaxFilters) {
    throw std::invalid_argument(fmt::format("{}: at most {} receive filters, got {}", uri_,
                                            kCanMaxFilters, filters.size()));
  }
  std::array<can_filter, kCanMaxFilters> raw{};
  for (std::size_t i = 0; i < filters.size(); ++i) {
    raw[i].can_id = filters[i].id;
    raw[i].can_mask = filters[i].mask;
  }
  const auto bytes = static_cast<socklen_t>(filters.size() * sizeof(can_filter));
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.empty() ? nullptr : raw.data(),
                   bytes) != 0) {
    fail(uri_, "setsockopt(CAN_RAW_FILTER)", errno);
  }
  const can_err_mask_t mask = error_mask & CAN_ERR_MASK;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof(mask)) != 0) {
    fail(uri_, "setsockopt(CAN_RAW_ERR_FILTER)", errno);
  }
  return true;
}

void SocketCanPort::link_went_down() noexcept {
  link_.link_down();
  backlog_.on_link_down();  // the qdisc is purged when the link goes down
  state_ = CanBusState::bus_off;
}

void SocketCanPort::read_link_flags() noexcept {
  ifreq req{};
  std::memcpy(req.ifr_name, interface_.data(),
              std::min(interface_.size(), sizeof(req.ifr_name) - 1));
  if (::ioctl(fd_, SIOCGIFFLAGS, &req) != 0) return;
  const CanLinkFlags flags{.up = (req.ifr_flags & IFF_UP) != 0,
                           .running = (req.ifr_flags & IFF_RUNNING) != 0};
  if (!flags.up) backlog_.on_link_down();
  state_ = link_.observe(state_, flags);
}

CanIo SocketCanPort::send(const CanFrame& frame) noexcept {
  if (frame.error()) return CanIo::invalid;
  if (state_ == CanBusState::bus_off) read_link_flags();
  if (state_ == CanBusState::bus_off) return CanIo::bus_off;
  if (!backlog_.may_send()) {  // earlier frames are not on the wire yet: this one would be late
    ++counters_.tx_busy;
    return CanIo::busy;
  }
  ssize_t n = 0;
  std::size_t size = 0;
  if (frame.fd()) {
    if (!options_.fd || frame.remote() || !fd_length_valid(frame.length)) return CanIo::invalid;
    canfd_frame raw{};
    raw.can_id = frame.id;
    raw.len = frame.length;
    raw.flags = static_cast<std::uint8_t>(frame.flags & (CANFD_BRS | CANFD_ESI));
    std::memcpy(raw.data, frame.data.data(), frame.length);
    size = sizeof(raw);
    n = ::send(fd_, &raw, size, MSG_DONTWAIT);
  } else {
    if (frame.length > CAN_MAX_DLEN) return CanIo::invalid;
    can_frame raw{};
    raw.can_id = frame.id;
    raw.len = frame.length;
    std::memcpy(raw.data, frame.data.data(), frame.length);
    size = sizeof(raw);
    n = ::send(fd_, &raw, size, MSG_DONTWAIT);
  }
  if (n == static_cast<ssize_t>(size)) {
    ++counters_.tx_frames;
    backlog_.on_sent();
    return CanIo::ok;
  }
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EINTR)) {
    ++counters_.tx_busy;
    return CanIo::busy;
  }
  if (n < 0 && errno == ENETDOWN) {  // interface down
    link_went_down();
    return CanIo::bus_off;
  }
  return CanIo::error;
}

CanIo SocketCanPort::receive(CanFrame& frame) noexcept {
  // One frame per call: error frames and own echoes are `consumed`, so callers bound them.
  canfd_frame raw{};
  iovec iov{&raw, sizeof(raw)};
  alignas(cmsghdr)
      std::array<char, CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))>
          control{};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control.data();
  msg.msg_controllen = control.size();
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR) return CanIo::empty;
    if (errno == ENETDOWN) {  // the link went down (reported once on the socket)
      link_went_down();
      return CanIo::empty;
    }
    return CanIo::error;
  }
  const bool is_fd = n == static_cast<ssize_t>(CANFD_MTU);
  if (!is_fd && n != static_cast<ssize_t>(CAN_MTU)) return CanIo::error;
  std::int64_t stamp = monotonic_now_ns();
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
      stamp = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec +
              realtime_to_monotonic_ns_;
    } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t dropped = 0;
      std::memcpy(&dropped, CMSG_DATA(c), sizeof(dropped));
      counters_.rx_dropped = dropped;
      if (dropped != rx_overflows_seen_) {  // echoes may be among the lost frames
        rx_overflows_seen_ = dropped;
        backlog_.on_rx_overflow();
      }
    }
  }
  CanFrame f;
  f.id = raw.can_id;
  f.length = raw.len > (is_fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN)
                 ? static_cast<std::uint8_t>(is_fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN)
                 : raw.len;
  f.flags = is_fd ? static_cast<std::uint8_t>(kCanFdFrame | (raw.flags & (CANFD_BRS | CANFD_ESI)))
                  : std::uint8_t{0};
  f.timestamp_ns = stamp;
  std::memcpy(f.data.data(), raw.data, f.length);
  if (f.error()) {
    apply_can_error_frame(f, state_, counters_);
    return CanIo::consumed;
  }
  // MSG_CONFIRM: the echo of a frame this socket sent, now on the wire.
  if ((msg.msg_flags & MSG_CONFIRM) != 0) {
    backlog_.on_confirmed();
    if (!options_.receive_own) return CanIo::consumed;
  }
  frame = f;
  ++counters_.rx_frames;
  return CanIo::ok;
}

}  // namespace teleassist::drivers
