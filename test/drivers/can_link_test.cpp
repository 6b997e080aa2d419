// The link checks SocketCanPort makes at open (can_link.hpp), on a fake /sys/class/net: the
// interface exists, is CAN, is up, and a controller runs the configured bit rate. The live
// SocketCAN side (a down vcan refused at open) runs in the PREEMPT_RT VM
// (SocketCanVcan.ADownOrNonCanInterfaceIsRefusedAtOpenNamingTheFix).
#include "teleassist/drivers/can_link.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace teleassist::drivers {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

class FakeSysfsNet : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("teleassist_sysfs_" +
             std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  // /sys/class/net/<name>/{type,flags} as the kernel writes them ("280\n", "0x1\n").
  void add(const std::string& name, const std::string& type, const std::string& flags) const {
    fs::create_directories(root_ / name);
    std::ofstream(root_ / name / "type") << type << "\n";
    std::ofstream(root_ / name / "flags") << flags << "\n";
  }
  fs::path root_;
};

TEST_F(FakeSysfsNet, AnUpCanInterfaceIsReadAsUpAndCan) {
  add("can0", "280", "0x40081");  // IFF_UP | IFF_NOARP | IFF_ECHO, as a real channel
  const CanLinkStatus link = read_can_link_sysfs(root_, "can0");
  EXPECT_TRUE(link.exists);
  EXPECT_TRUE(link.up);
  EXPECT_EQ(link.hardware_type, kArphrdCan);
  EXPECT_THAT(can_link_problems(link, "can0", 1000000), IsEmpty());
}

TEST_F(FakeSysfsNet, ADownInterfaceIsRefusedWithTheCommandToBringItUp) {
  add("vcan0", "280", "0x80");  // IFF_NOARP only: down
  const CanLinkStatus link = read_can_link_sysfs(root_, "vcan0");
  EXPECT_FALSE(link.up);
  const auto problems = can_link_problems(link, "vcan0", 1000000);
  ASSERT_EQ(problems.size(), 1U);
  EXPECT_EQ(problems[0].problem, "the interface is down");
  EXPECT_THAT(problems[0].fix, HasSubstr("ip link set vcan0 up"));
}

TEST_F(FakeSysfsNet, AMissingInterfaceIsRefusedNamingIt) {
  const CanLinkStatus link = read_can_link_sysfs(root_, "can7");
  EXPECT_FALSE(link.exists);
  const auto problems = can_link_problems(link, "can7", 1000000);
  ASSERT_EQ(problems.size(), 1U);
  EXPECT_EQ(problems[0].problem, "no network interface 'can7'");
  EXPECT_THAT(problems[0].fix, HasSubstr(".link file"));
  EXPECT_FALSE(read_can_link_sysfs(root_, "../etc").exists);
}

TEST_F(FakeSysfsNet, AnEthernetInterfaceIsNotCan) {
  add("eth0", "1", "0x1003");
  const auto problems = can_link_problems(read_can_link_sysfs(root_, "eth0"), "eth0", 1000000);
  ASSERT_EQ(problems.size(), 1U);
  EXPECT_EQ(problems[0].problem, "not a CAN interface (hardware type 1, CAN is ARPHRD_CAN 280)");
  EXPECT_THAT(problems[0].fix, HasSubstr("socketcan:eth0 must name a CAN interface"));
}

TEST_F(FakeSysfsNet, MalformedFilesNameTheFileAndWhatWasExpected) {
  add("can0", "CAN", "0x1");
  EXPECT_THAT([&] { (void)read_can_link_sysfs(root_, "can0"); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("can0/type: expected a decimal number, got 'CAN'")));
  add("can1", "280", "up");
  EXPECT_THAT([&] { (void)read_can_link_sysfs(root_, "can1"); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("can1/flags: expected a hexadecimal number, got 'up'")));
  fs::create_directories(root_ / "can2");
  EXPECT_THAT([&] { (void)read_can_link_sysfs(root_, "can2"); },
              ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("can2/type: cannot read")));
}

// A controller's bit timing (rtnetlink IFLA_CAN_BITTIMING) must be the configured bit rate; a
// virtual bus has none and is not checked.
TEST(CanLinkProblems, AControllerAtAnotherOrNoBitrateIsRefused) {
  CanLinkStatus controller{.exists = true,
                           .up = true,
                           .hardware_type = kArphrdCan,
                           .kind = "can",
                           .bitrate_bps = 500000};
  auto problems = can_link_problems(controller, "arm_m_j1", 1000000);
  ASSERT_EQ(problems.size(), 1U);
  EXPECT_EQ(problems[0].problem, "bitrate 500000 bit/s, the config says 1000000");
  EXPECT_THAT(problems[0].fix, HasSubstr("ip link set arm_m_j1 type can bitrate 1000000"));
  controller.bitrate_bps.reset();
  problems = can_link_problems(controller, "arm_m_j1", 1000000);
  ASSERT_EQ(problems.size(), 1U);
  EXPECT_EQ(problems[0].problem, "no bit timing set");
  controller.bitrate_bps = 1000000;
  EXPECT_THAT(can_link_problems(controller, "arm_m_j1", 1000000), IsEmpty());
  controller.up = false;
  controller.bitrate_bps = 250000;
  EXPECT_EQ(can_link_problems(controller, "arm_m_j1", 1000000).size(), 2U);  // down, bitrate
  const CanLinkStatus vcan{.exists = true,
                           .up = true,
                           .hardware_type = kArphrdCan,
                           .kind = "vcan",
                           .bitrate_bps = std::nullopt};
  EXPECT_THAT(can_link_problems(vcan, "vcan0", 1000000), IsEmpty());
}

// On this host (any kernel): a name that is no interface reads as missing; the loopback is
// there, up and not CAN.
TEST(CanLinkLive, TheLoopbackIsUpAndNotCan) {
  EXPECT_FALSE(read_can_link("nosuchcan7").exists);
  const CanLinkStatus lo = read_can_link("lo");
  if (!lo.exists) GTEST_SKIP() << "no /sys/class/net/lo here";
  EXPECT_TRUE(lo.up);
  EXPECT_EQ(lo.hardware_type, 772U);  // ARPHRD_LOOPBACK
}

}  // namespace
}  // namespace teleassist::drivers
