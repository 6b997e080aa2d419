// The SDO client (drivers) against the SDO server of the simulated drive: expedited and
// segmented transfers in both directions, and every abort path of the object dictionary.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "loopback_can_port.hpp"
#include "teleassist/drivers/canopen.hpp"
#include "teleassist/hil_mocks/simulated_drive.hpp"

namespace teleassist::test {
namespace {

namespace co = drivers::canopen;
namespace ab = drivers::canopen::sdo_abort_code;
using co::SdoTransferState;

struct SdoBench {
  SdoBench() {
    LoopbackCanPort::connect(client_port, drive_port);
    hil_mocks::SimulatedDriveParameters p;
    p.node_id = 7;
    p.device_name = "teleassist simulated CiA 402 drive";  // fits the client's 64-byte buffer
    sim = std::make_unique<hil_mocks::SimulatedDrive>(p);
    tick();  // boot-up
    drivers::CanFrame f;
    while (client_port.receive(f) == drivers::CanIo::ok) {
    }
  }
  void tick() {
    now += 1000000;
    client.on_cycle(now, client_port);
    drivers::CanFrame f;
    while (drive_port.receive(f) == drivers::CanIo::ok) {
      if (sim->accepts(f)) sim->on_frame(f, now);
    }
    sim->on_cycle(now, drive_port);
    while (client_port.receive(f) == drivers::CanIo::ok) {
      if (f.identifier() == co::cob_sdo_response(7)) client.on_response(f, now);
    }
  }
  SdoTransferState run() {
    for (int i = 0; i < 200 && client.state() == SdoTransferState::busy; ++i) tick();
    return client.state();
  }
  SdoTransferState write(std::uint16_t index, std::uint8_t sub, std::vector<std::uint8_t> data) {
    client.reset();
    EXPECT_TRUE(client.start_download(index, sub, data));
    return run();
  }
  SdoTransferState read(std::uint16_t index, std::uint8_t sub) {
    client.reset();
    EXPECT_TRUE(client.start_upload(index, sub));
    return run();
  }
  std::uint32_t value() const { return co::read_le(client.data()); }

