// SocketCanPort: runs against vcan0 where the kernel has AF_CAN, else skips with the reason;
// the opening errors are tested everywhere. The issue-16 tests (TX backlog bound from the own
// echo, error frames consumed one at a time, FD frames and the FDF flag, link down/up ending
// bus-off) need the kernel; their logic is also tested without it in can_error_filter_test.cpp.
#include "teleassist/drivers/socketcan_port.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>

#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/can_port_factory.hpp"
#include "teleassist/drivers/candump.hpp"

namespace teleassist::drivers {
namespace {

using ::testing::HasSubstr;

std::string open_error(std::string_view iface) {
  try {
    SocketCanPort port(iface);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "opened without error";
}

bool have_vcan0(std::string* reason) {
  if (!SocketCanPort::available(reason)) return false;
  if (::if_nametoindex("vcan0") == 0) {
    *reason =
        "AF_CAN works but there is no vcan0 (sudo ip link add dev vcan0 type vcan && sudo "
        "ip link set up vcan0)";
    return false;
  }
  return true;
}

TEST(SocketCanPort, OpeningWithoutAfCanNamesUriAndErrno) {
  std::string reason;
  if (SocketCanPort::available(&reason)) {
    // With AF_CAN the failure to test is the missing interface.
    EXPECT_THAT(open_error("nosuchcan7"),
                HasSubstr("socketcan:nosuchcan7: if_nametoindex(\"nosuchcan7\") failed"));
    EXPECT_THAT(open_error("nosuchcan7"), HasSubstr("errno"));
    return;
  }
  EXPECT_THAT(reason, HasSubstr("AF_CAN not available in this kernel (socket(PF_CAN) failed: "));
  const std::string message = open_error("can0");
  EXPECT_THAT(message, HasSubstr("socketcan:can0: socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: "));
  EXPECT_THAT(message, HasSubstr("(errno 97)"));  // EAFNOSUPPORT
  EXPECT_THAT(message, HasSubstr("AF_CAN not available in this kernel"));
}

TEST(SocketCanPort, BadInterfaceNamesAreRejectedBeforeTheKernel) {
  EXPECT_THAT(open_error(""), HasSubstr("socketcan:: expected a network interface name"));
  EXPECT_THAT(open_error("a-very-long-interface-name"),
              HasSubstr("expected a network interface name of 1 to 15 characters"));
}

TEST(SocketCanPort, FactoryErrorNamesTheBus) {
  config::CanBusParameters bus;
  bus.name = "master_a";
  bus.uri = "socketcan:nosuchcan7";
  try {
    (void)open_can_port(bus);
    ADD_FAILURE() << "opened";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("CAN bus 'master_a': socketcan:nosuchcan7: "));
  }
}

class SocketCanVcan : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string reason;
    if (!have_vcan0(&reason)) GTEST_SKIP() << reason;
  }
};

CanFrame receive_within(CanPort& port, std::chrono::milliseconds timeout, CanIo& io) {
  CanFrame f;
  const auto end = std::chrono::steady_clock::now() + timeout;
  do {
    io = port.receive(f);
    if (io == CanIo::ok) return f;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  } while (std::chrono::steady_clock::now() < end);
  return f;
}

TEST_F(SocketCanVcan, FramesTravelBetweenTwoSocketsWithTimestamps) {
  SocketCanPort a("vcan0");
  SocketCanPort b("vcan0");
  const std::uint8_t bytes[] = {0xDE, 0xAD, 0xBE, 0xEF};
  const std::int64_t before = monotonic_now_ns();
  ASSERT_EQ(a.send(make_can_frame(0x123, bytes)), CanIo::ok);
  CanIo io = CanIo::empty;
  const CanFrame f = receive_within(b, std::chrono::milliseconds(500), io);
  ASSERT_EQ(io, CanIo::ok);
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_EQ(f.length, 4);
  EXPECT_EQ(f.data[3], 0xEF);
  // Monotonic domain: not before the send (allow 50 ms of wall-clock adjustment).
  EXPECT_GT(f.timestamp_ns, before - 50'000'000);
  EXPECT_EQ(b.counters().rx_frames, 1u);
}

