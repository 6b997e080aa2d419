// The kernel-independent logic behind SocketCanPort (issue 16 items 4, 8, 11): error-frame
// decoding into the bus state (leaving bus-off on CAN_ERR_CRTL_ACTIVE too), the re-read of the
// interface flags after a bus-off (an `ip link set down/up` sends no error frame), the TX
// backlog bound from the own-message echo, CAN_RAW filter semantics for error filters, and the
// router counting consumed error frames against max_frames. The same paths against the kernel
// are in socketcan_port_test.cpp (vcan; skipped without AF_CAN).
#include <gtest/gtest.h>

#include <array>
#include <cstddef>
#include <deque>

#include "teleassist/drivers/can_error.hpp"
#include "teleassist/drivers/can_filter.hpp"
#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/can_tx_backlog.hpp"

namespace teleassist::drivers {
namespace {

// Item 8: controller drivers report the return to error-active with CAN_ERR_CRTL_ACTIVE (e.g.
// after a restart that does not emit CAN_ERR_RESTARTED); it ends bus-off like RESTARTED does.
TEST(CanErrorFrames, CrtlActiveLeavesBusOff) {
  CanBusState state = CanBusState::error_active;
  CanPortCounters counters;
  apply_can_error_frame(make_can_state_frame(CanBusState::bus_off), state, counters);
  ASSERT_EQ(state, CanBusState::bus_off);
  // Warning/passive reports while bus-off do not revive the node.
  apply_can_error_frame(make_can_error_frame(kCanErrCrtl, kCanErrCrtlTxPassive), state, counters);
  EXPECT_EQ(state, CanBusState::bus_off);
  apply_can_error_frame(make_can_error_frame(kCanErrCrtl, kCanErrCrtlActive), state, counters);
  EXPECT_EQ(state, CanBusState::error_active);
  EXPECT_EQ(counters.bus_off_events, 1U);
}

// Item 8: after a bus-off with restart-ms 0, `ip link set canN down; ip link set canN up`
// restarts the controller without any error frame; the port re-reads the interface flags and
// leaves bus-off once it has seen the link down and up again (running).
TEST(CanLinkRecovery, DownThenUpEndsBusOffAndNothingElseDoes) {
  CanLinkRecovery r;
  EXPECT_EQ(r.observe(CanBusState::bus_off, {.up = true, .running = true}), CanBusState::bus_off);
  EXPECT_EQ(r.observe(CanBusState::bus_off, {.up = true, .running = false}), CanBusState::bus_off);
  EXPECT_EQ(r.observe(CanBusState::bus_off, {.up = false, .running = false}), CanBusState::bus_off);
  EXPECT_TRUE(r.saw_down());
  EXPECT_EQ(r.observe(CanBusState::bus_off, {.up = true, .running = false}), CanBusState::bus_off);
  EXPECT_EQ(r.observe(CanBusState::bus_off, {.up = true, .running = true}),
            CanBusState::error_active);
  EXPECT_FALSE(r.saw_down());  // consumed by the recovery
  // A send that failed with ENETDOWN is the same evidence as the flags.
  r.link_down();
  EXPECT_EQ(r.observe(CanBusState::bus_off, {.up = true, .running = true}),
            CanBusState::error_active);
  // Not bus-off: the flags change nothing (the error frames are the source of the state).
  EXPECT_EQ(r.observe(CanBusState::error_passive, {.up = true, .running = true}),
            CanBusState::error_passive);
}

// Item 4: frames accepted by send() are only queued; the echo of the own message
// (CAN_RAW_RECV_OWN_MSGS, MSG_CONFIRM) says a frame made it onto the wire. More than `limit`
// unconfirmed frames means the queue is backing up (congestion, no ACK): send() is refused
// instead of letting old RPDOs and SYNCs go out late.
TEST(CanTxBacklog, RefusesBeyondTheLimitUntilEchoesConfirm) {
  CanTxBacklog b(3);
  EXPECT_TRUE(b.may_send());
  b.on_sent();
  b.on_sent();
  b.on_sent();
  EXPECT_EQ(b.in_flight(), 3U);
  EXPECT_FALSE(b.may_send());
  b.on_confirmed();
  EXPECT_TRUE(b.may_send());
  EXPECT_EQ(b.in_flight(), 2U);
  // An echo lost to an RX overflow would otherwise block forever: resynchronise.
  b.on_sent();
  b.on_rx_overflow();
  EXPECT_EQ(b.in_flight(), 0U);
  // More confirmations than sends (frames of another socket) never underflow.
  b.on_confirmed();
  EXPECT_EQ(b.in_flight(), 0U);
  // Limit 0: no bound.
  CanTxBacklog unbounded(0);
  for (int i = 0; i < 1000; ++i) unbounded.on_sent();
  EXPECT_TRUE(unbounded.may_send());
}

// Item 11: the kernel (net/can/af_can.c, can_rcv_list_find) makes a filter whose mask has
// CAN_ERR_FLAG an error filter: it passes error frames of the classes in its mask and no data
// frame. Stripping the flag turned it into a data filter.
TEST(CanFilterSemantics, AMaskWithTheErrorFlagIsAnErrorFilter) {
  CanFilterSet set;
  const std::array<CanFilter, 1> filters{CanFilter{kCanErrFlag, kCanErrFlag | kCanErrBusOff}};
  set.assign(filters, 0);
  EXPECT_FALSE(set.accepts(make_can_frame(0x123, {})));
  EXPECT_FALSE(set.accepts(make_can_frame(0x000, {})));
  EXPECT_TRUE(set.accepts(make_can_error_frame(kCanErrBusOff)));
  EXPECT_FALSE(set.accepts(make_can_error_frame(kCanErrCrtl)));
  // A data filter next to it still works, and the error mask still adds classes.
  const std::array<CanFilter, 2> both{CanFilter{kCanErrFlag, kCanErrFlag | kCanErrBusOff},
                                      CanFilter{0x180, 0x780}};
  set.assign(both, kCanErrCrtl);
  EXPECT_TRUE(set.accepts(make_can_frame(0x185, {})));
  EXPECT_FALSE(set.accepts(make_can_frame(0x205, {})));
  EXPECT_TRUE(set.accepts(make_can_error_frame(kCanErrCrtl)));
  EXPECT_TRUE(set.accepts(make_can_error_frame(kCanErrBusOff)));
  EXPECT_FALSE(set.accepts(make_can_error_frame(kCanErrAck)));
}

// A port that consumes error frames one call at a time (as SocketCanPort does).
class ErrorStormPort final : public CanPort {
 public:
  CanIo send(const CanFrame& /*frame*/) noexcept override { return CanIo::ok; }
  CanIo receive(CanFrame& frame) noexcept override {
    if (queue_.empty()) return CanIo::empty;
    const CanFrame f = queue_.front();
    queue_.pop_front();
    if (f.error()) {
      apply_can_error_frame(f, state_, counters_);
      return CanIo::consumed;
    }
    frame = f;
    return CanIo::ok;
  }
  [[nodiscard]] CanBusState state() const noexcept override { return state_; }
  [[nodiscard]] CanPortCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] bool fd_enabled() const noexcept override { return false; }
  [[nodiscard]] std::string_view uri() const noexcept override { return "test:storm"; }
  std::deque<CanFrame> queue_;

