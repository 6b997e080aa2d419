// `teleassist preflight`'s CAN, shm, DDS and deadman checks (tools/teleassist/preflight_checks)
// on made-up `ip -details -json link` outputs, shm directories and profiles; and the command on
// this machine, which is not a commissioned robot PC (no PREEMPT_RT): exit 1, every failure
// with its fix.
#include "preflight_checks.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "cli_fixture.hpp"

namespace teleassist::app {
namespace {

namespace fs = std::filesystem;
using rt_core::CheckVerdict;
using ::testing::HasSubstr;

// ip -details -json link show dev can0 of a PEAK/Kvaser channel (iproute2 6.1), trimmed.
std::string can_link(const std::string& flags, const std::string& state, int bitrate,
                     int txqlen = 10, int tec = 0, int rec = 0) {
  return "[{\"ifindex\":5,\"ifname\":\"can0\",\"flags\":[" + flags +
         "],\"mtu\":16,\"qdisc\":\"pfifo_fast\",\"operstate\":\"UP\",\"txqlen\":" +
         std::to_string(txqlen) +
         ",\"link_type\":\"can\",\"linkinfo\":{\"info_kind\":\"can\",\"info_data\":{\"ctrlmode\":"
         "[\"BERR-REPORTING\"],\"state\":\"" +
         state + "\",\"berr_counter\":{\"tx\":" + std::to_string(tec) +
         ",\"rx\":" + std::to_string(rec) +
         "},\"restart_ms\":100,\"bittiming\":{\"bitrate\":" + std::to_string(bitrate) +
         ",\"sample_point\":\"0.875\",\"tq\":12,\"prop_seg\":34,\"phase_seg1\":35,"
         "\"phase_seg2\":10,\"sjw\":1}}}}]";
}
constexpr const char* kUp = "\"NOARP\",\"UP\",\"LOWER_UP\"";

config::CanParameters one_bus(const std::string& uri) {
  config::CanParameters can;
  can.buses.push_back({.name = "master0", .uri = uri, .bitrate_bps = 1000000});
  return can;
}

rt_core::SystemCheck can_check(const std::optional<std::string>& json,
                               const std::string& uri = "socketcan:can0") {
  const auto checks = check_can(one_bus(uri), [&json](const std::string&) { return json; });
  EXPECT_EQ(checks.size(), 1U);
  return checks.at(0);
}

TEST(PreflightCan, AnUpErrorActiveBusAtTheConfiguredBitratePasses) {
  const auto c = can_check(can_link(kUp, "ERROR-ACTIVE", 1000000));
  EXPECT_EQ(c.verdict, CheckVerdict::pass) << c.detail;
  EXPECT_EQ(c.name, "can.master0");
  EXPECT_THAT(c.detail, HasSubstr("can0: up, 1000000 bit/s, ERROR-ACTIVE, TEC 0 REC 0"));
}

TEST(PreflightCan, AMissingInterfaceFails) {
  const auto c = can_check(std::nullopt);
  EXPECT_EQ(c.verdict, CheckVerdict::fail);
  EXPECT_THAT(c.detail, HasSubstr("no network interface 'can0'"));
  EXPECT_THAT(c.fix, HasSubstr(".link file"));
}

TEST(PreflightCan, ADownInterfaceFailsWithTheCommandsToBringItUp) {
  const auto c = can_check(can_link("\"NOARP\"", "STOPPED", 1000000));
  EXPECT_EQ(c.verdict, CheckVerdict::fail);
  EXPECT_THAT(c.detail, HasSubstr("the interface is down"));
  EXPECT_THAT(c.fix, HasSubstr("ip link set can0 type can bitrate 1000000"));
}

TEST(PreflightCan, AWrongBitrateFails) {
  const auto c = can_check(can_link(kUp, "ERROR-ACTIVE", 500000));
  EXPECT_EQ(c.verdict, CheckVerdict::fail);
  EXPECT_THAT(c.detail, HasSubstr("bitrate 500000 bit/s, the config says 1000000"));
}

TEST(PreflightCan, ErrorPassiveIsAWarningWithTheCountersAndBusOffFails) {
  const auto passive = can_check(can_link(kUp, "ERROR-PASSIVE", 1000000, 4, 136, 0));
  EXPECT_EQ(passive.verdict, CheckVerdict::warn);
  EXPECT_THAT(passive.detail, HasSubstr("ERROR-PASSIVE, TEC 136 REC 0"));
  EXPECT_THAT(passive.fix, HasSubstr("terminated"));
  const auto off = can_check(can_link(kUp, "BUS-OFF", 1000000, 4, 256, 0));
  EXPECT_EQ(off.verdict, CheckVerdict::fail);
  EXPECT_THAT(off.detail, HasSubstr("controller BUS-OFF"));
}

TEST(PreflightCan, ALongTransmitQueueIsAWarning) {
  const auto c = can_check(can_link(kUp, "ERROR-ACTIVE", 1000000, 1000));
  EXPECT_EQ(c.verdict, CheckVerdict::warn);
  EXPECT_THAT(c.detail,
              HasSubstr("txqueuelen 1000 > tx_queue_frames 64: after a stall the queue replays "
                        "about 500"));
  EXPECT_THAT(c.fix, HasSubstr("ip link set can0 txqueuelen N"));
}

TEST(PreflightCan, VirtualAndNonCanInterfacesFail) {
  const std::string vcan =
      "[{\"ifindex\":3,\"ifname\":\"can0\",\"flags\":[\"NOARP\",\"UP\",\"LOWER_UP\"],"
      "\"txqlen\":10,\"link_type\":\"can\",\"linkinfo\":{\"info_kind\":\"vcan\"}}]";
  EXPECT_THAT(can_check(vcan).detail, HasSubstr("a virtual CAN bus (vcan)"));
  EXPECT_EQ(can_check(vcan).verdict, CheckVerdict::fail);
  const std::string ether =
      "[{\"ifindex\":2,\"ifname\":\"can0\",\"flags\":[\"UP\"],\"txqlen\":1000,"
      "\"link_type\":\"ether\"}]";
  EXPECT_THAT(can_check(ether).detail,
              HasSubstr("not a CAN interface (hardware type 1, CAN is ARPHRD_CAN 280)"));
}

TEST(PreflightCan, AnInterfaceNameAShellWouldInterpretIsNeverQueried) {
  bool queried = false;
  const auto checks = check_can(one_bus("socketcan:can0;reboot"), [&](const std::string&) {
    queried = true;
    return std::optional<std::string>{};
  });
  EXPECT_FALSE(queried);
  EXPECT_EQ(checks.at(0).verdict, CheckVerdict::fail);
  EXPECT_FALSE(ip_link_json("x;true").has_value());
}

TEST(PreflightCan, SimulatedBusesAreWarnings) {
  const auto c = can_check(std::nullopt, "shm:teleassist-can0");
  EXPECT_EQ(c.verdict, CheckVerdict::warn);
  EXPECT_THAT(c.detail, HasSubstr("a simulated bus"));
}

class PreflightFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("teleassist_preflight_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(PreflightFiles, TheEventStreamSegmentFitsAndAnExistingOneIsReported) {
  config::IpcParameters ipc;
  ipc.event_stream.name = "/ta-preflight-events";
  auto checks = check_shm(ipc, dir_);
  ASSERT_EQ(checks.size(), 1U);
  EXPECT_EQ(checks[0].verdict, CheckVerdict::pass) << checks[0].detail;
  std::ofstream(dir_ / "ta-preflight-events") << "x";
  checks = check_shm(ipc, dir_);
  EXPECT_EQ(checks[0].verdict, CheckVerdict::warn);
  EXPECT_THAT(checks[0].detail, HasSubstr("ta-preflight-events exists"));
  // Far more than any tmpfs has free.
  ipc.event_stream.event_capacity = std::int64_t{1} << 50;
  EXPECT_EQ(check_shm(ipc, dir_)[0].verdict, CheckVerdict::fail);
  EXPECT_EQ(check_shm(ipc, dir_ / "missing")[0].verdict, CheckVerdict::fail);
}

TEST_F(PreflightFiles, DomainZeroFailsAndTheShippedProfileIsLoopbackOnly) {
  config::DdsParameters dds;
  dds.profile = fs::path(TELEASSIST_SOURCE_DIR) / "config/dds/cyclonedds-loopback.xml";
  auto checks = check_dds(dds);
  ASSERT_EQ(checks.size(), 2U);
  EXPECT_EQ(checks[0].verdict, CheckVerdict::fail);
  EXPECT_THAT(checks[0].detail, HasSubstr("ROS 2's default domain"));
  EXPECT_THAT(checks[0].fix, HasSubstr("site-specific ipc.dds.domain_id"));
  EXPECT_EQ(checks[1].verdict, CheckVerdict::pass);
  EXPECT_THAT(checks[1].detail, HasSubstr("loopback only"));
  dds.domain_id = 17;
  EXPECT_EQ(check_dds(dds)[0].verdict, CheckVerdict::pass);
}

TEST_F(PreflightFiles, ANetworkProfileWithMulticastIsAWarningNamingTheFirewall) {
  config::DdsParameters dds;
  dds.domain_id = 17;
  dds.profile = dir_ / "net.xml";
  std::ofstream(dds.profile)
      << "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"eno2\"/>"
         "</Interfaces></General></Domain></CycloneDDS>\n";
  const auto c = check_dds(dds)[1];
  EXPECT_EQ(c.verdict, CheckVerdict::warn);
  EXPECT_THAT(c.detail, HasSubstr("DDS on a network interface"));
  EXPECT_THAT(c.detail, HasSubstr("multicast is allowed"));
  EXPECT_THAT(c.fix, HasSubstr("IPAddressAllow="));
  dds.profile = dir_ / "missing.xml";
  EXPECT_EQ(check_dds(dds)[1].verdict, CheckVerdict::fail);
}

TEST(PreflightDeadman, AcceptingTheSimulatorsOperatorInputFails) {
  config::SafetyParameters s;
  s.console_writer = "teleassist-hil";
  const auto c = check_deadman(s).at(1);
  EXPECT_EQ(c.name, "safety.console_writer");
  EXPECT_EQ(c.verdict, CheckVerdict::fail);
  EXPECT_THAT(c.detail, HasSubstr("deadman is always held"));
  EXPECT_THAT(c.fix, HasSubstr("safety.console_writer: teleassist-console"));
  s.console_writer = "teleassist-console";
  EXPECT_EQ(check_deadman(s).at(1).verdict, CheckVerdict::pass);
}

TEST(PreflightDeadman, NotRequiringTheDeadmanFails) {
  config::SafetyParameters s;
  s.console_writer = "teleassist-console";
  EXPECT_EQ(check_deadman(s).at(0).verdict, CheckVerdict::pass);
  s.require_deadman = false;
  const auto c = check_deadman(s).at(0);
  EXPECT_EQ(c.verdict, CheckVerdict::fail);
  EXPECT_THAT(c.fix, HasSubstr("STO"));
}

class PreflightCli : public test::CliTest {
 protected:
  PreflightCli() : CliTest(TELEASSIST_CLI " preflight") {}
};

// Issue 17: `teleassist preflight` on this machine (a non-PREEMPT_RT VM with shm: buses in the
// shipped 1-DOF config) prints what fails and why and exits 1.
TEST_F(PreflightCli, OnThisMachineItFailsNamingPreemptRtAndEachFix) {
  if (std::ifstream("/sys/kernel/realtime").good()) {
    GTEST_SKIP() << "this machine runs a PREEMPT_RT kernel";
  }
  const auto r =
      run("--config " + std::string(TELEASSIST_SOURCE_DIR) + "/config/sliding_object_1dof.yaml");
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("[FAIL] kernel.preempt_rt: this kernel is not PREEMPT_RT"));
  EXPECT_THAT(r.out, HasSubstr("fix: boot a PREEMPT_RT kernel"));
  EXPECT_THAT(r.out, HasSubstr("[FAIL] dds.domain"));
  EXPECT_THAT(r.out, HasSubstr("[FAIL] safety.console_writer"));  // a HIL bench config
  EXPECT_THAT(r.out, HasSubstr("[warn] can.master: shm:teleassist-can0: a simulated bus"));
  EXPECT_THAT(r.out, HasSubstr("NO-GO"));
}

TEST_F(PreflightCli, ABadConfigurationIsBadInput) {
  const auto missing = run("--config " + (dir_ / "missing.yaml").string());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("missing.yaml"));
  EXPECT_EQ(run("").exit_code, 2);  // --config is required
  const auto help = run("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_THAT(help.out, HasSubstr("PREEMPT_RT"));
}

}  // namespace
}  // namespace teleassist::app
