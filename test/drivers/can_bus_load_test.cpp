// The shipped bus layouts keep every bus under 70 % by the worst-case bit-time model, and
// open_can_port() opens every scheme from the configuration.
#include "teleassist/drivers/can_bus_load.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "teleassist/config/loader.hpp"
#include "teleassist/drivers/can_port_factory.hpp"
#include "teleassist/drivers/shm_can_port.hpp"

namespace teleassist::drivers {
namespace {

using ::testing::HasSubstr;

TEST(CanBusLoad, TheModelOfOneDriveAndOneJr3) {
  config::CanParameters can;
  can.buses.push_back({.name = "a", .uri = "mem:a"});
  can.drives.push_back({.bus = "a", .node_id = 1});
  auto load = estimate_can_bus_load(can, 1000.0);
  ASSERT_EQ(load.size(), 1u);
  // SYNC 55 + RPDO1 115 + TPDO1 115 + TPDO2 95 bits + heartbeat 65 bits / 100 cycles.
  EXPECT_NEAR(load[0].wire_time_per_cycle_s, (55 + 115 + 115 + 95 + 0.65) * 1e-6, 1e-12);
  can.jr3.push_back({.bus = "a", .node_id = 16, .acquisition = config::Jr3Acquisition::sync});
  load = estimate_can_bus_load(can, 1000.0);
  // In sync mode one FORCES + MOMENTS pair (2 × 135 bits) per SYNC.
  EXPECT_NEAR(load[0].load, (380.65 + 270) / 1000.0, 1e-9);
  EXPECT_EQ(load[0].drives, 1);
  EXPECT_EQ(load[0].jr3, 1);
  // A second drive breaks the 70 % limit: why every joint has its own bus.
  can.jr3.clear();
  can.drives.push_back({.joint = 1, .bus = "a", .node_id = 2});
  EXPECT_GT(estimate_can_bus_load(can, 1000.0)[0].load, kCanLoadLimit);
  // At half the bit rate the load doubles.
  can.drives.pop_back();
  const double full = estimate_can_bus_load(can, 1000.0)[0].load;
  can.buses[0].bitrate_bps = 500'000;
  EXPECT_NEAR(estimate_can_bus_load(can, 1000.0)[0].load, 2 * full, 1e-9);
}

// Issue 16 item 2: the firmware answers every SYNC while acquisition runs, in START_ASYNC mode
// too, so an async JR3 on a bus with a SYNC producer sends its periodic pairs and one pair per
// SYNC: 92 % on a drive bus, over the 70 % rule. Without a SYNC on the bus it is the period only.
TEST(CanBusLoad, AnAsyncJr3OnASyncBusAlsoAnswersEverySync) {
  config::CanParameters can;
  can.buses.push_back({.name = "a", .uri = "mem:a"});
  can.drives.push_back({.bus = "a", .node_id = 1});
  can.jr3.push_back({.bus = "a", .node_id = 16, .acquisition = config::Jr3Acquisition::async});
  auto load = estimate_can_bus_load(can, 1000.0);
  EXPECT_NEAR(load[0].load, (380.65 + 270 + 270) / 1000.0, 1e-9);
  EXPECT_GT(load[0].load, kCanLoadLimit);
  // At 500 Hz sampling: 0.5 periodic pairs + 1 SYNC answer per cycle.
  can.jr3[0].sample_period_s = 0.002;
  EXPECT_NEAR(estimate_can_bus_load(can, 1000.0)[0].load, (380.65 + 135 + 270) / 1000.0, 1e-9);
  // The JR3 alone on a bus: no SYNC producer, the periodic pairs only.
  can.drives.clear();
  can.jr3[0].sample_period_s = 0.001;
  EXPECT_NEAR(estimate_can_bus_load(can, 1000.0)[0].load, 270 / 1000.0, 1e-9);
}

TEST(CanBusLoad, ShippedConfigsStayUnderSeventyPercent) {
  const std::filesystem::path dir = std::filesystem::path(TELEASSIST_SOURCE_DIR) / "config";
  int buses = 0;
  for (const char* name : {"hard_drive.yaml", "sliding_object_1dof.yaml"}) {
    const config::Configuration c = config::load_configuration(dir / name);
    const auto loads = estimate_can_bus_load(c.can, c.scenario.sample_rate_hz);
    ASSERT_FALSE(loads.empty()) << name;
    int drives = 0;
    int jr3 = 0;
    for (const auto& l : loads) {
      EXPECT_LT(l.load, kCanLoadLimit) << name << " bus " << l.bus;
      drives += l.drives;
      jr3 += l.jr3;
      ++buses;
    }
    EXPECT_EQ(static_cast<std::size_t>(drives), c.can.drives.size()) << name;
    EXPECT_EQ(static_cast<std::size_t>(jr3), c.can.jr3.size()) << name;
  }
  EXPECT_EQ(buses, 16);
}

TEST(CanPortFactory, OpensMemAndShmPortsFromTheConfiguration) {
  config::CanBusParameters mem{.name = "sim", .uri = "mem:factory-test"};
  auto a = open_can_port(mem);
  auto b = open_can_port(mem);
  EXPECT_EQ(a->uri(), "mem:factory-test");
  CanFrame f = make_can_frame(0x181, {});
  ASSERT_EQ(a->send(f), CanIo::ok);
  ASSERT_EQ(b->receive(f), CanIo::ok);  // same process, same bus

  const std::string name = "teleassist-test-factory-" + std::to_string(::getpid());
  config::CanBusParameters shm{.name = "hil", .uri = "shm:" + name, .rx_queue_frames = 32};
  {
    auto c = open_can_port(shm);
    auto d = open_can_port(shm);
    EXPECT_EQ(c->uri(), "shm:" + name);
    ASSERT_EQ(c->send(make_can_frame(0x201, {})), CanIo::ok);
    ASSERT_EQ(d->receive(f), CanIo::ok);
    EXPECT_EQ(f.id, 0x201u);
  }
  ShmCanPort::remove(name);
}

TEST(CanPortFactory, BadUrisNameTheBusAndTheExpectation) {
  const auto message = [](std::string uri) {
    try {
      (void)open_can_port({.name = "arm", .uri = std::move(uri)});
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("opened");
  };
  EXPECT_EQ(message("can0"),
            "CAN bus 'arm': uri 'can0' has no scheme, expected socketcan:IFACE, shm:NAME or "
            "mem:NAME");
  EXPECT_THAT(message("tcp:x"), HasSubstr("has the unknown scheme 'tcp'"));
  EXPECT_THAT(message("shm:"), HasSubstr("has an empty name"));
  EXPECT_THAT(message("mem:a/b"), HasSubstr("has a '/' in the name"));
  const auto parsed = parse_can_uri("socketcan:can3", "x");
  EXPECT_EQ(parsed.scheme, CanUriScheme::socketcan);
  EXPECT_EQ(parsed.name, "can3");
}

TEST(CanPortFactory, OptionsFollowTheConfiguration) {
  config::CanBusParameters bus;
  bus.bitrate_bps = 500'000;
  bus.data_bitrate_bps = 2'000'000;
  bus.rx_queue_frames = 100;
  bus.tx_queue_frames = 7;
  const CanBusOptions o = can_bus_options(bus, 2'000'000);
  EXPECT_EQ(o.bitrate_bps, 500'000);
  EXPECT_EQ(o.data_bitrate_bps, 2'000'000);
  EXPECT_EQ(o.budget_period_ns, 2'000'000);
  EXPECT_EQ(o.rx_queue_frames, 100u);
  EXPECT_EQ(o.tx_queue_frames, 7u);
}

}  // namespace
}  // namespace teleassist::drivers
