#pragma once
// Linux SocketCAN raw socket (`socketcan:IFACE`) [DESIGN §5]: the port on the robot.
// PF_CAN/SOCK_RAW/CAN_RAW, non-blocking, bound to the interface by index. Receive filters map to
// CAN_RAW_FILTER, the error subscription to CAN_RAW_ERR_FILTER; error frames are decoded into
// state() and counters() (apply_can_error_frame). CAN FD frames are enabled with
// CAN_RAW_FD_FRAMES when the bus has a data bit rate. ENOBUFS/EAGAIN on send (the interface's TX
// queue, txqueuelen, is full) is `busy`, never a wait.
//
// Drop, never replay (docs/can.md): send() == ok only means "queued". With a TX backlog limit,
// the port receives the echo of its own frames (CAN_RAW_RECV_OWN_MSGS; MSG_CONFIRM marks them)
// and refuses (busy) a frame when `limit` frames are queued but not yet confirmed on the wire,
// so under congestion or a missing ACK frames are dropped now instead of going out late.
// receive() returns `consumed` for every error frame and echo it took, so the router's
// max_frames bounds them. In bus-off the interface flags are re-read (SIOCGIFFLAGS) on each
// send(): a link seen down and then up again (ip link set down/up, which restarts the
// controller and purges the qdisc without an error frame) ends bus-off; ENETDOWN from the
// kernel counts as "seen down". RX timestamps come from SO_TIMESTAMPNS
// (CLOCK_REALTIME in the kernel) and are converted to CLOCK_MONOTONIC with an offset measured
// when the port is opened (docs/can.md).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "teleassist/drivers/can_filter.hpp"
#include "teleassist/drivers/can_port.hpp"
#include "teleassist/drivers/can_tx_backlog.hpp"

namespace teleassist::drivers {

struct SocketCanOptions {
  bool fd = false;           // CAN_RAW_FD_FRAMES
  int rcvbuf_bytes = 0;      // SO_RCVBUF; 0 = kernel default
  bool receive_own = false;  // CAN_RAW_RECV_OWN_MSGS; own frames are returned by receive()
  // Frames queued but not yet echoed before send() is busy; 0 = no bound (no echo needed).
  std::uint32_t tx_backlog_limit_frames = 0;
  // The configured bit rate a CAN controller's interface must run (can_link.hpp); 0 = not
  // checked. A virtual bus (vcan) has none.
  std::uint32_t bitrate_bps = 0;
};

class SocketCanPort final : public CanPort {
 public:
  // Non-RT. Opens and binds the raw socket. Throws std::runtime_error whose message names the
  // URI, the failing call and errno: "socketcan:can0: socket(PF_CAN, SOCK_RAW, CAN_RAW)
  // failed: Address family not supported by protocol (errno 97) — AF_CAN not available in
  // this kernel (modprobe can-raw; docs/can.md)", or "socketcan:can7: if_nametoindex("can7")
  // failed: No such device (errno 19) — no such CAN interface …". The link is checked before
  // the socket is bound (can_link.hpp): an interface that is down, not CAN, or a controller at
  // another bit rate than options.bitrate_bps is refused with what was found and the fix:
  // "socketcan:vcan0: the interface is down — ip link set vcan0 … up". set_filters() throws the
  // same way when the kernel refuses the filters.
  explicit SocketCanPort(std::string_view interface, const SocketCanOptions& options = {});
  ~SocketCanPort() override;
  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;
  SocketCanPort(SocketCanPort&&) = delete;
  SocketCanPort& operator=(SocketCanPort&&) = delete;

  CanIo send(const CanFrame& frame) noexcept override;
  CanIo receive(CanFrame& frame) noexcept override;
  [[nodiscard]] CanBusState state() const noexcept override { return state_; }
  [[nodiscard]] CanPortCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] bool fd_enabled() const noexcept override { return options_.fd; }
  [[nodiscard]] std::string_view uri() const noexcept override { return uri_; }
  // With a TX backlog limit the filters must pass this port's own identifiers too: their
  // echoes are what confirms a frame on the wire.
  bool set_filters(std::span<const CanFilter> filters,
                   std::uint32_t error_mask = kCanErrAllClasses) override;

  [[nodiscard]] int native_handle() const noexcept { return fd_; }
  // Frames sent whose echo has not come back (0 without a backlog limit).
  [[nodiscard]] std::uint64_t tx_in_flight() const noexcept { return backlog_.in_flight(); }

  // Non-RT. Whether socket(PF_CAN, SOCK_RAW, CAN_RAW) works here; the reason when not.
  [[nodiscard]] static bool available(std::string* reason = nullptr);

 private:
  void read_link_flags() noexcept;  // bus-off: SIOCGIFFLAGS → link_
  void link_went_down() noexcept;

  std::string uri_;
  std::string interface_;
  SocketCanOptions options_;
  CanTxBacklog backlog_;
  CanLinkRecovery link_;
  std::uint32_t rx_overflows_seen_ = 0;
  int fd_ = -1;
  std::int64_t realtime_to_monotonic_ns_ = 0;
  CanBusState state_ = CanBusState::error_active;
  CanPortCounters counters_;
};

}  // namespace teleassist::drivers
