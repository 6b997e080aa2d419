// SocketCanPort against what only a Linux kernel shows (issue 13; run with 0 skipped inside the
// PREEMPT_RT VM of scripts/kernel_test.sh, skipped with the reason where there is no AF_CAN or
// no vcan interface): CAN_RAW_FILTER with several and inverted filters, the error-frame mask
// (CAN_RAW_ERR_FILTER), CAN FD frames (CAN_RAW_FD_FRAMES), SO_TIMESTAMPNS RX timestamps in the
// monotonic domain, SO_RXQ_OVFL drop counting and ENOBUFS from a short TX queue. Each test uses
// CAN identifiers of its own and filters on them, so other traffic on the interface (another
// test process) cannot change what it counts.
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/drivers/socketcan_port.hpp"

namespace teleassist::drivers {
namespace {

using namespace std::chrono_literals;

// The interface of the ENOBUFS test: a vcan whose root qdisc is rate limited, so frames wait in
// a pfifo whose limit is the interface's txqueuelen (scripts/kernel_test_guest.sh sets it up).
constexpr const char* kShortQueueInterface = "vcantxq";
constexpr const char* kShortQueueSetup =
    "ip link add dev vcantxq type vcan && ip link set vcantxq txqueuelen 4 && tc qdisc add dev "
    "vcantxq root handle 1: tbf rate 100kbit burst 1600 limit 100000 && tc qdisc add dev vcantxq "
    "parent 1:1 pfifo && ip link set up vcantxq";

bool have_interface(const char* name, std::string* reason, const char* setup) {
  if (!SocketCanPort::available(reason)) return false;
  if (::if_nametoindex(name) == 0) {
    *reason = std::string("AF_CAN works but there is no ") + name + " (" + setup + ")";
    return false;
  }
  return true;
}

class SocketCanKernel : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string reason;
    if (!have_interface("vcan0", &reason,
                        "sudo ip link add dev vcan0 type vcan && sudo ip link set up vcan0")) {
      GTEST_SKIP() << reason;
    }
  }
};

// Receives within `timeout`; CanIo::empty when nothing came.
CanIo receive_within(CanPort& port, CanFrame& f, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const CanIo io = port.receive(f);
    if (io != CanIo::empty || std::chrono::steady_clock::now() >= end) return io;
    std::this_thread::sleep_for(1ms);
  }
}

// Every data frame that arrives within `quiet` of the previous one.
std::vector<CanFrame> drain(CanPort& port, std::chrono::milliseconds quiet = 100ms) {
  std::vector<CanFrame> frames;
  CanFrame f;
  while (receive_within(port, f, quiet) == CanIo::ok) frames.push_back(f);
  return frames;
}

std::vector<std::uint32_t> ids(const std::vector<CanFrame>& frames) {
  std::vector<std::uint32_t> out;
  out.reserve(frames.size());
  for (const auto& f : frames) out.push_back(f.id);
  return out;
}

