// CANopen frame codec: COB-IDs, NMT, heartbeat, SYNC, EMCY and SDO round trips, malformed
// frames, abort and EMCY texts.
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "teleassist/drivers/canopen.hpp"

namespace teleassist::drivers::canopen {
namespace {

CanFrame frame(std::uint32_t id, std::vector<std::uint8_t> bytes) {
  return make_can_frame(id, bytes);
}

TEST(CanopenCobId, PredefinedConnectionSet) {
  EXPECT_EQ(cob_emcy(5), 0x085U);
  EXPECT_EQ(cob_tpdo(1, 5), 0x185U);
  EXPECT_EQ(cob_tpdo(4, 5), 0x485U);
  EXPECT_EQ(cob_rpdo(1, 5), 0x205U);
  EXPECT_EQ(cob_rpdo(4, 5), 0x505U);
  EXPECT_EQ(cob_sdo_response(5), 0x585U);
  EXPECT_EQ(cob_sdo_request(5), 0x605U);
  EXPECT_EQ(cob_heartbeat(127), 0x77FU);
  struct Case {
    std::uint32_t id;
    FunctionCode f;
    int node;
    int pdo;
  };
  for (const Case c :
       {Case{0x000, FunctionCode::nmt, 0, 0}, Case{0x080, FunctionCode::sync, 0, 0},
        Case{0x081, FunctionCode::emcy, 1, 0}, Case{0x1FF, FunctionCode::tpdo, 127, 1},
        Case{0x28A, FunctionCode::tpdo, 10, 2}, Case{0x30A, FunctionCode::rpdo, 10, 2},
        Case{0x48A, FunctionCode::tpdo, 10, 4}, Case{0x50A, FunctionCode::rpdo, 10, 4},
        Case{0x58A, FunctionCode::sdo_response, 10, 0},
        Case{0x60A, FunctionCode::sdo_request, 10, 0}, Case{0x70A, FunctionCode::heartbeat, 10, 0},
        Case{0x7E5, FunctionCode::unknown, 101, 0},  // LSS
        Case{0x100, FunctionCode::unknown, 0, 0}}) {
    const CobId cob = classify_cob_id(c.id);
    EXPECT_EQ(cob.function, c.f) << std::hex << c.id;
    EXPECT_EQ(cob.node, c.node) << std::hex << c.id;
    EXPECT_EQ(cob.pdo, c.pdo) << std::hex << c.id;
  }
}

TEST(CanopenNmt, RoundTripAndMalformed) {
  for (const auto cmd : {NmtCommand::start, NmtCommand::stop, NmtCommand::enter_pre_operational,
                         NmtCommand::reset_node, NmtCommand::reset_communication}) {
    const CanFrame f = encode_nmt(cmd, 42);
    EXPECT_EQ(f.identifier(), 0U);
    EXPECT_EQ(f.length, 2);
    const NmtMessage m = decode_nmt(f);
    EXPECT_EQ(m.error, Malformed::none);
    EXPECT_EQ(m.command, cmd);
    EXPECT_EQ(m.node, 42);
  }
  EXPECT_EQ(decode_nmt(frame(0x000, {0x01})).error, Malformed::wrong_length);
  EXPECT_EQ(decode_nmt(frame(0x000, {0x03, 0x01})).error, Malformed::bad_nmt_command);
  EXPECT_EQ(decode_nmt(frame(0x000, {0x01, 0x80})).error, Malformed::bad_node_id);
  EXPECT_EQ(decode_nmt(frame(0x001, {0x01, 0x01})).error, Malformed::wrong_identifier);
  CanFrame rtr = encode_nmt(NmtCommand::start, 1);
  rtr.id |= kCanRtrFlag;
  EXPECT_EQ(decode_nmt(rtr).error, Malformed::remote_frame);
  CanFrame ext = encode_nmt(NmtCommand::start, 1);
  ext.id |= kCanEffFlag;
  EXPECT_EQ(decode_nmt(ext).error, Malformed::extended_id);
  CanFrame fd = encode_nmt(NmtCommand::start, 1);
  fd.flags = kCanFdFrame;
  EXPECT_EQ(decode_nmt(fd).error, Malformed::fd_frame);
}

TEST(CanopenHeartbeat, RoundTripAndImpossibleStates) {
  for (const auto s :
       {NmtState::boot_up, NmtState::stopped, NmtState::operational, NmtState::pre_operational}) {
    const HeartbeatMessage m = decode_heartbeat(encode_heartbeat(9, s));
    EXPECT_EQ(m.error, Malformed::none);
    EXPECT_EQ(m.node, 9);
    EXPECT_EQ(m.state, s);
  }
  EXPECT_EQ(decode_heartbeat(frame(0x709, {0x12})).error, Malformed::bad_nmt_state);
  EXPECT_EQ(decode_heartbeat(frame(0x709, {0x85})).error, Malformed::bad_nmt_state);  // toggle
  EXPECT_EQ(decode_heartbeat(frame(0x709, {})).error, Malformed::wrong_length);
  EXPECT_EQ(decode_heartbeat(frame(0x709, {0x05, 0x00})).error, Malformed::wrong_length);
  EXPECT_EQ(decode_heartbeat(frame(0x189, {0x05})).error, Malformed::wrong_identifier);
  EXPECT_EQ(to_string(NmtState::pre_operational), "pre-operational");
}

TEST(CanopenSync, WithAndWithoutCounter) {
  const SyncMessage plain = decode_sync(encode_sync());
  EXPECT_EQ(plain.error, Malformed::none);
  EXPECT_FALSE(plain.has_counter);
  const SyncMessage counted = decode_sync(frame(0x080, {17}));
  EXPECT_EQ(counted.error, Malformed::none);
  EXPECT_TRUE(counted.has_counter);
  EXPECT_EQ(counted.counter, 17);
  EXPECT_EQ(decode_sync(frame(0x080, {0})).error, Malformed::wrong_length);
  EXPECT_EQ(decode_sync(frame(0x080, {241})).error, Malformed::wrong_length);
  EXPECT_EQ(decode_sync(frame(0x080, {1, 2})).error, Malformed::wrong_length);
}

TEST(CanopenEmcy, RoundTripAndTexts) {
  const std::array<std::uint8_t, 5> vendor{1, 2, 3, 4, 5};
  const EmcyMessage e = decode_emcy(encode_emcy(12, 0x2310, 0x03, vendor));
  EXPECT_EQ(e.error, Malformed::none);
  EXPECT_EQ(e.node, 12);
  EXPECT_EQ(e.error_code, 0x2310);
  EXPECT_EQ(e.error_register, 0x03);
  EXPECT_EQ(e.vendor, vendor);
  EXPECT_EQ(decode_emcy(frame(0x08C, {0x10, 0x23, 0x03})).error, Malformed::wrong_length);
  EXPECT_EQ(emcy_code_text(0x2310), "current, device output side: continuous over-current");
  EXPECT_EQ(emcy_code_text(0x2399), "current, device output side");
  EXPECT_EQ(emcy_code_text(0x4299), "device temperature");
  EXPECT_EQ(emcy_code_text(0x4321), "temperature");  // class by the first digit
  EXPECT_EQ(emcy_code_text(0x8130), "communication: life guard or heartbeat error");
  EXPECT_EQ(emcy_code_text(0x0000), "error reset or no error");
  EXPECT_EQ(emcy_code_text(0xFF42), "device specific");
  EXPECT_EQ(emcy_code_text(0xA000), "unknown error code class");
  EXPECT_EQ(error_register_bit_text(0), "generic");
  EXPECT_EQ(error_register_bit_text(4), "communication");
  EXPECT_EQ(error_register_bit_text(9), "invalid bit");
}

TEST(CanopenSdo, ByteLayoutOfCia301) {
  const std::array<std::uint8_t, 1> one{0x08};
  // Expedited download of 1 byte: ccs 1, n = 3, e = 1, s = 1 → 0x2F.
  const CanFrame d = encode_sdo_request(5, sdo_initiate_download_expedited(0x6060, 0, one));
  EXPECT_EQ(d.identifier(), 0x605U);
  ASSERT_EQ(d.length, 8);
  EXPECT_EQ(d.data[0], 0x2F);
  EXPECT_EQ(d.data[1], 0x60);
  EXPECT_EQ(d.data[2], 0x60);
  EXPECT_EQ(d.data[3], 0x00);
  EXPECT_EQ(d.data[4], 0x08);
  const std::array<std::uint8_t, 4> four{1, 2, 3, 4};
  EXPECT_EQ(encode_sdo_request(5, sdo_initiate_download_expedited(0x1400, 1, four)).data[0], 0x23);
  EXPECT_EQ(encode_sdo_request(5, sdo_initiate_upload(0x1000, 0)).data[0], 0x40);
  EXPECT_EQ(encode_sdo_response(5, sdo_initiate_download_response(0x1000, 0)).data[0], 0x60);
  // Segmented upload response with size: scs 2, s = 1 → 0x41.
  const std::array<std::uint8_t, 10> ten{};
  const CanFrame u = encode_sdo_response(5, sdo_initiate_upload_response(0x1008, 0, ten, 10));
  EXPECT_EQ(u.data[0], 0x41);
  EXPECT_EQ(read_le(u.payload().subspan(4, 4)), 10U);
  // Upload segment request with toggle 1: 0x70; last segment with 3 bytes, toggle 0: 0x09.
  EXPECT_EQ(encode_sdo_request(5, sdo_segment(SdoService::upload_segment, true, {}, false)).data[0],
            0x70);
  const std::array<std::uint8_t, 3> three{7, 8, 9};
  EXPECT_EQ(
      encode_sdo_response(5, sdo_segment(SdoService::upload_segment, false, three, true)).data[0],
      0x09);
  EXPECT_EQ(encode_sdo_request(5, sdo_abort(0x6041, 0, 0x06010002)).data[0], 0x80);
}

TEST(CanopenSdo, RoundTripOfEveryServiceBothDirections) {
  const std::array<std::uint8_t, 3> three{0xAA, 0xBB, 0xCC};
  const std::array<std::uint8_t, 7> seven{1, 2, 3, 4, 5, 6, 7};
  const std::vector<SdoMessage> messages = {
      sdo_initiate_download_expedited(0x1017, 0, three),
      sdo_initiate_download_segmented(0x1008, 0, 40),
      sdo_initiate_upload(0x6064, 0),
      sdo_segment(SdoService::download_segment, true, seven, false),
      sdo_segment(SdoService::download_segment, false, three, true),
      sdo_segment(SdoService::upload_segment, true, {}, false),
      sdo_abort(0x1A00, 3, 0x06040041),
  };
  for (const auto& m : messages) {
    const SdoMessage r = decode_sdo_request(encode_sdo_request(1, m));
    ASSERT_EQ(r.error, Malformed::none);
    EXPECT_EQ(r.service, m.service);
    if (m.service != SdoService::download_segment && m.service != SdoService::upload_segment) {
      EXPECT_EQ(r.index, m.index);
      EXPECT_EQ(r.sub_index, m.sub_index);
    }
    EXPECT_EQ(r.toggle, m.toggle);
    EXPECT_EQ(r.data_length, m.data_length);
    EXPECT_EQ(r.last, m.last);
    EXPECT_EQ(r.abort_code, m.abort_code);
    if (m.service == SdoService::initiate_download) {
      EXPECT_EQ(r.expedited, m.expedited);
      EXPECT_EQ(r.size, m.size);
    }
  }
  const std::vector<SdoMessage> responses = {
      sdo_initiate_download_response(0x1017, 0),
      sdo_initiate_upload_response(0x1017, 0, three, 3),
      sdo_initiate_upload_response(0x1008, 0, seven, 34),
      sdo_segment(SdoService::download_segment, true, {}, false),
      sdo_segment(SdoService::upload_segment, false, seven, true),
      sdo_abort(0x2000, 0, 0x06020000),
  };
  for (const auto& m : responses) {
    const SdoMessage r = decode_sdo_response(encode_sdo_response(1, m));
    ASSERT_EQ(r.error, Malformed::none);
    EXPECT_EQ(r.service, m.service);
    EXPECT_EQ(r.toggle, m.toggle);
    EXPECT_EQ(r.data_length, m.data_length);
    EXPECT_EQ(r.size, m.size);
    EXPECT_EQ(r.abort_code, m.abort_code);
  }
}

TEST(CanopenSdo, MalformedFrames) {
  EXPECT_EQ(decode_sdo_request(frame(0x605, {0x40, 0x00, 0x10, 0x00})).error,
            Malformed::wrong_length);
  EXPECT_EQ(decode_sdo_request(frame(0x605, {0xC0, 0, 0, 0, 0, 0, 0, 0})).error,
            Malformed::bad_sdo_command);  // block upload
  EXPECT_EQ(decode_sdo_response(frame(0x585, {0xE0, 0, 0, 0, 0, 0, 0, 0})).error,
            Malformed::bad_sdo_command);
  // Segment with n = 7: no data at all.
  EXPECT_EQ(decode_sdo_request(frame(0x605, {0x0E, 0, 0, 0, 0, 0, 0, 0})).error,
            Malformed::bad_sdo_size);
  // Non-expedited initiate with n bits set.
  EXPECT_EQ(decode_sdo_request(frame(0x605, {0x25, 0x00, 0x10, 0x00, 4, 0, 0, 0})).error,
            Malformed::bad_sdo_size);
  EXPECT_EQ(decode_sdo_request(frame(0x585, {0x40, 0, 0, 0, 0, 0, 0, 0})).error,
            Malformed::wrong_identifier);
  // Expedited without size: 4 data bytes.
  const SdoMessage m = decode_sdo_request(frame(0x605, {0x22, 0x17, 0x10, 0x00, 1, 2, 3, 4}));
  EXPECT_EQ(m.error, Malformed::none);
  EXPECT_TRUE(m.expedited);
  EXPECT_FALSE(m.size_indicated);
  EXPECT_EQ(m.data_length, 4);
}

TEST(CanopenSdo, AbortTexts) {
  EXPECT_EQ(sdo_abort_text(0x05030000), "toggle bit not alternated");
  EXPECT_EQ(sdo_abort_text(0x05040000), "SDO protocol timed out");
  EXPECT_EQ(sdo_abort_text(0x06010000), "unsupported access to an object");
  EXPECT_EQ(sdo_abort_text(0x06020000), "object does not exist in the object dictionary");
  EXPECT_EQ(sdo_abort_text(0x06040041), "object cannot be mapped to the PDO");
  EXPECT_EQ(sdo_abort_text(0x06070010),
            "data type does not match, length of service parameter does not match");
  EXPECT_EQ(sdo_abort_text(0x06090011), "sub-index does not exist");
  EXPECT_EQ(sdo_abort_text(0x06090030), "invalid value for parameter (download only)");
  EXPECT_EQ(sdo_abort_text(0x08000000), "general error");
  EXPECT_EQ(sdo_abort_text(0x08000020), "data cannot be transferred or stored to the application");
  EXPECT_NE(sdo_abort_text(0x08000021).find("local control"), std::string_view::npos);
  EXPECT_NE(sdo_abort_text(0x08000022).find("present device state"), std::string_view::npos);
  EXPECT_EQ(sdo_abort_text(0x12345678), "unknown abort code");
}

TEST(CanopenPdoMapping, EntryEncodingAndLength) {
  const PdoMapEntry e{0x607A, 0, 32};
  EXPECT_EQ(e.encoded(), 0x607A0020U);
  EXPECT_EQ(PdoMapEntry::decode(0x60410010U), (PdoMapEntry{0x6041, 0, 16}));
  PdoMapping m;
  m.count = 2;
  m.entries[0] = {0x6040, 0, 16};
  m.entries[1] = {0x607A, 0, 32};
  EXPECT_EQ(m.length_bytes(), 6);
}

// A scripted server: the client's segmented download, byte for byte.
TEST(CanopenSdoClient, SegmentedDownloadTogglesAndSizes) {
  struct Port final : CanPort {
    CanIo send(const CanFrame& f) noexcept override {
      sent.push_back(f);
      return CanIo::ok;
    }
    CanIo receive(CanFrame&) noexcept override { return CanIo::empty; }
    CanBusState state() const noexcept override { return CanBusState::error_active; }
    CanPortCounters counters() const noexcept override { return {}; }
    bool fd_enabled() const noexcept override { return false; }
    std::string_view uri() const noexcept override { return "test:script"; }
    std::vector<CanFrame> sent;
  } port;
  SdoClient client(3, 1000000000);
  const std::array<std::uint8_t, 10> data{0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  ASSERT_TRUE(client.start_download(0x2000, 1, data));
  EXPECT_FALSE(client.start_upload(0x1000, 0));  // one transfer at a time
  client.on_cycle(0, port);
  ASSERT_EQ(port.sent.size(), 1U);
  auto m = decode_sdo_request(port.sent[0]);
  EXPECT_EQ(m.service, SdoService::initiate_download);
  EXPECT_FALSE(m.expedited);
  EXPECT_EQ(m.size, 10U);
  client.on_response(encode_sdo_response(3, sdo_initiate_download_response(0x2000, 1)), 1);
  client.on_cycle(1, port);
  m = decode_sdo_request(port.sent[1]);
  EXPECT_EQ(m.service, SdoService::download_segment);
  EXPECT_FALSE(m.toggle);
  EXPECT_EQ(m.data_length, 7);
  EXPECT_FALSE(m.last);
  client.on_response(
      encode_sdo_response(3, sdo_segment(SdoService::download_segment, false, {}, false)), 2);
  client.on_cycle(2, port);
  m = decode_sdo_request(port.sent[2]);
  EXPECT_TRUE(m.toggle);
  EXPECT_EQ(m.data_length, 3);
  EXPECT_TRUE(m.last);
  EXPECT_EQ(m.data[2], 9);
  // A response with the wrong toggle: the client aborts with 0x05030000.
  client.on_response(
      encode_sdo_response(3, sdo_segment(SdoService::download_segment, false, {}, false)), 3);
  EXPECT_EQ(client.state(), SdoTransferState::aborted);
  EXPECT_EQ(client.abort_code(), 0x05030000U);
  client.on_cycle(3, port);
  m = decode_sdo_request(port.sent[3]);
  EXPECT_EQ(m.service, SdoService::abort);
  EXPECT_EQ(m.abort_code, 0x05030000U);
  // Late answers are unexpected, not a new state.
  client.on_response(encode_sdo_response(3, sdo_initiate_download_response(0x2000, 1)), 4);
  EXPECT_EQ(client.counters().unexpected, 1U);
  EXPECT_EQ(client.state(), SdoTransferState::aborted);
  // Malformed responses are counted.
  client.on_response(make_can_frame(0x583, std::array<std::uint8_t, 2>{0x60, 0}), 5);
  EXPECT_EQ(client.counters().malformed, 1U);
  // Too large for the buffer.
  client.reset();
  const std::array<std::uint8_t, kSdoClientBuffer + 1> big{};
  EXPECT_FALSE(client.start_download(0x2000, 1, big));
}

TEST(CanopenSdoClient, UploadLargerThanTheBufferIsAborted) {
  struct Port final : CanPort {
    CanIo send(const CanFrame& f) noexcept override {
      last = f;
      return CanIo::ok;
    }
    CanIo receive(CanFrame&) noexcept override { return CanIo::empty; }
    CanBusState state() const noexcept override { return CanBusState::error_active; }
    CanPortCounters counters() const noexcept override { return {}; }
    bool fd_enabled() const noexcept override { return false; }
    std::string_view uri() const noexcept override { return "test:script"; }
    CanFrame last;
  } port;
  SdoClient client(3, 1000000000);
  ASSERT_TRUE(client.start_upload(0x1008, 0));
  client.on_cycle(0, port);
  const std::array<std::uint8_t, 0> none{};
  client.on_response(encode_sdo_response(3, sdo_initiate_upload_response(0x1008, 0, none, 1000)),
                     1);
  EXPECT_EQ(client.state(), SdoTransferState::aborted);
  EXPECT_EQ(client.abort_code(), sdo_abort_code::kOutOfMemory);
  client.on_cycle(1, port);
  EXPECT_EQ(decode_sdo_request(port.last).abort_code, sdo_abort_code::kOutOfMemory);
}

}  // namespace
}  // namespace teleassist::drivers::canopen
