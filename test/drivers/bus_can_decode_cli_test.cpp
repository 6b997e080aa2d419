// `teleassist can decode` as a user runs it (docs/cli.md): hand-written candump logs with every
// message kind decode to one line per frame (bus, time, node, message); full scales are learned
// from the ACK that answers GET_FS_*; with --config the node map and PDO mapping come from the
// configuration and other nodes are UNKNOWN; malformed frames are MALFORMED; bad arguments,
// a missing log and a malformed log line (with its line number) exit 2 naming the problem.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_fixture.hpp"
#include "text_files.hpp"

namespace teleassist::drivers {
namespace {

namespace fs = std::filesystem;

using Result = test::CliResult;

using test::slurp;

using test::lines_of;

class CanDecodeCli : public test::CliTest {
 protected:
  CanDecodeCli() : CliTest(std::string(TELEASSIST_CLI) + " can decode") {}
};

// One frame of every kind; the JR3 is node 16, everything else a CiA 402 drive (node 5).
constexpr const char* kEveryKind =
    "(100.000001) can0 000#0100\n"                   // NMT start all
    "(100.000002) can0 490#\n"                       // JR3 GET_FS_FORCES
    "(100.000003) can0 110#00C800C8009001\n"         // its ACK: 200 200 400 N
    "(100.000004) can0 610#4000C0FF00200500\n"       // FORCES
    "(100.000005) can0 690#A0000000000A0500\n"       // MOMENTS (moment scales not yet known)
    "(100.000006) can0 610#0102\n"                   // FORCES, 2 bytes
    "(100.000007) can0 710#\n"                       // JR3 BOOTUP
    "(100.000008) can0 080#\n"                       // SYNC
    "(100.000009) can0 085#1023030000000000\n"       // EMCY
    "(100.000010) can0 705#05\n"                     // heartbeat operational
    "(100.000011) can0 705#12\n"                     // heartbeat, impossible state
    "(100.000012) can0 605#2F60600008000000\n"       // SDO download 0x6060 = 8
    "(100.000013) can0 585#60606000\n"               // SDO response, 4 bytes
    "(100.000014) can0 185#3712\n"                   // TPDO1 (default mapping: statusword)
    "(100.000015) can0 205#0F00\n"                   // RPDO1 (controlword)
    "(100.000016) can0 20000040#0000000000000000\n"  // error frame: bus-off
    "(100.000017) can0 20000004#0010000000008800\n"  // error frame: controller, passive
    "(100.000018) can0 12345678#00\n";               // 29-bit identifier

TEST_F(CanDecodeCli, DecodesEveryMessageKindOneLinePerFrame) {
  const auto log = write("every.log", kEveryKind);
  const Result r = run("--jr3 can0:16 --log " + log.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto l = lines_of(r.out);
  ASSERT_EQ(l.size(), 18U) << r.out;
  EXPECT_EQ(l[0], "(100.000001) can0 - NMT start remote node → all nodes");
  EXPECT_EQ(l[1], "(100.000002) can0 16 JR3 node 16 GET_FS_FORCES");
  EXPECT_EQ(l[2], "(100.000003) can0 16 JR3 node 16 ACK ready full scales fx=200 fy=200 fz=400 N");
  // 64·200/16384 = 0.781 N, −64 → −0.781 N, 8192·400/16384 = 200 N: the learned full scales.
  EXPECT_EQ(l[3],
            "(100.000004) can0 16 JR3 node 16 FORCES fx=0.781 N fy=-0.781 N fz=200.000 N "
            "counter=5");
  EXPECT_NE(l[4].find("MOMENTS mx=160 my=0 mz=2560 counter=5 (raw counts"), std::string::npos);
  EXPECT_EQ(l[5], "(100.000006) can0 16 JR3 node 16 MALFORMED: FORCES needs 8 data bytes, got 2");
  EXPECT_EQ(l[6], "(100.000007) can0 16 JR3 node 16 BOOTUP");
  EXPECT_EQ(l[7], "(100.000008) can0 - SYNC");
  EXPECT_EQ(l[8].rfind("(100.000009) can0 5 EMCY node 5: 0x2310", 0), 0U) << l[8];
  EXPECT_EQ(l[9], "(100.000010) can0 5 heartbeat node 5: operational");
  EXPECT_EQ(l[10].rfind("(100.000011) can0 5 MALFORMED: heartbeat", 0), 0U) << l[10];
  EXPECT_NE(l[11].find("SDO request node 5: initiate download 0x6060:00 (modes of operation)"),
            std::string::npos);
  EXPECT_EQ(l[12].rfind("(100.000013) can0 5 MALFORMED: SDO response", 0), 0U) << l[12];
  EXPECT_EQ(l[13], "(100.000014) can0 5 TPDO1 node 5: statusword=0x1237 (operation enabled)");
  EXPECT_EQ(l[14], "(100.000015) can0 5 RPDO1 node 5: controlword=0x000F (enable operation)");
  EXPECT_EQ(l[15], "(100.000016) can0 - CAN error frame: bus-off tec=0 rec=0");
  EXPECT_EQ(
      l[16],
      "(100.000017) can0 - CAN error frame: controller problem (error passive) tec=136 rec=0");
  EXPECT_EQ(l[17].rfind("(100.000018) can0 - UNKNOWN: 29-bit identifier 0x12345678", 0), 0U);
}

TEST_F(CanDecodeCli, WithoutJr3OptionsEveryNodeIsADrive) {
  const auto log = write("every.log", kEveryKind);
  const Result r = run("--log " + log.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto l = lines_of(r.out);
  ASSERT_EQ(l.size(), 18U);
  EXPECT_EQ(l[1].find("JR3"), std::string::npos) << l[1];
  EXPECT_NE(l[3].find("SDO request node 16"), std::string::npos) << l[3];  // 0x610 as CANopen
}

TEST_F(CanDecodeCli, JR3OnlyOnItsOwnBus) {
  const auto log = write("two.log",
                         "(1.000000) can0 610#4000C0FF00200500\n"
                         "(1.000001) can1 610#4000C0FF00200500\n");
  const Result r = run("--jr3 can0:16 --log " + log.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto l = lines_of(r.out);
  ASSERT_EQ(l.size(), 2U);
  EXPECT_NE(l[0].find("JR3 node 16 FORCES fx=64"), std::string::npos) << "raw: no ACK yet";
  EXPECT_EQ(l[1].find("JR3"), std::string::npos);
}

TEST_F(CanDecodeCli, TheConfigurationGivesNodesMappingsAndBusNames) {
  // sliding_object_1dof: bus master (shm:teleassist-can0) has drive 1 (driver mapping: TPDO1 =
  // statusword + position actual) and JR3 16.
  const std::string cfg = std::string(TELEASSIST_SOURCE_DIR) + "/config/sliding_object_1dof.yaml";
  const auto log = write("cfg.log",
                         "(5.000000) master 181#3712E8030000\n"
                         "(5.000001) master 610#4000C0FF00200500\n"
                         "(5.000002) teleassist-can0 181#3712E8030000\n"
                         "(5.000003) master 185#3712\n");
  const Result r = run("--config " + cfg + " --log " + log.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto l = lines_of(r.out);
  ASSERT_EQ(l.size(), 4U);
  EXPECT_NE(l[0].find("TPDO1 node 1: statusword=0x1237 (operation enabled) position actual "
                      "value=1000"),
            std::string::npos)
      << l[0];
  EXPECT_NE(l[1].find("JR3 node 16 FORCES"), std::string::npos) << l[1];
  EXPECT_NE(l[2].find("position actual value=1000"), std::string::npos) << "URI name matches";
  EXPECT_EQ(l[3].rfind("(5.000003) master 5 UNKNOWN node 5 (not in ", 0), 0U) << l[3];
}

TEST_F(CanDecodeCli, BadJr3OptionsExitTwoNamingTheProblem) {
  const auto log = write("ok.log", "(1.000000) can0 080#\n");
  struct Case {
    const char* value;
    const char* why;
  };
  const Case cases[] = {
      {"can0", "no ':'"},
      {":16", "empty bus name"},
      {"can0:", "empty node ID"},
      {"can0:0", "node ID out of range"},
      {"can0:128", "node ID out of range"},
      {"can0:-3", "node ID out of range"},
      {"can0:x", "not a whole number"},
      {"can0:16x", "not a whole number"},
      {"can0:99999999999999999999", "not a whole number"},
  };
  for (const auto& c : cases) {
    const Result r = run(std::string("--jr3 '") + c.value + "' --log " + log.string());
    EXPECT_EQ(r.exit_code, 2) << c.value;
    EXPECT_NE(r.err.find("--jr3: expected BUS:NODE with a node ID 1–127, got '" +
                         std::string(c.value) + "'"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find(c.why), std::string::npos) << c.value << ": " << r.err;
    EXPECT_EQ(r.out, "");
  }
}

TEST_F(CanDecodeCli, AMalformedLogLineExitsTwoWithItsLineNumberAndNoOutput) {
  const auto log = write("bad.log",
                         "(1.000000) can0 080#\n"
                         "\n"
                         "(1.000001) can0 12#GG\n");
  const Result r = run("--log " + log.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(log.string() + ":3: expected"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST_F(CanDecodeCli, MissingLogOrConfigExitsTwo) {
  Result r = run("--log " + (dir_ / "none.log").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--log: expected a readable candump log file, got '"), std::string::npos)
      << r.err;
  r = run("");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--log is required"), std::string::npos) << r.err;
  const auto log = write("ok.log", "(1.000000) can0 080#\n");
  r = run("--config " + (dir_ / "none.yaml").string() + " --log " + log.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("none.yaml"), std::string::npos) << r.err;
  r = run("--log " + dir_.string());
  EXPECT_EQ(r.exit_code, 2) << "a directory is not a log";
}

TEST_F(CanDecodeCli, HelpDescribesTheOptions) {
  const Result r = run("--help");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("--jr3"), std::string::npos);
  EXPECT_NE(r.out.find("--config"), std::string::npos);
  EXPECT_NE(r.out.find("--log"), std::string::npos);
}

TEST_F(CanDecodeCli, AnEmptyLogDecodesToNothing) {
  const auto log = write("empty.log", "");
  const Result r = run("--log " + log.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST_F(CanDecodeCli, FullScalesFromTheConfigurationScaleForcesBeforeAnyAck) {
  // The shipped 1-DOF file with full scales for the master JR3 (the capture has no GET_FS_*).
  std::string text = slurp(fs::path(TELEASSIST_SOURCE_DIR) / "config/sliding_object_1dof.yaml");
  const std::string anchor = "      node_id: 16";
  const auto at = text.find(anchor);
  ASSERT_NE(at, std::string::npos);
  text.insert(at + anchor.size(),
              "\n      full_scale_forces_n: [200, 200, 400]\n"
              "      full_scale_moments_nm: [20, 20, 20]");
  const auto dir = fs::path(TELEASSIST_SOURCE_DIR) / "config";
  for (const std::string rel : {"dds/", "models/"}) {
    std::string::size_type p = 0;
    while ((p = text.find(": " + rel, p)) != std::string::npos) {
      text.insert(p + 2, dir.string() + "/");
      p += 2 + dir.string().size();
    }
  }
  const auto cfg = write("fs.yaml", text);
  const auto log = write("fs.log",
                         "(1.000000) master 610#4000C0FF00200500\n"
                         "(1.000001) master 690#A0000000000A0500\n");
  const Result r = run("--config " + cfg.string() + " --log " + log.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto l = lines_of(r.out);
  ASSERT_EQ(l.size(), 2U);
  EXPECT_NE(l[0].find("FORCES fx=0.781 N fy=-0.781 N fz=200.000 N counter=5"), std::string::npos)
      << l[0];
  // Issue 16 item 11: full_scale_moments_nm is in N·m, the firmware's unit 0.1 N·m, so the
  // full scale is 200: 160·200/163840 = 0.1953 N·m, 2560·200/163840 = 3.1250 N·m.
  EXPECT_NE(l[1].find("MOMENTS mx=0.1953 Nm my=0.0000 Nm mz=3.1250 Nm counter=5"),
            std::string::npos)
      << l[1];
}

}  // namespace
}  // namespace teleassist::drivers