// A raw CAN socket on `iface` for what SocketCanPort refuses to send (error frames).
class RawSocket {
 public:
  explicit RawSocket(const char* iface) {
    fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(::if_nametoindex(iface));
    ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0;
  }
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;
  RawSocket(RawSocket&&) = delete;
  RawSocket& operator=(RawSocket&&) = delete;
  ~RawSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  [[nodiscard]] bool ok() const { return ok_; }
  // send(2) of a classic frame; errno on failure, 0 on success.
  int send(std::uint32_t can_id, std::uint8_t len, const std::uint8_t* data = nullptr) const {
    can_frame raw{};
    raw.can_id = can_id;
    raw.len = len;
    if (data != nullptr) std::memcpy(raw.data, data, len);
    return ::send(fd_, &raw, sizeof(raw), MSG_DONTWAIT) == static_cast<ssize_t>(sizeof(raw))
               ? 0
               : errno;
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
};

TEST_F(SocketCanKernel, SeveralFiltersPassTheUnionOfTheirIdentifiers) {
  SocketCanPort tx("vcan0");
  SocketCanPort rx("vcan0");
  // 0x281 exactly, and 0x300–0x30F (mask 0x7F0): CAN_RAW_FILTER ORs the filters.
  ASSERT_TRUE(rx.set_filters(std::array{CanFilter{0x281, kCanSffMask | kCanEffFlag},
                                        CanFilter{0x300, 0x7F0 | kCanEffFlag}}));
  for (const std::uint32_t id : {0x280U, 0x281U, 0x2FFU, 0x300U, 0x30AU, 0x310U}) {
    ASSERT_EQ(tx.send(make_can_frame(id, {})), CanIo::ok);
  }
  EXPECT_THAT(ids(drain(rx)), ::testing::ElementsAre(0x281U, 0x300U, 0x30AU));
}

TEST_F(SocketCanKernel, AnInvertedFilterPassesEverythingButItsIdentifiers) {
  SocketCanPort tx("vcan0");
  SocketCanPort rx("vcan0");
  // CAN_INV_FILTER: everything but 0x4A5 passes (so the test looks only at its own range);
  // a second receiver with the plain range filter shows that all three were on the bus.
  ASSERT_TRUE(rx.set_filters(std::array{CanFilter{0x4A5 | kCanInvFilter, kCanSffMask}}));
  SocketCanPort range("vcan0");
  ASSERT_TRUE(range.set_filters(std::array{CanFilter{0x4A0, 0x7F0 | kCanEffFlag}}));
  for (const std::uint32_t id : {0x4A4U, 0x4A5U, 0x4A6U}) {
    ASSERT_EQ(tx.send(make_can_frame(id, {})), CanIo::ok);
  }
  std::vector<std::uint32_t> seen;
  for (const auto& f : drain(rx)) {
    if ((f.id & 0x7F0U) == 0x4A0U) seen.push_back(f.id);
  }
  EXPECT_THAT(seen, ::testing::ElementsAre(0x4A4U, 0x4A6U));
  EXPECT_THAT(ids(drain(range)), ::testing::ElementsAre(0x4A4U, 0x4A5U, 0x4A6U));
  // An empty filter list receives nothing at all.
  ASSERT_TRUE(rx.set_filters({}));
  ASSERT_EQ(tx.send(make_can_frame(0x4A4, {})), CanIo::ok);
  EXPECT_TRUE(drain(rx, 50ms).empty());
}

TEST_F(SocketCanKernel, TheErrorMaskSelectsWhichErrorFramesReachThePort) {
  RawSocket injector("vcan0");
  ASSERT_TRUE(injector.ok()) << std::strerror(errno);
  SocketCanPort subscribed("vcan0");
  SocketCanPort masked("vcan0");
  // No data frames for either (an empty filter list), only error classes.
  ASSERT_TRUE(subscribed.set_filters({}, kCanErrBusOff | kCanErrCrtl));
  ASSERT_TRUE(masked.set_filters({}, kCanErrCrtl));
  // An error frame on vcan is looped back like any frame; the kernel hands it to the sockets
  // whose CAN_RAW_ERR_FILTER has one of its class bits.
  std::array<std::uint8_t, 8> data{};
  ASSERT_EQ(injector.send(CAN_ERR_FLAG | kCanErrBusOff, kCanErrDlc, data.data()), 0);
  CanFrame f;
  EXPECT_EQ(receive_within(subscribed, f, 500ms), CanIo::empty);  // consumed by the port
  EXPECT_EQ(subscribed.state(), CanBusState::bus_off);
  EXPECT_EQ(subscribed.counters().error_frames, 1U);
  EXPECT_EQ(subscribed.counters().bus_off_events, 1U);
  EXPECT_EQ(masked.receive(f), CanIo::empty);
  EXPECT_EQ(masked.state(), CanBusState::error_active);
  EXPECT_EQ(masked.counters().error_frames, 0U);
  // A controller report (error passive, counters 128/5) passes both masks.
  data[1] = kCanErrCrtlTxPassive;
  data[6] = 128;
  data[7] = 5;
  ASSERT_EQ(injector.send(CAN_ERR_FLAG | kCanErrCrtl | kCanErrCnt, kCanErrDlc, data.data()), 0);
  EXPECT_EQ(receive_within(masked, f, 500ms), CanIo::empty);
  EXPECT_EQ(masked.state(), CanBusState::error_passive);
  EXPECT_EQ(masked.counters().tx_error_count, 128);
  EXPECT_EQ(masked.counters().rx_error_count, 5);
  EXPECT_EQ(masked.counters().error_frames, 1U);
  // A bus-off port refuses to send until a restart is reported.
  EXPECT_EQ(subscribed.send(make_can_frame(0x123, {})), CanIo::bus_off);
}

TEST_F(SocketCanKernel, FdFramesCarry64BytesAndTheBitRateSwitchToFdSocketsOnly) {
  SocketCanOptions fd;
  fd.fd = true;
  SocketCanPort tx("vcan0", fd);
  SocketCanPort rx("vcan0", fd);
  SocketCanPort classic("vcan0");
  for (auto* p : {&rx, &classic}) {
    ASSERT_TRUE(p->set_filters(std::array{CanFilter{0x5C0, 0x7F0 | kCanEffFlag}}));
  }
  CanFrame big;
  big.id = 0x5C1;
  big.length = 64;
  big.flags = kCanFdFrame | kCanFdBrs;
  for (std::size_t i = 0; i < 64; ++i) big.data[i] = static_cast<std::uint8_t>(i * 3);
  ASSERT_EQ(tx.send(big), CanIo::ok);
  CanFrame odd = big;
  odd.id = 0x5C2;
  odd.length = 13;  // no FD DLC has 13 bytes
  EXPECT_EQ(tx.send(odd), CanIo::invalid);
  ASSERT_EQ(tx.send(make_can_frame(0x5C3, std::array<std::uint8_t, 2>{0xAB, 0xCD})), CanIo::ok);

  const auto got = drain(rx);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0].id, 0x5C1U);
  EXPECT_EQ(got[0].length, 64);
  EXPECT_TRUE(got[0].fd());
  EXPECT_EQ(got[0].flags & kCanFdBrs, kCanFdBrs);
  EXPECT_EQ(got[0].data[63], static_cast<std::uint8_t>(63 * 3));
  // A classic frame stays classic on an FD socket (CAN_MTU on the wire, no FD flag).
  EXPECT_EQ(got[1].id, 0x5C3U);
  EXPECT_FALSE(got[1].fd());
  EXPECT_EQ(got[1].length, 2);
  // A socket without CAN_RAW_FD_FRAMES never sees FD frames: only the classic one.
  EXPECT_THAT(ids(drain(classic)), ::testing::ElementsAre(0x5C3U));
}

