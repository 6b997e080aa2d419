// JR3 Mbed CAN firmware protocol [DESIGN §5]: the exact bytes of every message, round trips,
// every malformed case, the scaling rules.
#include "teleassist/drivers/jr3_protocol.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "alloc_counter.hpp"

namespace teleassist::drivers {
namespace {

CanFrame frame(std::uint32_t id, std::vector<std::uint8_t> bytes) {
  return make_can_frame(id, bytes);
}

std::vector<std::uint8_t> bytes_of(const CanFrame& f) {
  return {f.data.begin(), f.data.begin() + f.length};
}

// Every message of the table with non-trivial payload values.
std::vector<Jr3Message> all_messages() {
  return {
      jr3_sync(),
      jr3_ack(3, Jr3AckState::ready),
      jr3_ack(3, Jr3AckState::not_initialised),
      jr3_ack_full_scales(3, Jr3AckState::ready, {200, 201, 400}),
      jr3_ack_full_scales(127, Jr3AckState::not_initialised, {1, 65535, 0x1234}),
      jr3_start_sync(3, 10025),
      jr3_start_async(3, 10000, 1000),
      jr3_start_async(1, 0, 0xFFFFFFFFU),
      jr3_command(Jr3Opcode::stop, 3),
      jr3_command(Jr3Opcode::zero_offsets, 3),
      jr3_set_filter(3, 65535),
      jr3_command(Jr3Opcode::get_state, 3),
      jr3_command(Jr3Opcode::get_fs_forces, 3),
      jr3_command(Jr3Opcode::get_fs_moments, 3),
      jr3_command(Jr3Opcode::reset, 3),
      jr3_forces(3, {-16384, 0, 32767}, 17),
      jr3_moments(3, {-32768, 1, -1}, 65535),
      jr3_command(Jr3Opcode::bootup, 127),
  };
}

TEST(Jr3Protocol, EveryMessageRoundTrips) {
  for (const Jr3Message& m : all_messages()) {
    SCOPED_TRACE(std::string(jr3_opcode_name(m.opcode)));
    const CanFrame f = encode_jr3(m);
    EXPECT_FALSE(f.extended());
    EXPECT_FALSE(f.fd());
    const Jr3Decoded d = decode_jr3(f);
    ASSERT_TRUE(d.ok()) << jr3_malformed_name(d.error);
    EXPECT_TRUE(d.id_known);
    EXPECT_EQ(d.message, m);
    // And back to the same frame.
    const CanFrame again = encode_jr3(d.message);
    EXPECT_EQ(again.id, f.id);
    EXPECT_EQ(bytes_of(again), bytes_of(f));
  }
}

TEST(Jr3Protocol, IdsAreOpcodePlusNodeId) {
  EXPECT_EQ(encode_jr3(jr3_sync()).id, 0x080U);
  EXPECT_EQ(encode_jr3(jr3_ack(5, Jr3AckState::ready)).id, 0x105U);
  EXPECT_EQ(encode_jr3(jr3_start_sync(5, 0)).id, 0x185U);
  EXPECT_EQ(encode_jr3(jr3_start_async(5, 0, 1)).id, 0x205U);
  EXPECT_EQ(encode_jr3(jr3_command(Jr3Opcode::stop, 5)).id, 0x285U);
  EXPECT_EQ(encode_jr3(jr3_command(Jr3Opcode::zero_offsets, 5)).id, 0x305U);
  EXPECT_EQ(encode_jr3(jr3_set_filter(5, 0)).id, 0x385U);
  EXPECT_EQ(encode_jr3(jr3_command(Jr3Opcode::get_state, 5)).id, 0x405U);
  EXPECT_EQ(encode_jr3(jr3_command(Jr3Opcode::get_fs_forces, 5)).id, 0x485U);
  EXPECT_EQ(encode_jr3(jr3_command(Jr3Opcode::get_fs_moments, 5)).id, 0x505U);
  EXPECT_EQ(encode_jr3(jr3_command(Jr3Opcode::reset, 5)).id, 0x585U);
  EXPECT_EQ(encode_jr3(jr3_forces(5, {}, 0)).id, 0x605U);
  EXPECT_EQ(encode_jr3(jr3_moments(5, {}, 0)).id, 0x685U);
  EXPECT_EQ(encode_jr3(jr3_command(Jr3Opcode::bootup, 5)).id, 0x705U);
}

TEST(Jr3Protocol, PayloadsAreLittleEndian) {
  // The firmware README's example: `cansend can0 201#C80010270000` starts node 1 asynchronously
  // with a 2 Hz cutoff (200 × 0.01 Hz) and a 10 ms period (10000 µs).
  const CanFrame start = encode_jr3(jr3_start_async(1, 200, 10000));
  EXPECT_EQ(start.id, 0x201U);
  EXPECT_EQ(bytes_of(start), (std::vector<std::uint8_t>{0xC8, 0x00, 0x10, 0x27, 0x00, 0x00}));
  const Jr3Decoded d = decode_jr3(frame(0x201, {0xC8, 0x00, 0x10, 0x27, 0x00, 0x00}));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.message.cutoff_centihz, 200);
  EXPECT_EQ(d.message.period_us, 10000U);

