#pragma once
// One CAN frame as it crosses a CanPort [DESIGN §5]: classic CAN (≤ 8 data bytes) or CAN FD
// (≤ 64), with the receive timestamp. The identifier word uses the Linux SocketCAN layout
// (linux/can.h: CAN_EFF_FLAG, CAN_RTR_FLAG, CAN_ERR_FLAG in the top bits), so kernel filter
// semantics (`id & mask == filter_id & mask`) apply unchanged to every port. Trivially
// copyable: frames are copied into shared-memory queues as they are.

#include <array>
#include <cstdint>
#include <span>
#include <type_traits>

namespace teleassist::drivers {

// Identifier flags and masks, bit-identical to linux/can.h (checked in socketcan_port.cpp).
inline constexpr std::uint32_t kCanEffFlag = 0x80000000U;  // 29-bit extended identifier
inline constexpr std::uint32_t kCanRtrFlag = 0x40000000U;  // remote transmission request
inline constexpr std::uint32_t kCanErrFlag = 0x20000000U;  // error message frame
inline constexpr std::uint32_t kCanSffMask = 0x000007FFU;
inline constexpr std::uint32_t kCanEffMask = 0x1FFFFFFFU;
inline constexpr std::uint32_t kCanErrMask = 0x1FFFFFFFU;

inline constexpr std::uint8_t kCanMaxClassicData = 8;
inline constexpr std::uint8_t kCanMaxFdData = 64;

// CAN FD flags (linux/can.h canfd_frame.flags).
inline constexpr std::uint8_t kCanFdBrs = 0x01;  // bit-rate switch
inline constexpr std::uint8_t kCanFdEsi = 0x02;  // error state indicator
// CANFD_FDF: Linux 6.x sets it on every received FD frame (candump -L writes "##5" for BRS).
inline constexpr std::uint8_t kCanFdFdf = 0x04;
inline constexpr std::uint8_t kCanFdFrame = 0x80;  // not a kernel flag: this is an FD frame

struct CanFrame {
  std::uint32_t id = 0;     // identifier | kCanEffFlag | kCanRtrFlag | kCanErrFlag
  std::uint8_t length = 0;  // data bytes: 0–8 classic, FD: 0–8, 12, 16, 20, 24, 32, 48, 64
  std::uint8_t flags = 0;   // kCanFd* bits
  std::uint8_t reserved0 = 0;
  std::uint8_t reserved1 = 0;
  std::int64_t timestamp_ns = 0;  // RX: CLOCK_MONOTONIC time of reception; TX: ignored
  std::array<std::uint8_t, kCanMaxFdData> data{};

  [[nodiscard]] constexpr bool extended() const noexcept { return (id & kCanEffFlag) != 0; }
  [[nodiscard]] constexpr bool remote() const noexcept { return (id & kCanRtrFlag) != 0; }
  [[nodiscard]] constexpr bool error() const noexcept { return (id & kCanErrFlag) != 0; }
  [[nodiscard]] constexpr bool fd() const noexcept { return (flags & kCanFdFrame) != 0; }
  // The 11- or 29-bit identifier without flags.
  [[nodiscard]] constexpr std::uint32_t identifier() const noexcept {
    return extended() ? (id & kCanEffMask) : (id & kCanSffMask);
  }
  [[nodiscard]] std::span<const std::uint8_t> payload() const noexcept {
    return {data.data(), length};
  }
};
static_assert(std::is_trivially_copyable_v<CanFrame>);

// Builds a classic data frame with an 11-bit identifier (length ≤ 8; longer input is cut).
[[nodiscard]] constexpr CanFrame make_can_frame(std::uint32_t id11,
                                                std::span<const std::uint8_t> bytes) noexcept {
  CanFrame f;
  f.id = id11 & kCanSffMask;
  const std::size_t n = bytes.size() < kCanMaxClassicData ? bytes.size() : kCanMaxClassicData;
  f.length = static_cast<std::uint8_t>(n);
  for (std::size_t i = 0; i < n; ++i) f.data[i] = bytes[i];
  return f;
}

// Kernel receive-filter semantics (CAN_RAW_FILTER): a frame passes when
// (frame.id & mask) == (filter.id & mask); with kCanInvFilter in filter.id the test is inverted.
inline constexpr std::uint32_t kCanInvFilter = 0x20000000U;
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;  // 0 = accept everything
};
// Most filters a port takes (the kernel allows 512; a driver needs a handful).
inline constexpr std::size_t kCanMaxFilters = 64;

}  // namespace teleassist::drivers
