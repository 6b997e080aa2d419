// Error-frame decoding shared by every CanPort implementation.
#include "teleassist/drivers/can_error.hpp"

#include <stdexcept>

#include "teleassist/drivers/can_filter.hpp"

namespace teleassist::drivers {

CanFrame make_can_state_frame(CanBusState state) noexcept {
  switch (state) {
    case CanBusState::bus_off:
      return make_can_error_frame(kCanErrBusOff | kCanErrCnt, 0, 255, 0);
    case CanBusState::error_passive:
      return make_can_error_frame(kCanErrCrtl | kCanErrCnt,
                                  kCanErrCrtlRxPassive | kCanErrCrtlTxPassive, 128, 128);
    case CanBusState::error_warning:
      return make_can_error_frame(kCanErrCrtl | kCanErrCnt,
                                  kCanErrCrtlRxWarning | kCanErrCrtlTxWarning, 96, 96);
    case CanBusState::error_active:
      break;
  }
  return make_can_error_frame(kCanErrRestarted | kCanErrCrtl | kCanErrCnt, kCanErrCrtlActive, 0, 0);
}

void apply_can_error_frame(const CanFrame& frame, CanBusState& state,
                           CanPortCounters& counters) noexcept {
  ++counters.error_frames;
  const std::uint32_t classes = frame.id & kCanErrMask;
  if ((classes & kCanErrCnt) != 0 && frame.length >= kCanErrDlc) {
    counters.tx_error_count = frame.data[6];
    counters.rx_error_count = frame.data[7];
  }
  if ((classes & kCanErrRestarted) != 0) state = CanBusState::error_active;
  // Bus-off is left through a restart (restart-ms or `ip link set … type can restart`: RESTARTED)
  // or when the controller reports error-active again (CAN_ERR_CRTL_ACTIVE, which drivers send
  // on the way back); warning/passive reports while bus-off do not revive the node. A down/up
  // of the link sends no frame at all: SocketCanPort re-reads the interface flags for that.
  if ((classes & kCanErrCrtl) != 0 && frame.length >= 2) {
    const std::uint8_t c = frame.data[1];
    if (state == CanBusState::bus_off) {
      if ((c & kCanErrCrtlActive) != 0 &&
          (c & (kCanErrCrtlRxPassive | kCanErrCrtlTxPassive | kCanErrCrtlRxWarning |
                kCanErrCrtlTxWarning)) == 0) {
        state = CanBusState::error_active;
      }
    } else if ((c & (kCanErrCrtlRxPassive | kCanErrCrtlTxPassive)) != 0) {
      state = CanBusState::error_passive;
    } else if ((c & (kCanErrCrtlRxWarning | kCanErrCrtlTxWarning)) != 0) {
      state = CanBusState::error_warning;
    } else if ((c & kCanErrCrtlActive) != 0) {
      state = CanBusState::error_active;
    }
  }
  if ((classes & kCanErrBusOff) != 0) {
    if (state != CanBusState::bus_off) ++counters.bus_off_events;
    state = CanBusState::bus_off;
  }
}

void CanFilterSet::assign(std::span<const CanFilter> filters, std::uint32_t error_mask) {
  if (filters.size() > kCanMaxFilters) {
    throw std::invalid_argument("at most 64 CAN receive filters per port (kCanMaxFilters)");
  }
  count_ = filters.size();
  for (std::size_t i = 0; i < count_; ++i) filters_[i] = filters[i];
  error_mask_ = error_mask;
}

}  // namespace teleassist::drivers
