// describe_jr3_frame for `teleassist can decode`: one line per message, MALFORMED marks, full
// scales learned from the ACK that answers a full-scale request.
#include "teleassist/drivers/jr3_decode.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace teleassist::drivers {
namespace {

std::string describe(const Jr3Message& m, Jr3DecodeContext& ctx) {
  return describe_jr3_frame(encode_jr3(m), ctx);
}

std::string describe_bytes(std::uint32_t id, std::vector<std::uint8_t> bytes,
                           Jr3DecodeContext& ctx) {
  return describe_jr3_frame(make_can_frame(id, bytes), ctx);
}

TEST(Jr3Decode, CommandsAndStatusMessages) {
  Jr3DecodeContext ctx;
  EXPECT_EQ(describe(jr3_sync(), ctx), "JR3 SYNC");
  EXPECT_EQ(describe(jr3_start_async(3, 10000, 1000), ctx),
            "JR3 node 3 START_ASYNC cutoff=100.00 Hz period=1000 us");
  EXPECT_EQ(describe(jr3_start_sync(3, 1025), ctx), "JR3 node 3 START_SYNC cutoff=10.25 Hz");
  EXPECT_EQ(describe(jr3_set_filter(3, 5), ctx), "JR3 node 3 SET_FILTER cutoff=0.05 Hz");
  EXPECT_EQ(describe(jr3_command(Jr3Opcode::stop, 3), ctx), "JR3 node 3 STOP");
  EXPECT_EQ(describe(jr3_command(Jr3Opcode::zero_offsets, 3), ctx), "JR3 node 3 ZERO_OFFS");
  EXPECT_EQ(describe(jr3_command(Jr3Opcode::get_state, 3), ctx), "JR3 node 3 GET_STATE");
  EXPECT_EQ(describe(jr3_command(Jr3Opcode::reset, 3), ctx), "JR3 node 3 RESET");
  EXPECT_EQ(describe(jr3_command(Jr3Opcode::bootup, 3), ctx), "JR3 node 3 BOOTUP");
  EXPECT_EQ(describe(jr3_ack(3, Jr3AckState::ready), ctx), "JR3 node 3 ACK ready");
  EXPECT_EQ(describe(jr3_ack(3, Jr3AckState::not_initialised), ctx),
            "JR3 node 3 ACK not initialised");
}

TEST(Jr3Decode, DataIsRawUntilTheFullScalesAreKnown) {
  Jr3DecodeContext ctx;
  EXPECT_EQ(describe(jr3_forces(3, {100, -200, 300}, 17), ctx),
            "JR3 node 3 FORCES fx=100 fy=-200 fz=300 counter=17 (raw counts, full scales "
            "unknown)");
  EXPECT_EQ(describe(jr3_moments(3, {1, 2, 3}, 17), ctx),
            "JR3 node 3 MOMENTS mx=1 my=2 mz=3 counter=17 (raw counts, full scales unknown)");
}

TEST(Jr3Decode, LearnsFullScalesFromTheAckThatAnswersTheRequest) {
  Jr3DecodeContext ctx;
  EXPECT_EQ(describe(jr3_command(Jr3Opcode::get_fs_forces, 3), ctx), "JR3 node 3 GET_FS_FORCES");
  EXPECT_EQ(describe(jr3_ack_full_scales(3, Jr3AckState::ready, {200, 200, 400}), ctx),
            "JR3 node 3 ACK ready full scales fx=200 fy=200 fz=400 N");
  EXPECT_EQ(describe(jr3_command(Jr3Opcode::get_fs_moments, 3), ctx), "JR3 node 3 GET_FS_MOMENTS");
  EXPECT_EQ(describe(jr3_ack_full_scales(3, Jr3AckState::ready, {200, 200, 105}), ctx),
            "JR3 node 3 ACK ready full scales mx=20 my=20 mz=10.5 Nm");
  EXPECT_EQ(describe(jr3_forces(3, {16384, -8192, 41}, 17), ctx),
            "JR3 node 3 FORCES fx=200.000 N fy=-100.000 N fz=1.001 N counter=17 SATURATED");
  EXPECT_EQ(describe(jr3_moments(3, {8192, -1, 0}, 18), ctx),
            "JR3 node 3 MOMENTS mx=10.0000 Nm my=-0.0012 Nm mz=0.0000 Nm counter=18");
  // Per node: node 4 is still unknown.
  EXPECT_FALSE(ctx.force_full_scales(4).has_value());
  EXPECT_EQ(ctx.force_full_scales(3), (std::array<std::uint16_t, 3>{200, 200, 400}));
}

TEST(Jr3Decode, AFullScaleAckWithoutItsRequestTeachesNothing) {
  Jr3DecodeContext ctx;
  EXPECT_EQ(describe(jr3_ack_full_scales(3, Jr3AckState::ready, {200, 200, 400}), ctx),
            "JR3 node 3 ACK ready full scales 200 200 400 (request not seen)");
  EXPECT_FALSE(ctx.force_full_scales(3).has_value());
  EXPECT_FALSE(ctx.moment_full_scales(3).has_value());
  // A request followed by another command: the next ACK answers the later one.
  (void)describe(jr3_command(Jr3Opcode::get_fs_forces, 3), ctx);
  (void)describe(jr3_command(Jr3Opcode::get_state, 3), ctx);
  EXPECT_FALSE(ctx.awaited_full_scales(3).has_value());
  (void)describe(jr3_ack_full_scales(3, Jr3AckState::ready, {1, 2, 3}), ctx);
  EXPECT_FALSE(ctx.force_full_scales(3).has_value());
}

TEST(Jr3Decode, SeededFullScalesScaleImmediately) {
  Jr3DecodeContext ctx;
  ctx.set_force_full_scales(7, {100, 100, 100});
  ctx.set_moment_full_scales(7, {50, 50, 50});
  ctx.set_force_full_scales(0, {1, 1, 1});    // ignored: not a node ID
  ctx.set_force_full_scales(128, {1, 1, 1});  // ignored
  EXPECT_FALSE(ctx.force_full_scales(0).has_value());
  EXPECT_EQ(describe(jr3_forces(7, {1638, 0, -1638}, 1), ctx),
            "JR3 node 7 FORCES fx=9.998 N fy=0.000 N fz=-9.998 N counter=1");
  EXPECT_EQ(describe(jr3_moments(7, {16384, 0, 0}, 1), ctx),
            "JR3 node 7 MOMENTS mx=5.0000 Nm my=0.0000 Nm mz=0.0000 Nm counter=1 SATURATED");
}

TEST(Jr3Decode, MalformedFramesSayWhatIsWrong) {
  Jr3DecodeContext ctx;
  EXPECT_EQ(describe_bytes(0x603, {1, 2, 3, 4, 5}, ctx),
            "JR3 node 3 MALFORMED: FORCES needs 8 data bytes, got 5");
  EXPECT_EQ(describe_bytes(0x283, {1}, ctx),
            "JR3 node 3 MALFORMED: STOP needs 0 data bytes, got 1");
  EXPECT_EQ(describe_bytes(0x103, {0, 1, 2}, ctx),
            "JR3 node 3 MALFORMED: ACK needs 1 or 7 data bytes, got 3");
  EXPECT_EQ(describe_bytes(0x103, {5}, ctx),
            "JR3 node 3 MALFORMED: ACK state 0x05 is neither 0x00 (ready) nor 0x01 (not "
            "initialised)");
  EXPECT_EQ(describe_bytes(0x103, {0, 200, 0, 0, 0, 144, 1}, ctx),
            "JR3 node 3 MALFORMED: ACK with a zero full scale (200 0 400)");
  EXPECT_EQ(describe_bytes(0x203, {0, 0, 0, 0, 0, 0}, ctx),
            "JR3 node 3 MALFORMED: START_ASYNC with a period of 0 us");
  EXPECT_EQ(describe_bytes(0x783, {}, ctx), "JR3 MALFORMED: unknown opcode 0x780 (ID 0x783)");
  EXPECT_EQ(describe_bytes(0x000, {1, 0}, ctx), "JR3 MALFORMED: unknown opcode 0x000 (ID 0x000)");
  EXPECT_EQ(describe_bytes(0x600, {}, ctx), "JR3 MALFORMED: FORCES with node ID 0 (ID 0x600)");
  EXPECT_EQ(describe_bytes(0x085, {}, ctx),
            "JR3 MALFORMED: ID 0x085 is not a JR3 message (SYNC is the broadcast 0x080)");
  CanFrame ext = encode_jr3(jr3_forces(3, {}, 0));
  ext.id |= kCanEffFlag;
  EXPECT_EQ(describe_jr3_frame(ext, ctx),
            "JR3 MALFORMED: an extended-ID frame (ID 0x603) is not a JR3 message");
  CanFrame rtr = encode_jr3(jr3_forces(3, {}, 0));
  rtr.id |= kCanRtrFlag;
  EXPECT_EQ(describe_jr3_frame(rtr, ctx),
            "JR3 MALFORMED: a remote frame (ID 0x603) is not a JR3 message");
  CanFrame fd = encode_jr3(jr3_forces(3, {}, 0));
  fd.flags = kCanFdFrame;
  EXPECT_EQ(describe_jr3_frame(fd, ctx),
            "JR3 MALFORMED: a CAN FD frame (ID 0x603) is not a JR3 message");
  CanFrame err;
  err.id = kCanErrFlag | 0x4;
  EXPECT_EQ(describe_jr3_frame(err, ctx),
            "JR3 MALFORMED: an error frame (ID 0x004) is not a JR3 message");
}

TEST(Jr3Decode, AMalformedAckDoesNotConsumeTheRequest) {
  Jr3DecodeContext ctx;
  (void)describe(jr3_command(Jr3Opcode::get_fs_forces, 3), ctx);
  (void)describe_bytes(0x103, {0, 1, 2}, ctx);
  EXPECT_EQ(ctx.awaited_full_scales(3), Jr3Opcode::get_fs_forces);
  (void)describe(jr3_ack_full_scales(3, Jr3AckState::ready, {10, 20, 30}), ctx);
  EXPECT_EQ(ctx.force_full_scales(3), (std::array<std::uint16_t, 3>{10, 20, 30}));
}

}  // namespace
}  // namespace teleassist::drivers
