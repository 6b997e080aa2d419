// describe_canopen_frame: one readable line per CANopen frame, MALFORMED for broken ones.
#include "teleassist/drivers/canopen_decode.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

#include "teleassist/drivers/cia402_drive.hpp"

namespace teleassist::drivers {
namespace {

namespace co = canopen;
using ::testing::HasSubstr;
using ::testing::StartsWith;

CanFrame frame(std::uint32_t id, std::vector<std::uint8_t> bytes) {
  return make_can_frame(id, bytes);
}

TEST(CanopenDecode, NmtSyncHeartbeat) {
  const CanopenDecodeContext ctx;
  EXPECT_EQ(describe_canopen_frame(co::encode_nmt(co::NmtCommand::start, 5), ctx),
            "NMT start remote node → node 5");
  EXPECT_EQ(describe_canopen_frame(co::encode_nmt(co::NmtCommand::reset_communication, 0), ctx),
            "NMT reset communication → all nodes");
  EXPECT_EQ(describe_canopen_frame(co::encode_sync(), ctx), "SYNC");
  EXPECT_EQ(describe_canopen_frame(frame(0x080, {3}), ctx), "SYNC counter 3");
  EXPECT_EQ(describe_canopen_frame(co::encode_heartbeat(5, co::NmtState::operational), ctx),
            "heartbeat node 5: operational");
  EXPECT_EQ(describe_canopen_frame(co::encode_heartbeat(5, co::NmtState::boot_up), ctx),
            "boot-up node 5");
}

TEST(CanopenDecode, MalformedFramesAreMarked) {
  const CanopenDecodeContext ctx;
  EXPECT_EQ(describe_canopen_frame(frame(0x705, {0x12}), ctx),
            "MALFORMED: heartbeat node 5: impossible NMT state 0x12");
  EXPECT_THAT(describe_canopen_frame(frame(0x000, {0x01}), ctx),
              StartsWith("MALFORMED: NMT: wrong data length"));
  EXPECT_THAT(describe_canopen_frame(frame(0x000, {0x09, 0x01}), ctx),
              StartsWith("MALFORMED: NMT: unknown NMT command specifier"));
  EXPECT_THAT(describe_canopen_frame(frame(0x085, {0x10, 0x23}), ctx),
              StartsWith("MALFORMED: EMCY: wrong data length"));
  EXPECT_THAT(describe_canopen_frame(frame(0x605, {0x40, 0x00}), ctx),
              StartsWith("MALFORMED: SDO request node 5: wrong data length"));
  EXPECT_THAT(describe_canopen_frame(frame(0x585, {0xC0, 0, 0, 0, 0, 0, 0, 0}), ctx),
              StartsWith("MALFORMED: SDO response node 5: unknown SDO command specifier"));
  // TPDO1 with the default mapping (statusword, 2 bytes) but 3 bytes on the bus.
  EXPECT_EQ(describe_canopen_frame(frame(0x185, {0x37, 0x02, 0x00}), ctx),
            "MALFORMED: TPDO1 node 5: 3 bytes, the mapping needs 2 (id 0x185: 37 02 00)");
  CanFrame ext = co::encode_sync();
  ext.id = 0x12345678 | kCanEffFlag;
  EXPECT_THAT(describe_canopen_frame(ext, ctx), StartsWith("MALFORMED: 29-bit identifier"));
}

TEST(CanopenDecode, EmcyWithCodeClassAndRegisterBits) {
  const CanopenDecodeContext ctx;
  const std::array<std::uint8_t, 5> vendor{0x54, 0x41, 0, 0, 0};
  EXPECT_EQ(describe_canopen_frame(co::encode_emcy(5, 0x2310, 0x03, vendor), ctx),
            "EMCY node 5: 0x2310 current, device output side: continuous over-current; register "
            "0x03 [generic, current]; vendor 54 41 00 00 00");
  EXPECT_THAT(describe_canopen_frame(co::encode_emcy(5, 0x0000, 0x00), ctx),
              HasSubstr("0x0000 error reset or no error; register 0x00 []"));
}

TEST(CanopenDecode, SdoRequestsResponsesAndAborts) {
  const CanopenDecodeContext ctx;
  const std::array<std::uint8_t, 1> mode{0x08};
  EXPECT_EQ(
      describe_canopen_frame(
          co::encode_sdo_request(5, co::sdo_initiate_download_expedited(0x6060, 0, mode)), ctx),
      "SDO request node 5: initiate download 0x6060:00 (modes of operation) expedited 1 "
      "byte: 08 = 8");
  EXPECT_EQ(
      describe_canopen_frame(co::encode_sdo_response(5, co::sdo_abort(0x6060, 0, 0x06090030)), ctx),
      "SDO response node 5: abort 0x6060:00 (modes of operation) 0x06090030 invalid value "
      "for parameter (download only)");
  EXPECT_EQ(
      describe_canopen_frame(co::encode_sdo_request(5, co::sdo_initiate_upload(0x1A00, 1)), ctx),
      "SDO request node 5: initiate upload 0x1A00:01 (TPDO1 mapping)");
  const std::array<std::uint8_t, 0> none{};
  EXPECT_EQ(
      describe_canopen_frame(
          co::encode_sdo_response(5, co::sdo_initiate_upload_response(0x1008, 0, none, 34)), ctx),
      "SDO response node 5: initiate upload 0x1008:00 (manufacturer device name) "
      "segmented, 34 bytes");
  const std::array<std::uint8_t, 3> tail{'i', 'v', 'e'};
  EXPECT_EQ(describe_canopen_frame(
                co::encode_sdo_response(
                    5, co::sdo_segment(co::SdoService::upload_segment, true, tail, true)),
                ctx),
            "SDO response node 5: upload segment toggle 1 3 bytes (last): 69 76 65");
  const std::array<std::uint8_t, 2> sw{0x37, 0x02};
  EXPECT_THAT(
      describe_canopen_frame(
          co::encode_sdo_response(5, co::sdo_initiate_upload_response(0x6041, 0, sw, 2)), ctx),
      HasSubstr("= 0x0237 (operation enabled)"));
}

TEST(CanopenDecode, PdosWithTheirMappedObjects) {
  // Default profile mapping.
  CanopenDecodeContext ctx;
  EXPECT_EQ(describe_canopen_frame(frame(0x185, {0x37, 0x02}), ctx),
            "TPDO1 node 5: statusword=0x0237 (operation enabled)");
  EXPECT_EQ(describe_canopen_frame(frame(0x205, {0x8F, 0x00}), ctx),
            "RPDO1 node 5: controlword=0x008F (enable operation, fault reset bit)");
  EXPECT_EQ(describe_canopen_frame(frame(0x285, {1, 2}), ctx),
            "TPDO2 node 5: 2 (no mapping known): 01 02");
  // The driver's mapping.
  ctx.set_cia402_drive(5);
  EXPECT_EQ(describe_canopen_frame(frame(0x185, {0x18, 0x02, 0xFF, 0xFF, 0xFF, 0xFF}), ctx),
            "TPDO1 node 5: statusword=0x0218 (fault) position actual value=-1");
  EXPECT_EQ(describe_canopen_frame(frame(0x205, {0x0F, 0x00, 0x39, 0x30, 0x00, 0x00}), ctx),
            "RPDO1 node 5: controlword=0x000F (enable operation) target position=12345");
  EXPECT_EQ(describe_canopen_frame(frame(0x285, {0x10, 0x27, 0, 0}), ctx),
            "TPDO2 node 5: velocity actual value=10000");
  EXPECT_THAT(describe_canopen_frame(frame(0x185, {0x37, 0x02}), ctx),
              StartsWith("MALFORMED: TPDO1 node 5: 2 bytes, the mapping needs 6"));
  // Other nodes keep the default.
  EXPECT_EQ(describe_canopen_frame(frame(0x186, {0x40, 0x02}), ctx),
            "TPDO1 node 6: statusword=0x0240 (switch on disabled)");
}

TEST(CanopenDecode, ContextFromTheDrivesOfABus) {
  std::vector<config::DriveParameters> drives(2);
  drives[0].bus = "arm0";
  drives[0].node_id = 1;
  drives[1].bus = "arm1";
  drives[1].node_id = 2;
  const auto ctx = CanopenDecodeContext::from_drives(drives, "arm0");
  EXPECT_EQ(ctx.node(1).rpdo[0].count, 2);
  EXPECT_EQ(ctx.node(2).rpdo[0].count, 1);  // other bus: default profile
  CanopenDecodeContext c;
  EXPECT_THROW(c.set_cia402_drive(0), std::invalid_argument);
  EXPECT_EQ(canopen_object_name(0x1801, 1), "TPDO2 communication");
  EXPECT_EQ(canopen_object_name(0x60C2, 2), "interpolation time index");
  EXPECT_EQ(canopen_object_name(0x2000, 0), "");
}

TEST(CanopenDecode, OtherIdentifiersAndRemoteFrames) {
  const CanopenDecodeContext ctx;
  EXPECT_EQ(describe_canopen_frame(frame(0x7E5, {0x04, 0x01}), ctx),
            "id 0x7E5 (not a CANopen predefined identifier): 04 01");
  CanFrame rtr = frame(0x185, {});
  rtr.id |= kCanRtrFlag;
  EXPECT_EQ(describe_canopen_frame(rtr, ctx), "remote request id 0x185 (TPDO node 5)");
}

}  // namespace
}  // namespace teleassist::drivers