  EXPECT_EQ(bytes_of(encode_jr3(jr3_forces(2, {1, -2, 0x1234}, 0xABCD))),
            (std::vector<std::uint8_t>{0x01, 0x00, 0xFE, 0xFF, 0x34, 0x12, 0xCD, 0xAB}));
  EXPECT_EQ(bytes_of(encode_jr3(jr3_ack_full_scales(2, Jr3AckState::ready, {200, 0x0102, 3}))),
            (std::vector<std::uint8_t>{0x00, 0xC8, 0x00, 0x02, 0x01, 0x03, 0x00}));
  EXPECT_EQ(bytes_of(encode_jr3(jr3_ack(2, Jr3AckState::not_initialised))),
            (std::vector<std::uint8_t>{0x01}));
  EXPECT_EQ(bytes_of(encode_jr3(jr3_set_filter(2, 1025))), (std::vector<std::uint8_t>{0x01, 0x04}));
  EXPECT_EQ(encode_jr3(jr3_command(Jr3Opcode::bootup, 2)).length, 0);
}

TEST(Jr3Protocol, PayloadLengthsFollowTheTable) {
  EXPECT_EQ(jr3_payload_length(Jr3Opcode::sync), 0);
  EXPECT_EQ(jr3_payload_length(Jr3Opcode::ack), 1);
  EXPECT_EQ(jr3_payload_length(Jr3Opcode::start_sync), 2);
  EXPECT_EQ(jr3_payload_length(Jr3Opcode::start_async), 6);
  EXPECT_EQ(jr3_payload_length(Jr3Opcode::set_filter), 2);
  EXPECT_EQ(jr3_payload_length(Jr3Opcode::forces), 8);
  EXPECT_EQ(jr3_payload_length(Jr3Opcode::moments), 8);
  for (const Jr3Opcode op :
       {Jr3Opcode::stop, Jr3Opcode::zero_offsets, Jr3Opcode::get_state, Jr3Opcode::get_fs_forces,
        Jr3Opcode::get_fs_moments, Jr3Opcode::reset, Jr3Opcode::bootup}) {
    EXPECT_EQ(jr3_payload_length(op), 0) << jr3_opcode_name(op);
  }
}

TEST(Jr3Protocol, EveryWrongLengthIsMalformed) {
  for (const Jr3Message& m : all_messages()) {
    const CanFrame good = encode_jr3(m);
    for (std::uint8_t len = 0; len <= kCanMaxClassicData; ++len) {
      const bool ack_alternative = m.opcode == Jr3Opcode::ack && (len == 1 || len == 7);
      if (len == good.length || ack_alternative) continue;
      CanFrame bad = good;
      bad.length = len;
      const Jr3Decoded d = decode_jr3(bad);
      SCOPED_TRACE(std::string(jr3_opcode_name(m.opcode)) + " len " + std::to_string(len));
      EXPECT_EQ(d.error, Jr3Malformed::wrong_length);
      EXPECT_TRUE(d.id_known);
      EXPECT_EQ(d.message.opcode, m.opcode);
      EXPECT_EQ(d.actual_length, len);
      EXPECT_EQ(d.expected_length, jr3_payload_length(m.opcode));
    }
  }
}

TEST(Jr3Protocol, AckWithFullScalesOfOneByteDecodesAsPlainAck) {
  // A 7-byte ACK cut to 1 byte is a valid plain ACK (the firmware sends both forms).
  CanFrame f = encode_jr3(jr3_ack_full_scales(4, Jr3AckState::ready, {1, 2, 3}));
  f.length = 1;
  const Jr3Decoded d = decode_jr3(f);
  ASSERT_TRUE(d.ok());
  EXPECT_FALSE(d.message.has_full_scales);
}

TEST(Jr3Protocol, UnknownOpcodesAreMalformed) {
  for (const std::uint32_t id : {0x000U, 0x003U, 0x780U, 0x7FFU}) {
    const Jr3Decoded d = decode_jr3(frame(id, {}));
    EXPECT_EQ(d.error, Jr3Malformed::unknown_opcode) << std::hex << id;
    EXPECT_FALSE(d.id_known);
  }
}

TEST(Jr3Protocol, NodeIdZeroIsMalformedExceptForSync) {
  EXPECT_TRUE(decode_jr3(frame(0x080, {})).ok());
  for (std::uint32_t base = 0x100; base <= 0x700; base += 0x80) {
    const Jr3Decoded d = decode_jr3(frame(base, {}));
    EXPECT_EQ(d.error, Jr3Malformed::node_id_zero) << std::hex << base;
  }
}

TEST(Jr3Protocol, SyncWithANodeIdIsNotJr3) {
  // 0x080 + n is a CANopen EMCY on a shared bus.
  const Jr3Decoded d = decode_jr3(frame(0x083, {}));
  EXPECT_EQ(d.error, Jr3Malformed::sync_with_node_id);
  EXPECT_FALSE(d.id_known);
}

TEST(Jr3Protocol, ExtendedRemoteErrorAndFdFramesAreNotJr3) {
  CanFrame ext = encode_jr3(jr3_forces(3, {}, 0));
  ext.id |= kCanEffFlag;
  CanFrame rtr = encode_jr3(jr3_forces(3, {}, 0));
  rtr.id |= kCanRtrFlag;
  CanFrame err = encode_jr3(jr3_forces(3, {}, 0));
  err.id |= kCanErrFlag;
  CanFrame fd = encode_jr3(jr3_forces(3, {}, 0));
  fd.flags = kCanFdFrame;
  for (const CanFrame& f : {ext, rtr, err, fd}) {
    EXPECT_EQ(decode_jr3(f).error, Jr3Malformed::not_classic_data);
  }
}

TEST(Jr3Protocol, ImpossibleValuesAreMalformed) {
  EXPECT_EQ(decode_jr3(frame(0x103, {0x02})).error, Jr3Malformed::invalid_ack_state);
  EXPECT_EQ(decode_jr3(frame(0x103, {0xFF, 1, 0, 1, 0, 1, 0})).error,
            Jr3Malformed::invalid_ack_state);
  EXPECT_EQ(decode_jr3(frame(0x103, {0x00, 200, 0, 0, 0, 144, 1})).error,
            Jr3Malformed::zero_full_scale);
  const Jr3Decoded zp = decode_jr3(frame(0x203, {0x10, 0x27, 0, 0, 0, 0}));
  EXPECT_EQ(zp.error, Jr3Malformed::zero_period);
  EXPECT_EQ(zp.message.cutoff_centihz, 0);  // payload fields of malformed frames stay zero
}

TEST(Jr3Protocol, EveryMalformedReasonHasAName) {
  for (const Jr3Malformed r :
       {Jr3Malformed::none, Jr3Malformed::not_classic_data, Jr3Malformed::unknown_opcode,
        Jr3Malformed::node_id_zero, Jr3Malformed::sync_with_node_id, Jr3Malformed::wrong_length,
        Jr3Malformed::invalid_ack_state, Jr3Malformed::zero_full_scale,
        Jr3Malformed::zero_period}) {
    EXPECT_NE(jr3_malformed_name(r), "?");
  }
}

TEST(Jr3Protocol, DecodingEveryStandardIdAndLengthNeverMisbehaves) {
  // Exhaustive over 11-bit IDs × lengths 0–8 with a fixed payload: decoding is total, and what
  // decodes re-encodes to the same ID and bytes.
  std::size_t ok = 0;
  for (std::uint32_t id = 0; id <= kCanSffMask; ++id) {
    for (std::uint8_t len = 0; len <= 8; ++len) {
      CanFrame f;
      f.id = id;
      f.length = len;
      for (std::size_t i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(0x11 * (i + 1));
      f.data[0] = 0x01;  // a valid ACK state
      const Jr3Decoded d = decode_jr3(f);
      if (!d.ok()) continue;
      ++ok;
      const CanFrame again = encode_jr3(d.message);
      ASSERT_EQ(again.id, id);
      ASSERT_EQ(bytes_of(again), bytes_of(f));
    }
  }
  // 1 SYNC + 127 nodes × (13 fixed-length opcodes + the second ACK form).
  EXPECT_EQ(ok, 1U + 127U * 14U);
}

TEST(Jr3Protocol, ScalingFollowsTheFirmwareReadme) {
  // force N = raw·FS/16384, moment N·m = raw·FS/163840 (FS of moments in 0.1 N·m).
  EXPECT_DOUBLE_EQ(jr3_force_n(16384, 200), 200.0);
  EXPECT_DOUBLE_EQ(jr3_force_n(-8192, 200), -100.0);
  EXPECT_DOUBLE_EQ(jr3_force_n(1, 16384), 1.0);
  EXPECT_DOUBLE_EQ(jr3_moment_nm(16384, 200), 20.0);
  EXPECT_DOUBLE_EQ(jr3_moment_nm(-1638, 1000), -9.99755859375);
  EXPECT_DOUBLE_EQ(jr3_force_full_scale_n(200), 200.0);
  EXPECT_DOUBLE_EQ(jr3_moment_full_scale_nm(200), 20.0);
}

TEST(Jr3Protocol, CutoffIsInHundredthsOfAHertz) {
  EXPECT_EQ(jr3_cutoff_centihz(100.0), 10000);
  EXPECT_EQ(jr3_cutoff_centihz(10.25), 1025);
  EXPECT_EQ(jr3_cutoff_centihz(0.004), 0);
  EXPECT_EQ(jr3_cutoff_centihz(655.35), 65535);
  EXPECT_EQ(jr3_cutoff_centihz(1e9), 65535);
  EXPECT_EQ(jr3_cutoff_centihz(-3.0), 0);
  EXPECT_EQ(jr3_cutoff_centihz(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_DOUBLE_EQ(jr3_cutoff_hz(1025), 10.25);
}

TEST(Jr3Protocol, EncodeAndDecodeAllocateNothing) {
  const std::vector<Jr3Message> messages = all_messages();
  std::vector<CanFrame> frames(messages.size());
  test::AllocationCounter counter;
  std::size_t ok = 0;
  for (std::size_t i = 0; i < messages.size(); ++i) {
    frames[i] = encode_jr3(messages[i]);
    if (decode_jr3(frames[i]).ok()) ++ok;
  }
  EXPECT_EQ(counter.count(), 0U);
  EXPECT_EQ(ok, messages.size());
}

}  // namespace
}  // namespace teleassist::drivers