  LoopbackCanPort client_port{"test:client"};
  LoopbackCanPort drive_port{"test:drive"};
  co::SdoClient client{7, 50000000};
  std::unique_ptr<hil_mocks::SimulatedDrive> sim;
  std::int64_t now = 0;
};

TEST(SimulatedDriveSdo, ExpeditedUploadAndDownload) {
  SdoBench b;
  ASSERT_EQ(b.read(0x1000, 0), SdoTransferState::done);
  EXPECT_EQ(b.client.data().size(), 4U);
  EXPECT_EQ(b.value() & 0xFFFFU, 402U);
  ASSERT_EQ(b.write(0x1017, 0, {0x64, 0x00}), SdoTransferState::done);
  EXPECT_EQ(b.sim->heartbeat_ms(), 100);
  // Like many drives, without size indication (e = 1, s = 0): 4 bytes, zero-padded.
  ASSERT_EQ(b.read(0x1017, 0), SdoTransferState::done);
  EXPECT_FALSE(b.client.size_indicated());
  EXPECT_EQ(b.client.data().size(), 4U);
  EXPECT_EQ(b.value(), 100U);
  ASSERT_EQ(b.write(0x6060, 0, {0x08}), SdoTransferState::done);
  ASSERT_EQ(b.read(0x6061, 0), SdoTransferState::done);
  EXPECT_EQ(b.value(), 8U);
}

TEST(SimulatedDriveSdo, SegmentedUploadOfTheDeviceName) {
  SdoBench b;
  ASSERT_EQ(b.read(0x1008, 0), SdoTransferState::done);
  const auto d = b.client.data();
  EXPECT_EQ(std::string(d.begin(), d.end()), "teleassist simulated CiA 402 drive");
  // 34 bytes = initiate + 5 segments; toggles 0,1,0,1,0 accepted without abort.
  EXPECT_EQ(b.sim->counters().sdo_aborts, 0U);
  EXPECT_EQ(b.client.counters().aborts_sent, 0U);
}

TEST(SimulatedDriveSdo, SegmentedDownloadIsCheckedAgainstTheObjectSize) {
  SdoBench b;
  // A 4-byte COB-ID through the segmented protocol (legal for any size) …
  ASSERT_EQ(b.write(0x1400, 1, {0x05, 0x02, 0x00, 0x80, 0x00}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kLengthTooHigh);  // 5 bytes for a UNSIGNED32
  EXPECT_TRUE(b.client.aborted_by_server());
  // … and an 8-byte write that spans two segments.
  ASSERT_EQ(b.write(0x1017, 0, {1, 2, 3, 4, 5, 6, 7, 8}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kLengthTooHigh);
}

TEST(SimulatedDriveSdo, AbortCodesOfTheObjectDictionary) {
  SdoBench b;
  EXPECT_EQ(b.read(0x2000, 0), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kNoObject);
  EXPECT_EQ(co::sdo_abort_text(b.client.abort_code()),
            "object does not exist in the object dictionary");
  EXPECT_EQ(b.read(0x6041, 5), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kNoSubIndex);
  EXPECT_EQ(b.write(0x6041, 0, {0, 0}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kReadOnly);
  EXPECT_EQ(b.write(0x1000, 0, {0, 0, 0, 0}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kReadOnly);
  EXPECT_EQ(b.write(0x1017, 0, {1, 0, 0, 0}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kLengthTooHigh);
  EXPECT_EQ(b.write(0x607A, 0, {1, 0}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kLengthTooLow);
  EXPECT_EQ(b.write(0x6060, 0, {0x01}), SdoTransferState::aborted);  // profile position: no
  EXPECT_EQ(b.client.abort_code(), ab::kValueRange);
  EXPECT_EQ(b.write(0x1800, 2, {241}), SdoTransferState::aborted);  // reserved type
  EXPECT_EQ(b.client.abort_code(), ab::kValueRange);
  EXPECT_EQ(b.write(0x1400, 2, {252}), SdoTransferState::aborted);  // RTR-only: TPDO only
  EXPECT_EQ(b.client.abort_code(), ab::kValueRange);
  // The COB-ID of a valid PDO cannot move.
  EXPECT_EQ(b.write(0x1800, 1, {0x99, 0x01, 0, 0}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kValueRange);
}

TEST(SimulatedDriveSdo, PdoMappingRulesOfCia301) {
  SdoBench b;
  // PDO valid: its mapping cannot change.
  EXPECT_EQ(b.write(0x1A00, 0, {0}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kUnsupportedAccess);
  ASSERT_EQ(b.write(0x1800, 1, {0x87, 0x01, 0x00, 0x80}), SdoTransferState::done);  // invalid
  // Sub-index 0 still 1: the entries are locked.
  EXPECT_EQ(b.write(0x1A00, 1, {0x20, 0x00, 0x64, 0x60}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kUnsupportedAccess);
  ASSERT_EQ(b.write(0x1A00, 0, {0}), SdoTransferState::done);
  // Not mappable / not existing / too long.
  EXPECT_EQ(b.write(0x1A00, 1, {0x10, 0x00, 0x17, 0x10}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kCannotMap);
  EXPECT_EQ(b.write(0x1A00, 1, {0x10, 0x00, 0x00, 0x21}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kNoObject);
  EXPECT_EQ(b.write(0x1A00, 1, {0x10, 0x00, 0x64, 0x60}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kCannotMap);  // 16 bits for an INTEGER32
  for (std::uint8_t s = 1; s <= 3; ++s) {
    ASSERT_EQ(b.write(0x1A00, s, {0x20, 0x00, 0x64, 0x60}), SdoTransferState::done);
  }
  EXPECT_EQ(b.write(0x1A00, 0, {3}), SdoTransferState::aborted);  // 96 bits > 64
  EXPECT_EQ(b.client.abort_code(), ab::kPdoLength);
  EXPECT_EQ(b.write(0x1A00, 0, {9}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kValueTooHigh);
  ASSERT_EQ(b.write(0x1A00, 0, {2}), SdoTransferState::done);
  // RPDOs map only writable objects.
  ASSERT_EQ(b.write(0x1400, 1, {0x07, 0x02, 0x00, 0x80}), SdoTransferState::done);
  ASSERT_EQ(b.write(0x1600, 0, {0}), SdoTransferState::done);
  EXPECT_EQ(b.write(0x1600, 1, {0x10, 0x00, 0x41, 0x60}), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kCannotMap);
  const auto m = b.sim->pdo_mapping(true, 1);
  EXPECT_EQ(m.count, 2);
  EXPECT_EQ(m.length_bytes(), 8);
}

TEST(SimulatedDriveSdo, ClientTimesOutAndAbortsWhenTheDriveIsSilent) {
  SdoBench b;
  b.sim->set_silent(true);
  b.client.reset();
  ASSERT_TRUE(b.client.start_upload(0x1000, 0));
  b.client_port.sent.clear();
  int cycles = 0;
  while (b.client.state() == SdoTransferState::busy && cycles < 500) {
    b.tick();
    ++cycles;
  }
  EXPECT_EQ(b.client.state(), SdoTransferState::timed_out);
  EXPECT_EQ(b.client.abort_code(), ab::kTimeout);
  EXPECT_FALSE(b.client.aborted_by_server());
  EXPECT_GE(cycles, 50);  // 50 ms timeout at 1 ms per tick
  EXPECT_LE(cycles, 52);
  // The client told the server: request, then abort 0x05040000.
  ASSERT_EQ(b.client_port.sent.size(), 2U);
  const auto abort = co::decode_sdo_request(b.client_port.sent[1]);
  EXPECT_EQ(abort.service, co::SdoService::abort);
  EXPECT_EQ(abort.abort_code, ab::kTimeout);
  EXPECT_EQ(abort.index, 0x1000);
}

TEST(SimulatedDriveSdo, ServerAbortsOnAToggleError) {
  SdoBench b;
  // Start a segmented upload by hand and ask for the first segment with toggle 1.
  b.drive_port.inject(co::encode_sdo_request(7, co::sdo_initiate_upload(0x1008, 0)));
  b.tick();
  b.drive_port.inject(
      co::encode_sdo_request(7, co::sdo_segment(co::SdoService::upload_segment, true, {}, false)));
  b.client_port.sent.clear();
  drivers::CanFrame f;
  while (b.client_port.receive(f) == drivers::CanIo::ok) {
  }
  b.now += 1000000;
  while (b.drive_port.receive(f) == drivers::CanIo::ok) b.sim->on_frame(f, b.now);
  b.sim->on_cycle(b.now, b.drive_port);
  ASSERT_EQ(b.client_port.receive(f), drivers::CanIo::ok);
  const auto m = co::decode_sdo_response(f);
  EXPECT_EQ(m.service, co::SdoService::abort);
  EXPECT_EQ(m.abort_code, ab::kToggleBit);
  EXPECT_EQ(co::sdo_abort_text(m.abort_code), "toggle bit not alternated");
}

TEST(SimulatedDriveSdo, ClientAbortsWhenTheServerRepeatsAToggle) {
  SdoBench b;
  b.client.reset();
  ASSERT_TRUE(b.client.start_upload(0x1008, 0));
  b.tick();  // initiate → response with size
  b.tick();  // first segment request (toggle 0) → segment with toggle 0
  // A server answering the next request (toggle 1) with toggle 0 again:
  b.now += 1000000;
  b.client.on_cycle(b.now, b.client_port);
  drivers::CanFrame f;
  while (b.drive_port.receive(f) == drivers::CanIo::ok) {
  }
  const std::array<std::uint8_t, 7> seg{'x', 'x', 'x', 'x', 'x', 'x', 'x'};
  b.client.on_response(co::encode_sdo_response(
                           7, co::sdo_segment(co::SdoService::upload_segment, false, seg, false)),
                       b.now);
  EXPECT_EQ(b.client.state(), SdoTransferState::aborted);
  EXPECT_EQ(b.client.abort_code(), ab::kToggleBit);
  EXPECT_FALSE(b.client.aborted_by_server());
}

TEST(SimulatedDriveSdo, NoSdoInStoppedState) {
  SdoBench b;
  b.drive_port.inject(co::encode_nmt(co::NmtCommand::stop, 7));
  b.tick();
  EXPECT_EQ(b.sim->nmt_state(), co::NmtState::stopped);
  b.client.reset();
  ASSERT_TRUE(b.client.start_upload(0x1000, 0));
  EXPECT_EQ(b.run(), SdoTransferState::timed_out);
}

}  // namespace
}  // namespace teleassist::test