 private:
  CanBusState state_ = CanBusState::error_active;
  CanPortCounters counters_;
};

class CountingNode final : public CanNode {
 public:
  [[nodiscard]] bool accepts(const CanFrame& /*frame*/) const noexcept override { return true; }
  void on_frame(const CanFrame& /*frame*/, std::int64_t /*now_ns*/) noexcept override { ++frames; }
  void on_cycle(std::int64_t /*now_ns*/, CanPort& /*tx*/) noexcept override {}
  int frames = 0;
};

// Item 11: a bus-error storm is bounded by the router's max_frames, not only by SO_RCVBUF.
TEST(CanNodeRouter, ConsumedErrorFramesCountAgainstMaxFrames) {
  ErrorStormPort port;
  for (int i = 0; i < 100; ++i) port.queue_.push_back(make_can_error_frame(kCanErrProt));
  port.queue_.push_back(make_can_frame(0x181, {}));
  CountingNode node;
  CanNodeRouter<2> router(port);
  router.attach(node);
  EXPECT_EQ(router.receive_all(0, 10), 10U);
  EXPECT_EQ(port.queue_.size(), 91U);
  EXPECT_EQ(port.counters().error_frames, 10U);
  EXPECT_EQ(node.frames, 0);
  EXPECT_EQ(router.receive_all(0, 1000), 91U);
  EXPECT_EQ(node.frames, 1);  // the data frame behind the storm, delivered
}

}  // namespace
}  // namespace teleassist::drivers
