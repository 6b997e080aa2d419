#pragma once
// Receive filtering with the semantics of the Linux CAN_RAW socket (net/can/af_can.c), shared
// by the userspace buses so that a filter list behaves the same on `mem:`, `shm:` and
// `socketcan:` ports:
//  - a data frame passes when ANY data filter matches; filter f matches when
//    (frame.id & f.mask) == (f.id & f.mask), or with kCanInvFilter in f.id when they differ;
//  - a filter with kCanErrFlag in its mask is an error filter, not a data filter (af_can.c
//    can_rcv_list_find): it passes error frames whose classes meet its mask, and no data frame;
//  - an error frame passes when (frame.id & error_mask & kCanErrMask) != 0 (CAN_RAW_ERR_FILTER)
//    or an error filter passes it;
//  - an empty filter list receives no data frames.
// Difference to the kernel: a frame matching several filters is delivered once (the kernel
// delivers one copy per matching filter unless CAN_RAW_JOIN_FILTERS is set).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "teleassist/drivers/can_frame.hpp"
#include "teleassist/drivers/can_port.hpp"

namespace teleassist::drivers {

[[nodiscard]] constexpr bool can_filter_is_error_filter(const CanFilter& f) noexcept {
  return (f.mask & kCanErrFlag) != 0;
}

// Whether data filter f passes a data frame with identifier `id` (false for error filters).
[[nodiscard]] constexpr bool can_filter_matches(const CanFilter& f, std::uint32_t id) noexcept {
  if (can_filter_is_error_filter(f)) return false;
  const std::uint32_t mask = f.mask;
  const bool equal = (id & mask) == (f.id & mask & ~kCanInvFilter);
  return (f.id & kCanInvFilter) != 0 ? !equal : equal;
}

class CanFilterSet {
 public:
  // Accept every data frame and subscribe to every error class.
  CanFilterSet() noexcept { filters_[0] = CanFilter{0, 0}; }

  // Throws std::invalid_argument for more than kCanMaxFilters filters.
  void assign(std::span<const CanFilter> filters, std::uint32_t error_mask);

  [[nodiscard]] bool accepts(const CanFrame& frame) const noexcept {
    if (frame.error()) {
      if ((frame.id & error_mask_ & kCanErrMask) != 0) return true;
      for (std::size_t i = 0; i < count_; ++i) {
        if (can_filter_is_error_filter(filters_[i]) &&
            (frame.id & filters_[i].mask & kCanErrMask) != 0) {
          return true;
        }
      }
      return false;
    }
    for (std::size_t i = 0; i < count_; ++i) {
      if (can_filter_matches(filters_[i], frame.id)) return true;
    }
    return false;
  }
  [[nodiscard]] std::span<const CanFilter> filters() const noexcept {
    return {filters_.data(), count_};
  }
  [[nodiscard]] std::uint32_t error_mask() const noexcept { return error_mask_; }

 private:
  std::array<CanFilter, kCanMaxFilters> filters_{};
  std::size_t count_ = 1;
  std::uint32_t error_mask_ = kCanErrAllClasses;
};

}  // namespace teleassist::drivers
