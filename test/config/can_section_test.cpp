// The `can` section: buses, drives and JR3 sensors, every validation error path.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "config_test_support.hpp"
#include "teleassist/config/loader.hpp"

namespace teleassist::config {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr const char* kHead = "scenario: {name: hard_drive}\ncan:\n";
constexpr const char* kBuses =
    "  buses:\n"
    "    - {name: a, uri: 'shm:bus-a'}\n"
    "    - {name: b, uri: 'socketcan:can1', bitrate_bps: 500000}\n";

std::vector<std::string> errors_of(const std::string& can_body) {
  try {
    (void)load_configuration_from_string(std::string(kHead) + can_body, "can.yaml");
  } catch (const ConfigErrors& e) {
    std::vector<std::string> out;
    for (const auto& error : e.errors()) out.emplace_back(error.what());
    return out;
  }
  return {};
}

TEST(CanSection, ShippedConfigsDescribeTheirDevices) {
  const Configuration hd = load_configuration(test::shipped_config("hard_drive.yaml"));
  EXPECT_EQ(hd.can.buses.size(), 14u);
  EXPECT_EQ(hd.can.drives.size(), 14u);
  EXPECT_EQ(hd.can.jr3.size(), 2u);
  EXPECT_EQ(hd.can.buses[0].uri, "shm:teleassist-can0");
  const Configuration one = load_configuration(test::shipped_config("sliding_object_1dof.yaml"));
  EXPECT_EQ(one.can.drives.size(), 2u);
  EXPECT_EQ(one.can.jr3.size(), 2u);
}

TEST(CanSection, LoadsEveryKeyAndRoundTrips) {
  const std::string text = std::string(kHead) + kBuses +
                           "  drives:\n"
                           "    - {device: slave, joint: 3, bus: b, node_id: 4, counts_per_unit: "
                           "2000.0, heartbeat_period_s: 0.05, heartbeat_timeout_s: 0.2, "
                           "sdo_timeout_s: 0.3, stale_cycles: 7}\n"
                           "  jr3:\n"
                           "    - {device: master, bus: b, node_id: 5, cutoff_hz: 50.0, "
                           "sample_period_s: 0.002, ack_timeout_s: 0.2, settle_s: 1.0, "
                           "stale_cycles: 3, full_scale_forces_n: [200, 200, 400], "
                           "full_scale_moments_nm: [20, 20, 20]}\n";
  const Configuration c = load_configuration_from_string(text, "can.yaml");
  ASSERT_EQ(c.can.buses.size(), 2u);
  EXPECT_EQ(c.can.buses[1].bitrate_bps, 500000);
  EXPECT_EQ(c.can.buses[1].rx_queue_frames, 256);
  ASSERT_EQ(c.can.drives.size(), 1u);
  EXPECT_EQ(c.can.drives[0].device, DeviceRole::slave);
  EXPECT_EQ(c.can.drives[0].joint, 3);
  EXPECT_EQ(c.can.drives[0].counts_per_unit, 2000.0);
  EXPECT_EQ(c.can.drives[0].stale_cycles, 7);
  ASSERT_EQ(c.can.jr3.size(), 1u);
  EXPECT_EQ(c.can.jr3[0].node_id, 5);
  EXPECT_EQ(c.can.jr3[0].sample_period_s, 0.002);
  EXPECT_EQ(c.can.jr3[0].full_scale_forces_n, (std::vector<int>{200, 200, 400}));
  EXPECT_EQ(c.can.jr3[0].full_scale_moments_nm, (std::vector<int>{20, 20, 20}));
  const Configuration again = load_configuration_from_string(to_yaml(c), "again.yaml");
  EXPECT_EQ(again.can, c.can);
}

TEST(CanSection, BusErrors) {
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'ftp:x'}\n"),
              ElementsAre("can.yaml:4:22: can.buses[0].uri: expected a bus URI socketcan:IFACE, "
                          "shm:NAME or mem:NAME, got 'ftp:x' with the unknown scheme 'ftp'"));
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'can0'}\n"),
              ElementsAre(HasSubstr("can.buses[0].uri: expected a bus URI socketcan:IFACE, "
                                    "shm:NAME or mem:NAME, got 'can0' with no scheme")));
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'shm:'}\n"),
              ElementsAre(HasSubstr("got 'shm:' with an empty name")));
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'shm:x/y'}\n"),
              ElementsAre(HasSubstr("got 'shm:x/y' with a '/' in the name")));
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'socketcan:a-very-long-name'}\n"),
              ElementsAre(HasSubstr("with an interface name longer than 15")));
  EXPECT_THAT(errors_of("  buses:\n    - {name: '', uri: 'shm:x'}\n"),
              ElementsAre(HasSubstr("can.buses[0].name: expected a non-empty name")));
  EXPECT_THAT(errors_of("  buses:\n    - {uri: 'shm:x'}\n"),
              ElementsAre(HasSubstr("can.buses[0].name: expected a string, got nothing")));
  EXPECT_THAT(
      errors_of("  buses:\n    - {name: a, uri: 'shm:x'}\n    - {name: a, uri: 'shm:y'}\n"),
      ElementsAre(HasSubstr("can.buses[1].name: expected each bus name at most once, got 'a' "
                            "again")));
  EXPECT_THAT(
      errors_of("  buses:\n    - {name: a, uri: 'shm:x'}\n    - {name: b, uri: 'shm:x'}\n"),
      ElementsAre(HasSubstr("can.buses[1].uri: expected a URI no other bus uses (bus 'a' has "
                            "it), got 'shm:x'")));
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'shm:x', bitrate_bps: 2000000}\n"),
              ElementsAre(HasSubstr("can.buses[0].bitrate_bps: expected an integer in [10000, "
                                    "1000000], got 2000000")));
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'shm:x', data_bitrate_bps: 500000}\n"),
              ElementsAre(HasSubstr("can.buses[0].data_bitrate_bps: expected 0 (classic CAN) or "
                                    "a CAN FD data bit rate >= bitrate_bps (1000000)")));
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'shm:x', rx_queue_frames: 4}\n"),
              ElementsAre(HasSubstr("can.buses[0].rx_queue_frames: expected an integer in [8, "
                                    "65536]")));
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'shm:x', tx_queue_frames: 0}\n"),
              ElementsAre(HasSubstr("can.buses[0].tx_queue_frames")));
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'shm:x', socket_rcvbuf_bytes: -1}\n"),
              ElementsAre(HasSubstr("can.buses[0].socket_rcvbuf_bytes")));
  EXPECT_THAT(errors_of("  buses:\n    - {name: a, uri: 'shm:x', speed: 1}\n"),
              ElementsAre(HasSubstr("can.buses[0].speed: expected one of the keys")));
  EXPECT_THAT(errors_of("  buses: {name: a}\n"),
              ElementsAre(HasSubstr("can.buses: expected a sequence")));
}

