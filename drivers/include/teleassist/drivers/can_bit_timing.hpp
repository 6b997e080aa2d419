#pragma once
// How long a frame occupies the wire, for the bit-time budget of the userspace buses and the
// bus-load check of the configuration (docs/can.md derives the formulas).
//
// Classic CAN, worst-case bit stuffing (Davis, Burns, Bril, Lukkien 2007, "Controller Area
// Network (CAN) schedulability analysis: refuted, revisited and revised", eq. 4):
//   bits = g + 8n + 13 + ⌊(g + 8n − 1) / 4⌋,  g = 34 (11-bit ID) or 54 (29-bit ID)
// where g + 8n bits (SOF … CRC) are exposed to stuffing and 13 are not (CRC delimiter, ACK slot
// and delimiter, 7 EOF, 3 intermission). An 8-byte 11-bit frame: 111 bits unstuffed, 135 with
// worst-case stuffing. Remote frames carry no data field (n = 0 whatever the DLC).
//
// CAN FD (ISO 11898-1:2015): the arbitration phase and the ACK/EOF/intermission run at the
// nominal rate, ESI…CRC delimiter at the data rate when BRS is set. Dynamic stuffing (worst case,
// one bit per 4) covers SOF … data, the CRC field has fixed stuff bits (stuff count + CRC-17 or
// CRC-21, one fixed bit per 4 plus one before).

#include <cstdint>

#include "teleassist/drivers/can_frame.hpp"

namespace teleassist::drivers {

struct CanFrameBits {
  std::uint32_t nominal = 0;  // bits at the nominal bit rate
  std::uint32_t data = 0;     // bits at the data bit rate (CAN FD with BRS only)
  [[nodiscard]] constexpr std::uint32_t total() const noexcept { return nominal + data; }
};

// Classic frame with n data bytes (n ≤ 8), worst-case stuffing, including the intermission.
[[nodiscard]] constexpr std::uint32_t can_classic_frame_bits(bool extended,
                                                             std::uint32_t n) noexcept {
  const std::uint32_t g = extended ? 54U : 34U;
  const std::uint32_t exposed = g + 8U * n;
  return exposed + 13U + (exposed - 1U) / 4U;
}
static_assert(can_classic_frame_bits(false, 8) == 135);
static_assert(can_classic_frame_bits(false, 0) == 55);
static_assert(can_classic_frame_bits(true, 8) == 160);

// CAN FD frame with n data bytes (a valid FD length), worst-case stuffing.
[[nodiscard]] constexpr CanFrameBits can_fd_frame_bits(bool extended, std::uint32_t n,
                                                       bool brs) noexcept {
  // SOF, ID, (SRR, IDE, ID ext) | (RRS, IDE), RRS, FDF, res, BRS.
  const std::uint32_t arbitration = extended ? 36U : 17U;
  const std::uint32_t control_data = 5U + 8U * n;  // ESI, DLC, data
  const std::uint32_t dynamic = arbitration + control_data;
  const std::uint32_t stuff_all = (dynamic - 1U) / 4U;
  const std::uint32_t stuff_arbitration = (arbitration - 1U) / 4U;
  const std::uint32_t crc = n <= 16U ? 17U : 21U;
  const std::uint32_t crc_field = 4U + crc + (4U + crc + 3U) / 4U;  // stuff count, CRC, fixed
  const std::uint32_t fast = control_data + (stuff_all - stuff_arbitration) + crc_field + 1U;
  const std::uint32_t slow = arbitration + stuff_arbitration + 12U;  // ACK 2, EOF 7, IFS 3
  if (brs) return {slow, fast};
  return {slow + fast, 0};
}

// Wire bits of a frame as it would be sent (classic or FD by frame.fd(); error frames, which the
// userspace buses deliver without wire time, count as 0).
[[nodiscard]] constexpr CanFrameBits can_frame_bits(const CanFrame& frame) noexcept {
  if (frame.error()) return {};
  if (frame.fd()) {
    return can_fd_frame_bits(frame.extended(), frame.length, (frame.flags & kCanFdBrs) != 0);
  }
  const std::uint32_t n = frame.remote() ? 0U : frame.length;
  return {can_classic_frame_bits(frame.extended(), n), 0};
}

// Nanoseconds on the wire, rounded up. data_bitrate_bps ≤ 0 means "same as nominal".
[[nodiscard]] constexpr std::int64_t can_wire_time_ns(CanFrameBits bits, std::int64_t bitrate_bps,
                                                      std::int64_t data_bitrate_bps) noexcept {
  const std::int64_t data_rate = data_bitrate_bps > 0 ? data_bitrate_bps : bitrate_bps;
  const auto ns = [](std::int64_t b, std::int64_t rate) {
    return (b * 1'000'000'000 + rate - 1) / rate;
  };
  return ns(bits.nominal, bitrate_bps) + (bits.data == 0 ? 0 : ns(bits.data, data_rate));
}

// ---------------------------------------------------------------------------------------------
// The bit-time budget [DESIGN §5]. Time is cut into budget periods (the control period, 1 ms);
// each period offers period_ns of wire time. Frames are placed on one wire time line in send
// order: `position` is where the previous frame ended. A frame that still fits into the current
// period is delivered at once; one that does not is placed at the start of the next period with
// room (a frame never straddles a period boundary unless it is longer than a period) and
// becomes visible to receivers when that period begins — delayed, in order.
struct CanBudgetPlacement {
  std::int64_t start_ns = 0;    // where the frame starts on the wire time line
  std::int64_t end_ns = 0;      // the next frame's `position`
  std::int64_t visible_ns = 0;  // when receivers get it (now, or the start of a later period)
  bool delayed = false;
};

[[nodiscard]] constexpr std::int64_t floor_to_period(std::int64_t t, std::int64_t period) noexcept {
  const std::int64_t r = t % period;
  return r < 0 ? t - r - period : t - r;
}

[[nodiscard]] constexpr CanBudgetPlacement can_budget_place(std::int64_t position,
                                                            std::int64_t now_ns,
                                                            std::int64_t period_ns,
                                                            std::int64_t wire_ns) noexcept {
  const std::int64_t period_start = floor_to_period(now_ns, period_ns);
  std::int64_t start = position > period_start ? position : period_start;
  const std::int64_t offset = start - floor_to_period(start, period_ns);
  if (offset != 0 && offset + wire_ns > period_ns) start += period_ns - offset;
  const bool delayed = start >= period_start + period_ns;
  return {start, start + wire_ns, delayed ? floor_to_period(start, period_ns) : now_ns, delayed};
}

}  // namespace teleassist::drivers
