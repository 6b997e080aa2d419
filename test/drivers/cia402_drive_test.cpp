// Cia402Drive against a scripted node (frames injected by hand): the start of the configuration
// sequence, configuration failures (SDO abort with its text, SDO timeout, missing boot-up, not a
// CiA 402 device), frame acceptance, parameter checks and the SYNC producer.
#include "teleassist/drivers/cia402_drive.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

#include "loopback_can_port.hpp"

namespace teleassist::drivers {
namespace {

namespace co = canopen;
using ::testing::HasSubstr;

config::DriveParameters params() {
  config::DriveParameters p;
  p.bus = "arm";
  p.node_id = 4;
  p.sdo_timeout_s = 0.01;
  p.heartbeat_timeout_s = 0.02;
  return p;
}

struct Script {
  Script() { test::LoopbackCanPort::connect(master, node); }
  // One master cycle; returns the frames the driver sent.
  std::vector<CanFrame> cycle() {
    now += 1000000;
    CanFrame f;
    while (master.receive(f) == CanIo::ok) {
      if (drive.accepts(f)) drive.on_frame(f, now);
    }
    master.sent.clear();
    drive.on_cycle(now, master);
    std::vector<CanFrame> out(master.sent.begin(), master.sent.end());
    while (node.receive(f) == CanIo::ok) {
    }
    return out;
  }
  void reply(const CanFrame& f) { node.send(f); }

