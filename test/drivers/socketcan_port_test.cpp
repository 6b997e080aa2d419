// SocketCanPort: runs against vcan0 where the kernel has AF_CAN, else skips with the reason;
// the opening errors are tested everywhere.
#include "teleassist/drivers/socketcan_port.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <net/if.h>

#include <chrono>
#include <string>
#include <thread>

#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/drivers/can_port_factory.hpp"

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

}  // namespace
}  // namespace teleassist::drivers