TEST_F(SocketCanKernel, RxTimestampsAreTheKernelsReceptionTimeInTheMonotonicDomain) {
  SocketCanPort tx("vcan0");
  SocketCanPort rx("vcan0");
  ASSERT_TRUE(rx.set_filters(std::array{CanFilter{0x6D0, 0x7F0 | kCanEffFlag}}));
  const std::int64_t before = monotonic_now_ns();
  ASSERT_EQ(tx.send(make_can_frame(0x6D1, {})), CanIo::ok);
  // Sleep before reading: a stamp taken at receive() time would fall after `slept`.
  std::this_thread::sleep_for(30ms);
  const std::int64_t slept = monotonic_now_ns();
  ASSERT_EQ(tx.send(make_can_frame(0x6D2, {})), CanIo::ok);
  std::this_thread::sleep_for(30ms);
  const auto got = drain(rx);
  ASSERT_EQ(got.size(), 2U);
  // The realtime→monotonic offset is taken from two clock reads at open: allow 1 ms for it.
  constexpr std::int64_t kOffsetSlackNs = 1'000'000;
  EXPECT_GE(got[0].timestamp_ns, before - kOffsetSlackNs);
  EXPECT_LE(got[0].timestamp_ns, slept + kOffsetSlackNs);
  EXPECT_GE(got[1].timestamp_ns, slept - kOffsetSlackNs);
  // The second frame was sent at least 30 ms after the first (sleep never returns early).
  EXPECT_GE(got[1].timestamp_ns - got[0].timestamp_ns, 30'000'000 - kOffsetSlackNs);
  std::printf("RX timestamp: %.1f µs after the send call began\n",
              static_cast<double>(got[0].timestamp_ns - before) * 1e-3);
}