  test::LoopbackCanPort master{"test:master"};
  test::LoopbackCanPort node{"test:node"};
  Cia402Drive drive{params()};
  std::int64_t now = 0;
};

TEST(Cia402Drive, StartsWithResetCommunicationThenChecksTheDeviceType) {
  Script s;
  auto out = s.cycle();
  ASSERT_EQ(out.size(), 1U);
  const auto nmt = co::decode_nmt(out[0]);
  EXPECT_EQ(nmt.command, co::NmtCommand::reset_communication);
  EXPECT_EQ(nmt.node, 4);
  EXPECT_TRUE(s.cycle().empty());  // waiting for the boot-up
  s.reply(co::encode_heartbeat(4, co::NmtState::boot_up));
  out = s.cycle();
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(co::decode_nmt(out[0]).command, co::NmtCommand::enter_pre_operational);
  const auto sdo = co::decode_sdo_request(out[1]);
  EXPECT_EQ(sdo.service, co::SdoService::initiate_upload);
  EXPECT_EQ(sdo.index, 0x1000);
  EXPECT_EQ(s.drive.status().phase, DrivePhase::configuring);
}

TEST(Cia402Drive, NotACia402DeviceFailsTheConfiguration) {
  Script s;
  s.cycle();
  s.reply(co::encode_heartbeat(4, co::NmtState::boot_up));
  s.cycle();
  const std::array<std::uint8_t, 4> type{0x91, 0x01, 0x00, 0x00};  // CiA 401 I/O module
  s.reply(co::encode_sdo_response(4, co::sdo_initiate_upload_response(0x1000, 0, type, 4)));
  s.cycle();
  EXPECT_EQ(s.drive.status().phase, DrivePhase::failed);
  EXPECT_THAT(s.drive.describe_failure(), HasSubstr("not a CiA 402 drive"));
  EXPECT_TRUE(s.drive.status().needs_stop());
}

TEST(Cia402Drive, SdoAbortFailsWithTheDecodedText) {
  Script s;
  s.cycle();
  s.reply(co::encode_heartbeat(4, co::NmtState::boot_up));
  s.cycle();
  const std::array<std::uint8_t, 4> type{0x92, 0x01, 0x02, 0x00};
  s.reply(co::encode_sdo_response(4, co::sdo_initiate_upload_response(0x1000, 0, type, 4)));
  auto out = s.cycle();  // next: 0x1008 upload
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(co::decode_sdo_request(out[0]).index, 0x1008);
  s.reply(co::encode_sdo_response(4, co::sdo_abort(0x1008, 0, co::sdo_abort_code::kNoObject)));
  out = s.cycle();  // optional object: go on with the RPDO1 COB-ID (bit 31 set)
  ASSERT_EQ(out.size(), 1U);
  const auto w = co::decode_sdo_request(out[0]);
  EXPECT_EQ(w.index, 0x1400);
  EXPECT_EQ(w.sub_index, 1);
  EXPECT_EQ(co::read_le(std::span(w.data).first(4)), 0x80000204U);
  s.reply(co::encode_sdo_response(4, co::sdo_initiate_download_response(0x1400, 1)));
  out = s.cycle();  // then sub-index 0 of the mapping cleared
  const auto clear = co::decode_sdo_request(out[0]);
  EXPECT_EQ(clear.index, 0x1600);
  EXPECT_EQ(clear.sub_index, 0);
  EXPECT_EQ(clear.data_length, 1);
  EXPECT_EQ(clear.data[0], 0);
  s.reply(co::encode_sdo_response(4, co::sdo_initiate_download_response(0x1600, 0)));
  s.cycle();
  s.reply(co::encode_sdo_response(4, co::sdo_abort(0x1600, 1, co::sdo_abort_code::kCannotMap)));
  s.cycle();
  const auto& st = s.drive.status();
  EXPECT_EQ(st.phase, DrivePhase::failed);
  EXPECT_TRUE(st.configuration_failed);
  EXPECT_EQ(st.last_sdo_abort, 0x06040041U);
  EXPECT_EQ(st.failed_index, 0x1600);
  EXPECT_EQ(st.failed_sub_index, 1);
  EXPECT_EQ(s.drive.describe_failure(),
            "drive node 4 on bus 'arm': SDO abort from the drive at object 0x1600:01 (abort "
            "0x06040041: object cannot be mapped to the PDO)");
  // restart() begins again with the NMT reset.
  s.drive.restart();
  out = s.cycle();
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(co::decode_nmt(out[0]).command, co::NmtCommand::reset_communication);
  EXPECT_FALSE(s.drive.status().configuration_failed);
}

TEST(Cia402Drive, SdoTimeoutFailsTheConfiguration) {
  Script s;
  s.cycle();
  s.reply(co::encode_heartbeat(4, co::NmtState::boot_up));
  s.cycle();
  std::vector<CanFrame> last;
  int cycles = 0;
  while (s.drive.status().phase == DrivePhase::configuring && cycles < 100) {
    last = s.cycle();
    ++cycles;
  }
  EXPECT_EQ(s.drive.status().phase, DrivePhase::failed);
  EXPECT_GE(cycles, 10);  // sdo_timeout_s = 10 ms
  EXPECT_LE(cycles, 12);
  EXPECT_EQ(s.drive.status().last_sdo_abort, co::sdo_abort_code::kTimeout);
  EXPECT_THAT(s.drive.describe_failure(), HasSubstr("SDO timeout at object 0x1000:00"));
  EXPECT_THAT(s.drive.describe_failure(), HasSubstr("SDO protocol timed out"));
  ASSERT_EQ(last.size(), 1U);  // the client's abort to the server
  EXPECT_EQ(co::decode_sdo_request(last[0]).abort_code, co::sdo_abort_code::kTimeout);
}

TEST(Cia402Drive, NoBootUpFailsAfterTheTimeout) {
  Script s;
  int cycles = 0;
  while (s.drive.status().phase == DrivePhase::reset && cycles < 100) {
    s.cycle();
    ++cycles;
  }
  EXPECT_EQ(s.drive.status().phase, DrivePhase::failed);
  EXPECT_GE(cycles, 20);  // max(sdo_timeout, heartbeat_timeout) = 20 ms
  EXPECT_LE(cycles, 23);
  EXPECT_THAT(s.drive.describe_failure(), HasSubstr("no boot-up"));
}

TEST(Cia402Drive, AcceptsOnlyItsOwnResponses) {
  Cia402Drive d(params());
  const std::array<std::uint8_t, 8> b{};
  EXPECT_TRUE(d.accepts(make_can_frame(0x084, b)));   // EMCY
  EXPECT_TRUE(d.accepts(make_can_frame(0x184, b)));   // TPDO1
  EXPECT_TRUE(d.accepts(make_can_frame(0x484, b)));   // TPDO4 (counted as unexpected)
  EXPECT_TRUE(d.accepts(make_can_frame(0x584, b)));   // SDO response
  EXPECT_TRUE(d.accepts(make_can_frame(0x704, b)));   // heartbeat
  EXPECT_FALSE(d.accepts(make_can_frame(0x204, b)));  // RPDO1: ours
  EXPECT_FALSE(d.accepts(make_can_frame(0x604, b)));  // SDO request: ours
  EXPECT_FALSE(d.accepts(make_can_frame(0x185, b)));  // another node
  EXPECT_FALSE(d.accepts(make_can_frame(0x080, b)));  // SYNC
  EXPECT_FALSE(d.accepts(make_can_frame(0x000, b)));  // NMT
  CanFrame ext = make_can_frame(0x184, b);
  ext.id |= kCanEffFlag;
  EXPECT_FALSE(d.accepts(ext));
}

TEST(Cia402Drive, SetTargetIsRefusedUntilLive) {
  Cia402Drive d(params());
  EXPECT_FALSE(d.set_target(0.1));
  EXPECT_EQ(d.status().counters.setpoints_dropped, 1U);
  EXPECT_FALSE(d.status().live);
}

TEST(Cia402Drive, RejectsBadParameters) {
  auto p = params();
  p.node_id = 128;
  EXPECT_THROW(Cia402Drive{p}, std::invalid_argument);
  p = params();
  p.counts_per_unit = 0.0;
  EXPECT_THROW(Cia402Drive{p}, std::invalid_argument);
  p = params();
  p.heartbeat_period_s = 0.0;
  EXPECT_THROW(Cia402Drive{p}, std::invalid_argument);
  EXPECT_THROW(Cia402Drive(params(), 0.0), std::invalid_argument);
}

TEST(Cia402Drive, MappingsOfTheDriver) {
  const auto rx = Cia402Drive::rpdo1_mapping();
  EXPECT_EQ(rx.count, 2);
  EXPECT_EQ(rx.length_bytes(), 6);
  EXPECT_EQ(Cia402Drive::tpdo1_mapping().length_bytes(), 6);
  EXPECT_EQ(Cia402Drive::tpdo2_mapping().length_bytes(), 4);
}

TEST(SyncProducer, OneSyncPerCycleAndCountsFailures) {
  test::LoopbackCanPort a("test:a");
  test::LoopbackCanPort b("test:b");
  test::LoopbackCanPort::connect(a, b);
  SyncProducer sync;
  EXPECT_FALSE(sync.accepts(co::encode_sync()));
  sync.on_cycle(0, a);
  sync.on_cycle(1, a);
  ASSERT_EQ(a.sent.size(), 2U);
  EXPECT_EQ(co::decode_sync(a.sent[0]).error, co::Malformed::none);
  a.set_state(CanBusState::bus_off);
  sync.on_cycle(2, a);
  EXPECT_EQ(sync.sent(), 2U);
  EXPECT_EQ(sync.failed(), 1U);
}

}  // namespace
}  // namespace teleassist::drivers
