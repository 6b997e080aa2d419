// Fuzz target: JR3 frames. The input is a stream of records
//   uint32 id (little-endian, SocketCAN flag bits included) | uint8 length | uint8 flags | data
// with min(length, 64) data bytes (fewer if the input ends). Every frame goes through
// decode_jr3, describe_jr3_frame (one context for the whole stream, so full-scale learning is
// exercised) and a Jr3Sensor. Checked: decoding is total; what decodes re-encodes to the same
// frame; descriptions are non-empty and say MALFORMED exactly for malformed frames; the driver
// never reports a valid wrench outside `running`.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "teleassist/drivers/jr3_decode.hpp"
#include "teleassist/drivers/jr3_protocol.hpp"
#include "teleassist/drivers/jr3_sensor.hpp"

namespace {

using namespace teleassist::drivers;

// Accepts and drops every frame (the driver's commands go nowhere).
class NullPort final : public CanPort {
 public:
  CanIo send(const CanFrame&) noexcept override { return CanIo::ok; }
  CanIo receive(CanFrame&) noexcept override { return CanIo::empty; }
  [[nodiscard]] CanBusState state() const noexcept override { return CanBusState::error_active; }
  [[nodiscard]] CanPortCounters counters() const noexcept override { return {}; }
  [[nodiscard]] bool fd_enabled() const noexcept override { return false; }
  [[nodiscard]] std::string_view uri() const noexcept override { return "fuzz:null"; }
};

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  teleassist::config::Jr3Parameters params;
  params.node_id = 3;
  params.ack_timeout_s = 0.003;
  params.settle_s = 0.002;
  params.stale_cycles = 2;
  Jr3Sensor sensor(params, 1);
  NullPort port;
  Jr3DecodeContext context;
  std::int64_t now = 0;
  std::size_t at = 0;
  while (at + 6 <= size) {
    CanFrame f;
    f.id = static_cast<std::uint32_t>(data[at]) | (static_cast<std::uint32_t>(data[at + 1]) << 8U) |
           (static_cast<std::uint32_t>(data[at + 2]) << 16U) |
           (static_cast<std::uint32_t>(data[at + 3]) << 24U);
    f.length = data[at + 4];
    f.flags = data[at + 5];
    at += 6;
    const std::size_t n = std::min<std::size_t>({f.length, kCanMaxFdData, size - at});
    std::copy_n(data + at, n, f.data.begin());
    at += n;

    const Jr3Decoded d = decode_jr3(f);
    if (d.ok()) {
      const CanFrame again = encode_jr3(d.message);
      // (bits 11–28 of a standard ID are not part of it, as in the kernel)
      check(again.identifier() == f.identifier() && again.length == f.length);
      check(std::equal(again.data.begin(), again.data.begin() + again.length, f.data.begin()));
    }
    const std::string text = describe_jr3_frame(f, context);
    check(!text.empty());
    check((text.find("MALFORMED") != std::string::npos) == !d.ok());

    now += 1'000'000;
    if (sensor.accepts(f)) sensor.on_frame(f, now);
    sensor.on_cycle(now, port);
    check(!sensor.wrench_valid() || sensor.state() == Jr3SensorState::running);
  }
  return 0;
}