TEST_F(SocketCanKernel, AFullReceiveBufferIsCountedAsDroppedThroughSoRxqOvfl) {
  SocketCanPort tx("vcan0");
  SocketCanOptions small;
  small.rcvbuf_bytes = 1;  // the kernel rounds up to its minimum (SOCK_MIN_RCVBUF)
  SocketCanPort rx("vcan0", small);
  ASSERT_TRUE(rx.set_filters(std::array{CanFilter{0x7A1, kCanSffMask | kCanEffFlag}}));
  // Far more frames than the minimum receive buffer holds, without reading.
  std::uint64_t sent = 0;
  for (int i = 0; i < 2000; ++i) {
    const CanIo io = tx.send(make_can_frame(0x7A1, {}));
    if (io == CanIo::ok) ++sent;
    if (io == CanIo::busy) std::this_thread::sleep_for(1ms);  // our own send buffer
  }
  const auto first = drain(rx);
  EXPECT_GT(first.size(), 0U);
  EXPECT_LT(first.size(), sent);
  // SO_RXQ_OVFL reports the socket's drop count with the frames queued after the drops: one
  // more frame, read from an empty queue, carries the total.
  ASSERT_EQ(tx.send(make_can_frame(0x7A1, {})), CanIo::ok);
  ++sent;
  const auto last = drain(rx);
  ASSERT_EQ(last.size(), 1U);
  const CanPortCounters c = rx.counters();
  EXPECT_EQ(c.rx_frames, first.size() + 1);
  EXPECT_EQ(c.rx_frames + c.rx_dropped, sent)
      << "received " << c.rx_frames << ", dropped " << c.rx_dropped << ", sent " << sent;
  std::printf("sent %llu, received %llu, dropped %llu (SO_RXQ_OVFL)\n",
              static_cast<unsigned long long>(sent), static_cast<unsigned long long>(c.rx_frames),
              static_cast<unsigned long long>(c.rx_dropped));
}

TEST(SocketCanKernelQueue, AFullTxQueueIsBusyNeverAnErrorAndDrains) {
  std::string reason;
  if (!have_interface(kShortQueueInterface, &reason, kShortQueueSetup)) GTEST_SKIP() << reason;
  // The kernel's answer first, on a raw socket: ENOBUFS once the pfifo (txqueuelen) is full.
  RawSocket raw(kShortQueueInterface);
  ASSERT_TRUE(raw.ok()) << std::strerror(errno);
  int enobufs = 0;
  for (int i = 0; i < 200 && enobufs == 0; ++i) {
    const int e = raw.send(0x111, 8);
    if (e == ENOBUFS) ++enobufs;
    ASSERT_TRUE(e == 0 || e == ENOBUFS) << std::strerror(e);
  }
  ASSERT_EQ(enobufs, 1) << "the short queue never filled";
  std::this_thread::sleep_for(200ms);  // 100 kbit/s: a few ms per frame

  SocketCanPort port(kShortQueueInterface);
  std::uint64_t ok = 0;
  std::uint64_t busy = 0;
  for (int i = 0; i < 200; ++i) {
    const CanIo io = port.send(make_can_frame(0x112, {}));
    ASSERT_TRUE(io == CanIo::ok || io == CanIo::busy) << static_cast<int>(io);
    (io == CanIo::ok ? ok : busy) += 1;
  }
  EXPECT_GT(busy, 0U);
  EXPECT_EQ(port.counters().tx_busy, busy);
  EXPECT_EQ(port.counters().tx_frames, ok);
  EXPECT_EQ(port.state(), CanBusState::error_active);  // a full queue is no bus fault
  // The queue drains at the shaped rate and the port sends again.
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(port.send(make_can_frame(0x112, {})), CanIo::ok);
  std::printf("short TX queue: %llu sent, %llu busy (ENOBUFS)\n",
              static_cast<unsigned long long>(ok), static_cast<unsigned long long>(busy));
}

}  // namespace
}  // namespace teleassist::drivers
