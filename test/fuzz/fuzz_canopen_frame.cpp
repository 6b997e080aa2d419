// Fuzz target: the CANopen frame decoders and describe_canopen_frame accept any frame, report
// broken ones as Malformed, and re-encode every well-formed NMT/heartbeat/EMCY/SDO abort frame
// to the same bytes; the Cia402Drive driver consumes any frame without crashing.
// Input: id (uint32 LE, SocketCAN flags included), flags byte, length byte, data bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "teleassist/drivers/canopen.hpp"
#include "teleassist/drivers/canopen_decode.hpp"
#include "teleassist/drivers/cia402_drive.hpp"

namespace {
using namespace teleassist::drivers;

bool same_bytes(const CanFrame& a, const CanFrame& b) {
  return a.length == b.length && std::memcmp(a.data.data(), b.data.data(), a.length) == 0;
}

void check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 6) return 0;
  CanFrame f;
  std::memcpy(&f.id, data, 4);
  f.flags = data[4];
  const std::size_t n = size - 6 < kCanMaxFdData ? size - 6 : kCanMaxFdData;
  f.length = static_cast<std::uint8_t>(data[5] <= n ? data[5] : n);
  std::memcpy(f.data.data(), data + 6, f.length);

  const auto nmt = canopen::decode_nmt(f);
  if (nmt.error == canopen::Malformed::none) {
    check(same_bytes(canopen::encode_nmt(nmt.command, nmt.node), f));
  }
  const auto hb = canopen::decode_heartbeat(f);
  if (hb.error == canopen::Malformed::none) {
    check(same_bytes(canopen::encode_heartbeat(hb.node, hb.state), f));
    check(hb.node >= 1 && hb.node <= 127);
  }
  const auto emcy = canopen::decode_emcy(f);
  if (emcy.error == canopen::Malformed::none) {
    check(same_bytes(
        canopen::encode_emcy(emcy.node, emcy.error_code, emcy.error_register, emcy.vendor), f));
  }
  for (const bool request : {true, false}) {
    const auto m = request ? canopen::decode_sdo_request(f) : canopen::decode_sdo_response(f);
    if (m.error != canopen::Malformed::none) continue;
    check(m.data_length <= canopen::kSdoSegmentBytes);
    if (m.service == canopen::SdoService::abort) {
      const int node = canopen::classify_cob_id(f.identifier()).node;
      const CanFrame again =
          request ? canopen::encode_sdo_request(node, m) : canopen::encode_sdo_response(node, m);
      // Bits 4..0 of an abort's byte 0 are reserved; the decoder tolerates them.
      CanFrame masked = f;
      masked.data[0] &= 0xE0U;
      check(same_bytes(again, masked));
      check(!canopen::sdo_abort_text(m.abort_code).empty());
    }
  }
  (void)canopen::decode_sync(f);
  (void)canopen::emcy_code_text(emcy.error_code);

  static CanopenDecodeContext default_context;
  static CanopenDecodeContext drive_context = [] {
    CanopenDecodeContext c;
    for (int node = 1; node <= 127; node += 7) c.set_cia402_drive(node);
    return c;
  }();
  check(!describe_canopen_frame(f, default_context).empty());
  check(!describe_canopen_frame(f, drive_context).empty());

  static Cia402Drive drive = [] {
    teleassist::config::DriveParameters p;
    p.node_id = 5;
    return Cia402Drive(p);
  }();
  if (drive.accepts(f)) drive.on_frame(f, 0);
  return 0;
}