TEST_F(SocketCanVcan, KernelFiltersApply) {
  SocketCanPort a("vcan0");
  SocketCanPort b("vcan0");
  ASSERT_TRUE(b.set_filters(std::array{CanFilter{0x185, kCanSffMask | kCanEffFlag}}));
  ASSERT_EQ(a.send(make_can_frame(0x186, {})), CanIo::ok);
  ASSERT_EQ(a.send(make_can_frame(0x185, {})), CanIo::ok);
  CanIo io = CanIo::empty;
  const CanFrame f = receive_within(b, std::chrono::milliseconds(500), io);
  ASSERT_EQ(io, CanIo::ok);
  EXPECT_EQ(f.id, 0x185u);
  CanFrame none;
  EXPECT_EQ(b.receive(none), CanIo::empty);
}

TEST_F(SocketCanVcan, InvalidFramesAreRefused) {
  SocketCanPort a("vcan0");
  CanFrame f;
  f.length = 9;
  EXPECT_EQ(a.send(f), CanIo::invalid);
  f.length = 12;
  f.flags = kCanFdFrame;
  EXPECT_EQ(a.send(f), CanIo::invalid);  // FD not enabled
  EXPECT_EQ(a.send(make_can_error_frame(kCanErrBusOff)), CanIo::invalid);
}

// ---- issue 16: kernel behaviour (run on vcan by the PREEMPT_RT VM test; skip without AF_CAN) --

// Item 4: send() == ok only means "queued". With a backlog limit the port counts the echo of
// its own frames (CAN_RAW_RECV_OWN_MSGS, MSG_CONFIRM) and refuses frames beyond the limit
// until the echoes confirm the earlier ones. vcan echoes at once, so the echoes wait in the
// socket until receive() takes them: exactly the state of a congested bus.
TEST_F(SocketCanVcan, TxBacklogLimitRefusesUntilTheEchoesConfirm) {
  SocketCanPort a("vcan0", {.tx_backlog_limit_frames = 2});
  SocketCanPort b("vcan0");
  ASSERT_EQ(a.send(make_can_frame(0x201, {})), CanIo::ok);
  ASSERT_EQ(a.send(make_can_frame(0x080, {})), CanIo::ok);
  EXPECT_EQ(a.tx_in_flight(), 2U);
  EXPECT_EQ(a.send(make_can_frame(0x202, {})), CanIo::busy);  // would be sent late: dropped
  EXPECT_EQ(a.counters().tx_busy, 1U);
  // The echoes are consumed (not returned as received frames) and confirm both frames.
  CanFrame f;
  int consumed = 0;
  for (int i = 0; i < 100 && a.tx_in_flight() > 0; ++i) {
    const CanIo io = a.receive(f);
    if (io == CanIo::consumed) ++consumed;
    if (io == CanIo::empty) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    EXPECT_NE(io, CanIo::ok) << "an own frame was returned as received";
  }
  EXPECT_EQ(consumed, 2);
  EXPECT_EQ(a.tx_in_flight(), 0U);
  EXPECT_EQ(a.send(make_can_frame(0x203, {})), CanIo::ok);
  // The other socket saw what went out, and not the refused frame.
  CanIo io = CanIo::empty;
  EXPECT_EQ(receive_within(b, std::chrono::milliseconds(500), io).id, 0x201U);
  EXPECT_EQ(receive_within(b, std::chrono::milliseconds(500), io).id, 0x080U);
  EXPECT_EQ(receive_within(b, std::chrono::milliseconds(500), io).id, 0x203U);
}

// Item 11: error frames are returned as `consumed` one by one, so the router's max_frames
// bounds a storm. vcan has no controller: a raw socket sends the error frames.
TEST_F(SocketCanVcan, ErrorFramesAreConsumedOneAtATime) {
  SocketCanPort port("vcan0");
  SocketCanPort injector("vcan0");
  can_frame err{};
  err.can_id = CAN_ERR_FLAG | CAN_ERR_PROT;
  err.len = CAN_ERR_DLC;
  for (int i = 0; i < 20; ++i) {
    if (::write(injector.native_handle(), &err, sizeof(err)) != static_cast<ssize_t>(sizeof(err))) {
      GTEST_SKIP() << "this kernel does not loop back error frames written to vcan";
    }
  }
  ASSERT_EQ(injector.send(make_can_frame(0x181, {})), CanIo::ok);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  CanNodeRouter<1> router(port);
  EXPECT_EQ(router.receive_all(0, 5), 5U);
  EXPECT_EQ(port.counters().error_frames, 5U);
  EXPECT_EQ(router.receive_all(0, 100), 16U);
  EXPECT_EQ(port.counters().error_frames, 20U);
  EXPECT_EQ(port.counters().rx_frames, 1U);
}