std::string drive(const std::string& fields) {
  return "    - {device: master, joint: 0, bus: a, node_id: 1" + fields + "}\n";
}

TEST(CanSection, DriveErrors) {
  const std::string buses = kBuses;
  EXPECT_THAT(
      errors_of(buses + "  drives:\n    - {device: master, joint: 0, bus: c, node_id: 1}\n"),
      ElementsAre("can.yaml:7:39: can.drives[0].bus: expected the name of a bus in "
                  "can.buses (a, b), got 'c'"));
  EXPECT_THAT(errors_of("  drives:\n    - {device: master, joint: 0, bus: c, node_id: 1}\n"),
              ElementsAre(HasSubstr("expected the name of a bus in can.buses ((no buses "
                                    "defined)), got 'c'")));
  EXPECT_THAT(
      errors_of(buses + "  drives:\n    - {device: master, joint: 0, bus: a, node_id: 0}\n"),
      ElementsAre(HasSubstr("can.drives[0].node_id: expected an integer in [1, 127], got "
                            "0")));
  EXPECT_THAT(
      errors_of(buses + "  drives:\n    - {device: master, joint: 0, bus: a, node_id: 128}\n"),
      ElementsAre(HasSubstr("can.drives[0].node_id: expected an integer in [1, 127]")));
  EXPECT_THAT(
      errors_of(buses + "  drives:\n    - {device: master, joint: -1, bus: a, node_id: 1}\n"),
      ElementsAre(HasSubstr("can.drives[0].joint: expected an integer in [0, 9], got -1")));
  EXPECT_THAT(errors_of(buses + "  drives:\n    - {device: robot, joint: 0, bus: a, node_id: 1}\n"),
              ElementsAre(HasSubstr("can.drives[0].device: expected master or slave")));
  EXPECT_THAT(errors_of(buses + "  drives:\n    - {device: master, joint: 0, bus: a}\n"),
              ElementsAre(HasSubstr("can.drives[0].node_id: expected an integer in [1, 127], got "
                                    "nothing (required key is missing)")));
  EXPECT_THAT(errors_of(buses + "  drives:\n" + drive("") +
                        "    - {device: slave, joint: 0, bus: a, node_id: 1}\n"),
              ElementsAre(HasSubstr("can.drives[1].node_id: expected a node ID unique on bus 'a' "
                                    "(another drive has it), got 1")));
  EXPECT_TRUE(errors_of(buses + "  drives:\n" + drive("") +
                        "    - {device: slave, joint: 0, bus: b, node_id: 1}\n")
                  .empty());  // same node ID on another bus is fine
  EXPECT_THAT(
      errors_of(buses + "  drives:\n" + drive("") +
                "    - {device: master, joint: 0, bus: b, node_id: 2}\n"),
      ElementsAre(HasSubstr("can.drives[1].joint: expected one drive per joint of the master "
                            "device, got joint 0 again")));
  EXPECT_THAT(errors_of(buses + "  drives:\n" + drive(", counts_per_unit: 0")),
              ElementsAre(HasSubstr("can.drives[0].counts_per_unit: expected a number > 0")));
  EXPECT_THAT(errors_of(buses + "  drives:\n" + drive(", heartbeat_period_s: 70")),
              ElementsAre(HasSubstr("can.drives[0].heartbeat_period_s: expected a number in "
                                    "[0.001, 65.535]")));
  EXPECT_THAT(errors_of(buses + "  drives:\n" + drive(", heartbeat_timeout_s: 0.05")),
              ElementsAre(HasSubstr("can.drives[0].heartbeat_timeout_s: expected a timeout > "
                                    "heartbeat_period_s (0.1 s), got 0.05")));
  EXPECT_THAT(errors_of(buses + "  drives:\n" + drive(", sdo_timeout_s: 0")),
              ElementsAre(HasSubstr("can.drives[0].sdo_timeout_s: expected a number in (0, 10]")));
  EXPECT_THAT(
      errors_of(buses + "  drives:\n" + drive(", stale_cycles: 0")),
      ElementsAre(HasSubstr("can.drives[0].stale_cycles: expected an integer in [1, 1000]")));
}

std::string jr3(const std::string& fields) {
  return "    - {device: master, bus: a, node_id: 9" + fields + "}\n";
}

TEST(CanSection, Jr3Errors) {
  const std::string buses = kBuses;
  EXPECT_THAT(
      errors_of(buses + "  drives:\n" + drive("") +
                "  jr3:\n    - {device: master, bus: a, "
                "node_id: 1}\n"),
      ElementsAre(HasSubstr("can.jr3[0].node_id: expected a node ID different from every drive "
                            "on bus 'a' (JR3 frame IDs overlap the CANopen function codes; the "
                            "master joint 0 drive has it), got 1")));
  EXPECT_TRUE(errors_of(buses + "  drives:\n" + drive("") +
                        "  jr3:\n    - {device: master, bus: b, node_id: 1}\n")
                  .empty());
  EXPECT_THAT(errors_of(buses + "  jr3:\n" + jr3("") + jr3("")),
              ElementsAre(HasSubstr("can.jr3[1].node_id: expected a node ID unique on bus 'a' "
                                    "(another JR3 has it), got 9")));
  EXPECT_THAT(errors_of(buses + "  jr3:\n    - {device: master, bus: z, node_id: 9}\n"),
              ElementsAre(HasSubstr("can.jr3[0].bus: expected the name of a bus in can.buses")));
  EXPECT_THAT(errors_of(buses + "  jr3:\n    - {device: master, bus: a, node_id: 200}\n"),
              ElementsAre(HasSubstr("can.jr3[0].node_id: expected an integer in [1, 127]")));
  EXPECT_THAT(errors_of(buses + "  jr3:\n" + jr3(", cutoff_hz: 700")),
              ElementsAre(HasSubstr("can.jr3[0].cutoff_hz: expected a number in (0, 655.35]")));
  EXPECT_THAT(
      errors_of(buses + "  jr3:\n" + jr3(", sample_period_s: 0.00001")),
      ElementsAre(HasSubstr("can.jr3[0].sample_period_s: expected a number in [0.0001, 1]")));
  EXPECT_THAT(errors_of(buses + "  jr3:\n" + jr3(", ack_timeout_s: 0")),
              ElementsAre(HasSubstr("can.jr3[0].ack_timeout_s")));
  EXPECT_THAT(errors_of(buses + "  jr3:\n" + jr3(", settle_s: -1")),
              ElementsAre(HasSubstr("can.jr3[0].settle_s: expected a number in [0, 60]")));
  EXPECT_THAT(errors_of(buses + "  jr3:\n" + jr3(", stale_cycles: 5000")),
              ElementsAre(HasSubstr("can.jr3[0].stale_cycles")));
  EXPECT_THAT(errors_of(buses + "  jr3:\n    - {device: master, bus: a}\n"),
              ElementsAre(HasSubstr("can.jr3[0].node_id: expected an integer in [1, 127], got "
                                    "nothing (required key is missing)")));
  EXPECT_THAT(errors_of(buses + "  jr3:\n" + jr3(", full_scale_forces_n: [200, 200]")),
              ElementsAre(HasSubstr("can.jr3[0].full_scale_forces_n: expected a sequence of 3 "
                                    "integers each in [1, 65535], got a sequence of 2 elements")));
  // N·m, kept by the firmware in 0.1 N·m as a uint16 (issue 16 item 11).
  EXPECT_THAT(errors_of(buses + "  jr3:\n" + jr3(", full_scale_moments_nm: [20, 0, 7000]")),
              ElementsAre(HasSubstr("can.jr3[0].full_scale_moments_nm[1]: expected an integer in "
                                    "[1, 6553]"),
                          HasSubstr("can.jr3[0].full_scale_moments_nm[2]")));
  EXPECT_THAT(errors_of(buses + "  jr3:\n    - [1, 2]\n"),
              ElementsAre(HasSubstr("can.jr3[0]: expected a map")));
}