// Item 11: Linux 6.x sets CANFD_FDF on received FD frames; a candump -L line of such a frame
// ("##5") parses back to the frame. Needs an FD-capable vcan (mtu 72).
TEST_F(SocketCanVcan, FdFramesAndTheirCandumpLinesRoundTrip) {
  std::string reason;
  try {
    SocketCanPort a("vcan0", {.fd = true});
    SocketCanPort b("vcan0", {.fd = true});
    CanFrame f = make_can_frame(0x123, {});
    f.flags = kCanFdFrame | kCanFdBrs;
    f.length = 12;
    for (std::uint8_t i = 0; i < 12; ++i) f.data[i] = i;
    const CanIo sent = a.send(f);
    if (sent != CanIo::ok)
      GTEST_SKIP() << "vcan0 is not FD-capable (sudo ip link set vcan0 mtu 72)";
    CanIo io = CanIo::empty;
    const CanFrame r = receive_within(b, std::chrono::milliseconds(500), io);
    ASSERT_EQ(io, CanIo::ok);
    EXPECT_TRUE(r.fd());
    EXPECT_EQ(r.length, 12);
    CandumpRecord rec;
    std::string why;
    ASSERT_TRUE(parse_candump_line("(1.000000) vcan0 123##5000102030405060708090A0B", rec, why))
        << why;
    EXPECT_EQ(rec.frame.length, r.length);
    EXPECT_EQ(rec.frame.flags & kCanFdBrs, kCanFdBrs);
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << e.what();
  }
}

// Item 8: after a bus-off with restart-ms 0, `ip link set down/up` restarts the controller and
// sends no error frame; the port sees the link go down (ENETDOWN / IFF_UP) and up again. vcan
// has no bus-off, so the test drives the port into bus-off with ENETDOWN itself. Needs
// CAP_NET_ADMIN (the VM test runs as root).
TEST_F(SocketCanVcan, LinkDownThenUpEndsBusOff) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to set vcan0 down and up";
  SocketCanPort port("vcan0");
  ASSERT_EQ(std::system("ip link set vcan0 down"), 0);  // NOLINT(concurrency-mt-unsafe)
  EXPECT_EQ(port.send(make_can_frame(0x201, {})), CanIo::bus_off);
  EXPECT_EQ(port.state(), CanBusState::bus_off);
  EXPECT_EQ(port.send(make_can_frame(0x201, {})), CanIo::bus_off);
  ASSERT_EQ(std::system("ip link set vcan0 up"), 0);  // NOLINT(concurrency-mt-unsafe)
  EXPECT_EQ(port.send(make_can_frame(0x201, {})), CanIo::ok);
  EXPECT_EQ(port.state(), CanBusState::error_active);
}

// The link is checked at open (can_link.hpp): a vcan that is down, or an interface that is not
// CAN, is refused before anything is sent, with a message naming the interface, what was found
// and the fix. Needs CAP_NET_ADMIN to set vcan0 down (the VM test runs as root).
TEST_F(SocketCanVcan, ADownOrNonCanInterfaceIsRefusedAtOpenNamingTheFix) {
  EXPECT_THAT(open_error("lo"), HasSubstr("socketcan:lo: not a CAN interface (hardware type 772"));
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to set vcan0 down";
  ASSERT_EQ(std::system("ip link set vcan0 down"), 0);  // NOLINT(concurrency-mt-unsafe)
  const std::string down = open_error("vcan0");
  ASSERT_EQ(std::system("ip link set vcan0 up"), 0);  // NOLINT(concurrency-mt-unsafe)
  EXPECT_THAT(down, HasSubstr("socketcan:vcan0: the interface is down — ip link set vcan0"));
  EXPECT_THAT(down, HasSubstr("ip link set vcan0 up"));
  EXPECT_EQ(open_error("vcan0"), "opened without error");
}

}  // namespace
}  // namespace teleassist::drivers