// Issue 16 item 9: the NMT start timeout is a drive key.
TEST(CanSection, NmtStartTimeout) {
  const std::string buses = kBuses;
  const Configuration c = load_configuration_from_string(
      std::string(kHead) + buses + "  drives:\n" + drive(", nmt_start_timeout_s: 2.5"), "can.yaml");
  ASSERT_EQ(c.can.drives.size(), 1u);
  EXPECT_EQ(c.can.drives[0].nmt_start_timeout_s, 2.5);
  EXPECT_THAT(errors_of(buses + "  drives:\n" + drive(", nmt_start_timeout_s: 0")),
              ElementsAre(HasSubstr("can.drives[0].nmt_start_timeout_s: expected a number in (0, "
                                    "60]")));
  EXPECT_THAT(errors_of(buses + "  drives:\n" + drive(", nmt_start_timeout_s: 61")),
              ElementsAre(HasSubstr("can.drives[0].nmt_start_timeout_s")));
}

// Issue 17: the 0x1018 identity each drive is checked against (hex or decimal, 32 bits).
TEST(CanSection, DriveIdentity) {
  const std::string buses = kBuses;
  const Configuration c = load_configuration_from_string(
      std::string(kHead) + buses + "  drives:\n" +
          drive(", vendor_id: 0x9A, product_code: 199972, serial_number: 0xFFFFFFFF"),
      "can.yaml");
  ASSERT_EQ(c.can.drives.size(), 1u);
  EXPECT_EQ(c.can.drives[0].vendor_id, 0x9A);
  EXPECT_EQ(c.can.drives[0].product_code, 199972);
  EXPECT_EQ(c.can.drives[0].serial_number, 0xFFFFFFFFLL);
  const Configuration unchecked = load_configuration_from_string(
      std::string(kHead) + buses + "  drives:\n" + drive(""), "can.yaml");
  EXPECT_EQ(unchecked.can.drives[0].serial_number, -1);
  const Configuration reloaded = load_configuration_from_string(to_yaml(c), "round_trip.yaml");
  EXPECT_EQ(reloaded, c);
  EXPECT_THAT(errors_of(buses + "  drives:\n" + drive(", serial_number: 0x100000000")),
              ElementsAre(HasSubstr("can.drives[0].serial_number: expected an integer in [0, "
                                    "4294967295]")));
  EXPECT_THAT(errors_of(buses + "  drives:\n" + drive(", vendor_id: -1")),
              ElementsAre(HasSubstr("can.drives[0].vendor_id")));
}

// Issue 17: the controller's heartbeat node ID is free on the buses, the producer time in range.
TEST(CanSection, ControllerHeartbeat) {
  const std::string buses = kBuses;
  const Configuration c =
      load_configuration_from_string(std::string(kHead) + buses + "  drives:\n" + drive("") +
                                         "  controller_node_id: 100\n  heartbeat_producer_ms: 20\n",
                                     "can.yaml");
  EXPECT_EQ(c.can.controller_node_id, 100);
  EXPECT_EQ(c.can.heartbeat_producer_ms, 20);
  const Configuration defaults =
      load_configuration_from_string(std::string(kHead) + buses, "can.yaml");
  EXPECT_EQ(defaults.can.controller_node_id, 127);
  EXPECT_EQ(defaults.can.heartbeat_producer_ms, 50);
  EXPECT_EQ(load_configuration_from_string(to_yaml(c), "round_trip.yaml"), c);
  EXPECT_THAT(
      errors_of(buses + "  drives:\n" + drive("") +
                "  controller_node_id: " + std::to_string(c.can.drives[0].node_id) + "\n"),
      ElementsAre(HasSubstr("can.controller_node_id: expected a node ID no drive or JR3 uses")));
  EXPECT_THAT(errors_of(buses + "  controller_node_id: 0\n  heartbeat_producer_ms: 5\n"),
              ElementsAre(HasSubstr("can.controller_node_id: expected an integer in [1, 127]"),
                          HasSubstr("can.heartbeat_producer_ms: expected an integer in [10, "
                                    "1000]")));
}

// Issue 16 item 2: sync acquisition on a bus with drives (their SYNC producer), async without.
TEST(CanSection, Jr3AcquisitionFollowsTheSyncOfTheBus) {
  const std::string buses = kBuses;
  const Configuration with_drive = load_configuration_from_string(
      std::string(kHead) + buses + "  drives:\n" + drive("") + "  jr3:\n" + jr3(""), "can.yaml");
  EXPECT_EQ(with_drive.can.jr3[0].acquisition, Jr3Acquisition::sync);
  const Configuration alone =
      load_configuration_from_string(std::string(kHead) + buses + "  jr3:\n" + jr3(""), "can.yaml");
  EXPECT_EQ(alone.can.jr3[0].acquisition, Jr3Acquisition::async);
  EXPECT_THAT(
      errors_of(buses + "  drives:\n" + drive("") + "  jr3:\n" + jr3(", acquisition: async")),
      ElementsAre(HasSubstr("can.jr3[0].acquisition: expected sync (bus 'a' has drives "
                            "and so a SYNC producer; the firmware answers every SYNC in "
                            "async mode too, which doubles the JR3 traffic), got async")));
  EXPECT_THAT(errors_of(buses + "  jr3:\n" + jr3(", acquisition: sync")),
              ElementsAre(HasSubstr("can.jr3[0].acquisition: expected async (bus 'a' has no "
                                    "drive and so no SYNC producer), got sync")));
  EXPECT_THAT(
      errors_of(buses + "  jr3:\n" + jr3(", acquisition: sometimes")),
      ElementsAre(HasSubstr("can.jr3[0].acquisition: expected sync or async, got 'sometimes'")));
}

}  // namespace
}  // namespace teleassist::config
