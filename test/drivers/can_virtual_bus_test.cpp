// VirtualCanBus (`mem:`): broadcast, filters, queue bounds, faults, the bit-time budget.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "alloc_counter.hpp"
#include "teleassist/drivers/can_bit_timing.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/drivers/virtual_can_bus.hpp"

namespace teleassist::drivers {
namespace {

constexpr std::int64_t kMs = 1'000'000;

CanFrame frame(std::uint32_t id, std::uint8_t length = 8, std::uint8_t fill = 0) {
  CanFrame f;
  f.id = id;
  f.length = length;
  for (std::uint8_t i = 0; i < length; ++i) f.data[i] = static_cast<std::uint8_t>(fill + i);
  return f;
}

std::vector<std::uint32_t> drain_ids(CanPort& port) {
  std::vector<std::uint32_t> ids;
  CanFrame f;
  while (port.receive(f) == CanIo::ok) ids.push_back(f.id);
  return ids;
}

TEST(CanBitTiming, ClassicWorstCaseStuffing) {
  // 8-byte 11-bit frame: 111 bits unstuffed (incl. 3-bit intermission) + 24 stuff bits.
  EXPECT_EQ(can_classic_frame_bits(false, 8), 135u);
  EXPECT_EQ(can_classic_frame_bits(false, 6), 115u);
  EXPECT_EQ(can_classic_frame_bits(false, 4), 95u);
  EXPECT_EQ(can_classic_frame_bits(false, 0), 55u);
  EXPECT_EQ(can_classic_frame_bits(true, 0), 80u);
  CanFrame remote = frame(0x123, 8);
  remote.id |= kCanRtrFlag;
  EXPECT_EQ(can_frame_bits(remote).total(), 55u);  // no data field on the wire
  EXPECT_EQ(can_wire_time_ns(can_frame_bits(frame(0x123, 8)), 1'000'000, 0), 135'000);
  EXPECT_EQ(can_wire_time_ns(can_frame_bits(frame(0x123, 8)), 500'000, 0), 270'000);
}

TEST(CanBitTiming, FdDataPhaseRunsAtTheDataRate) {
  const CanFrameBits slow = can_fd_frame_bits(false, 64, false);
  const CanFrameBits fast = can_fd_frame_bits(false, 64, true);
  EXPECT_EQ(slow.data, 0u);
  EXPECT_EQ(slow.total(), fast.total());
  EXPECT_GT(fast.data, 8u * 64u);
  EXPECT_LT(fast.nominal, 40u);
  EXPECT_LT(can_wire_time_ns(fast, 1'000'000, 5'000'000),
            can_wire_time_ns(slow, 1'000'000, 5'000'000));
  // CRC-21 above 16 bytes: 4 more CRC bits and one more fixed stuff bit.
  EXPECT_GT(
      can_fd_frame_bits(false, 20, false).total() - can_fd_frame_bits(false, 16, false).total(),
      32u);
}

TEST(CanBudget, PlacementFillsPeriodsInOrder) {
  // 1 ms periods, 400 µs frames: two fit, the third starts the next period.
  auto a = can_budget_place(0, 5 * kMs + 10, kMs, 400'000);
  EXPECT_FALSE(a.delayed);
  EXPECT_EQ(a.start_ns, 5 * kMs);
  auto b = can_budget_place(a.end_ns, 5 * kMs + 20, kMs, 400'000);
  EXPECT_FALSE(b.delayed);
  auto c = can_budget_place(b.end_ns, 5 * kMs + 30, kMs, 400'000);
  EXPECT_TRUE(c.delayed);
  EXPECT_EQ(c.start_ns, 6 * kMs);
  EXPECT_EQ(c.visible_ns, 6 * kMs);
}

struct Fixture : ::testing::Test {
  ManualCanClock clock{1000 * kMs};
  VirtualCanBus bus{"test", {}, clock};
};

using CanVirtualBus = Fixture;

TEST_F(CanVirtualBus, EveryEndpointButTheSenderReceives) {
  auto a = bus.open_port();
  auto b = bus.open_port();
  auto c = bus.open_port();
  EXPECT_EQ(a->uri(), "mem:test");
  ASSERT_EQ(a->send(frame(0x181)), CanIo::ok);
  ASSERT_EQ(b->send(frame(0x182)), CanIo::ok);
  EXPECT_EQ(drain_ids(*a), (std::vector<std::uint32_t>{0x182}));
  EXPECT_EQ(drain_ids(*b), (std::vector<std::uint32_t>{0x181}));
  EXPECT_EQ(drain_ids(*c), (std::vector<std::uint32_t>{0x181, 0x182}));
  EXPECT_EQ(a->counters().tx_frames, 1u);
  EXPECT_EQ(c->counters().rx_frames, 2u);
}

TEST_F(CanVirtualBus, ReceiveOwnIsAnOption) {
  auto a = bus.open_port({.receive_own = true});
  ASSERT_EQ(a->send(frame(0x100)), CanIo::ok);
  CanFrame f;
  ASSERT_EQ(a->receive(f), CanIo::ok);
  EXPECT_EQ(f.id, 0x100u);
  EXPECT_EQ(f.timestamp_ns, clock.now_ns());
  EXPECT_EQ(f.data[7], 7);
}

TEST_F(CanVirtualBus, KernelFilterSemantics) {
  auto tx = bus.open_port();
  auto rx = bus.open_port();
  // Node 5's TPDO1 exactly, plus every extended frame 0x1234xxxx.
  const std::array<CanFilter, 2> filters{
      CanFilter{0x185, kCanSffMask | kCanEffFlag | kCanRtrFlag},
      CanFilter{kCanEffFlag | 0x12340000U, kCanEffFlag | 0x1FFF0000U}};
  ASSERT_TRUE(rx->set_filters(filters));
  for (std::uint32_t id : {0x185U, 0x186U, 0x185U | kCanRtrFlag, kCanEffFlag | 0x185U,
                           kCanEffFlag | 0x12345678U, kCanEffFlag | 0x12350000U}) {
    ASSERT_EQ(tx->send(frame(id, 2)), CanIo::ok);
  }
  EXPECT_EQ(drain_ids(*rx), (std::vector<std::uint32_t>{0x185, kCanEffFlag | 0x12345678U}));

  // Inverted: everything except the SYNC (0x080).
  const std::array<CanFilter, 1> inverted{CanFilter{0x080 | kCanInvFilter, kCanSffMask}};
  ASSERT_TRUE(rx->set_filters(inverted));
  for (std::uint32_t id : {0x080U, 0x081U, 0x700U}) ASSERT_EQ(tx->send(frame(id, 0)), CanIo::ok);
  EXPECT_EQ(drain_ids(*rx), (std::vector<std::uint32_t>{0x081, 0x700}));

  // No filters: nothing.
  ASSERT_TRUE(rx->set_filters({}));
  ASSERT_EQ(tx->send(frame(0x123)), CanIo::ok);
  EXPECT_TRUE(drain_ids(*rx).empty());
  EXPECT_EQ(rx->rx_pending(), 0u);

  std::vector<CanFilter> too_many(kCanMaxFilters + 1);
  EXPECT_THROW(rx->set_filters(too_many), std::invalid_argument);
}

TEST_F(CanVirtualBus, ErrorMaskSelectsErrorClasses) {
  auto subscribed = bus.open_port();
  auto only_crtl = bus.open_port();
  ASSERT_TRUE(only_crtl->set_filters(std::array{CanFilter{0, 0}}, kCanErrCrtl));
  bus.inject_error_frame(make_can_error_frame(kCanErrBusOff));
  bus.inject_error_frame(make_can_error_frame(kCanErrCrtl, kCanErrCrtlRxPassive));
  EXPECT_TRUE(drain_ids(*subscribed).empty());  // consumed, not returned
  EXPECT_TRUE(drain_ids(*only_crtl).empty());
  EXPECT_EQ(subscribed->counters().error_frames, 2u);
  EXPECT_EQ(subscribed->counters().bus_off_events, 1u);
  EXPECT_EQ(subscribed->state(), CanBusState::bus_off);
  EXPECT_EQ(only_crtl->counters().error_frames, 1u);
  EXPECT_EQ(only_crtl->state(), CanBusState::error_passive);
  EXPECT_EQ(subscribed->send(frame(0x200)), CanIo::bus_off);
  bus.inject_error_frame(make_can_error_frame(kCanErrRestarted));
  (void)drain_ids(*subscribed);
  EXPECT_EQ(subscribed->state(), CanBusState::error_active);
  EXPECT_EQ(subscribed->send(frame(0x200)), CanIo::ok);
}

TEST_F(CanVirtualBus, ErrorCountersAreDecoded) {
  auto a = bus.open_port();
  bus.inject_error_frame(
      make_can_error_frame(kCanErrCrtl | kCanErrCnt, kCanErrCrtlTxWarning, 97, 3));
  (void)drain_ids(*a);
  EXPECT_EQ(a->state(), CanBusState::error_warning);
  EXPECT_EQ(a->counters().tx_error_count, 97);
  EXPECT_EQ(a->counters().rx_error_count, 3);
}

TEST_F(CanVirtualBus, BusOffRefusesSendsAndDropsQueuedFrames) {
  auto a = bus.open_port();
  auto b = bus.open_port();
  // Fill the period so that frames are waiting on the wire.
  int sent = 0;
  while (bus.backlog() < 5) {
    ASSERT_EQ(a->send(frame(0x201)), CanIo::ok);
    ++sent;
  }
  bus.set_state(CanBusState::bus_off);
  EXPECT_EQ(bus.backlog(), 0u);
  EXPECT_EQ(a->state(), CanBusState::bus_off);
  EXPECT_EQ(a->send(frame(0x201)), CanIo::bus_off);
  clock.advance_ns(10 * kMs);
  const auto got = drain_ids(*b);
  EXPECT_EQ(static_cast<int>(got.size()), sent - 5);  // the delayed five are never delivered
  EXPECT_EQ(b->counters().bus_off_events, 1u);
  bus.set_state(CanBusState::error_active);
  (void)drain_ids(*a);
  EXPECT_EQ(a->state(), CanBusState::error_active);
  EXPECT_EQ(a->send(frame(0x201)), CanIo::ok);
}

TEST_F(CanVirtualBus, SetStatePassiveIsDecodedByEveryEndpoint) {
  auto a = bus.open_port();
  bus.set_state(CanBusState::error_passive);
  EXPECT_EQ(a->state(), CanBusState::error_passive);
  (void)drain_ids(*a);
  EXPECT_EQ(a->counters().error_frames, 1u);
  EXPECT_EQ(a->send(frame(0x100)), CanIo::ok);  // passive nodes still transmit
}

TEST_F(CanVirtualBus, FullRxQueueDropsNewFramesAndCounts) {
  VirtualCanBus small("small", {.budget_period_ns = 0, .rx_queue_frames = 8}, clock);
  auto tx = small.open_port();
  auto rx = small.open_port();
  for (std::uint32_t i = 0; i < 20; ++i) ASSERT_EQ(tx->send(frame(0x100 + i)), CanIo::ok);
  const auto got = drain_ids(*rx);
  ASSERT_EQ(got.size(), 8u);
  EXPECT_EQ(got.front(), 0x100u);  // the oldest are kept, like a full socket buffer
  EXPECT_EQ(got.back(), 0x107u);
  EXPECT_EQ(rx->counters().rx_dropped, 12u);
}

TEST_F(CanVirtualBus, InvalidFramesAreRefused) {
  auto a = bus.open_port();
  EXPECT_EQ(a->send(frame(0x100, 9)), CanIo::invalid);
  CanFrame fd = frame(0x100, 12);
  fd.flags = kCanFdFrame;
  EXPECT_EQ(a->send(fd), CanIo::invalid);  // classic bus
  EXPECT_EQ(a->send(make_can_error_frame(kCanErrBusOff)), CanIo::invalid);
  VirtualCanBus fd_bus("fd", {.data_bitrate_bps = 5'000'000}, clock);
  auto b = fd_bus.open_port();
  auto c = fd_bus.open_port();
  EXPECT_TRUE(b->fd_enabled());
  EXPECT_EQ(b->send(fd), CanIo::ok);
  fd.length = 13;
  EXPECT_EQ(b->send(fd), CanIo::invalid);
  CanFrame got;
  ASSERT_EQ(c->receive(got), CanIo::ok);
  EXPECT_TRUE(got.fd());
  EXPECT_EQ(got.length, 12);
}

TEST_F(CanVirtualBus, UnderSubscribedBusDelaysNothing) {
  auto a = bus.open_port();
  auto b = bus.open_port();
  // 7 × 135 µs = 945 µs < 1 ms per period.
  for (int cycle = 0; cycle < 100; ++cycle) {
    for (int i = 0; i < 7; ++i) ASSERT_EQ(a->send(frame(0x200)), CanIo::ok);
    EXPECT_EQ(drain_ids(*b).size(), 7u);
    clock.advance_ns(kMs);
  }
  EXPECT_EQ(a->counters().tx_delayed, 0u);
  EXPECT_EQ(bus.tx_delayed(), 0u);
  EXPECT_NEAR(bus.load(10), 0.945, 1e-9);
}

TEST_F(CanVirtualBus, OverSubscribedBusDelaysInOrderAndCounts) {
  auto a = bus.open_port();
  auto b = bus.open_port();
  // 8 frames per 1 ms period: 7 fit, the 8th goes into the next period, and so on.
  std::uint32_t next_id = 0;
  std::vector<std::uint32_t> got;
  for (int cycle = 0; cycle < 7; ++cycle) {
    for (int i = 0; i < 8; ++i) ASSERT_EQ(a->send(frame(next_id++ & kCanSffMask)), CanIo::ok);
    for (auto id : drain_ids(*b)) got.push_back(id);
    clock.advance_ns(kMs);
  }
  EXPECT_GT(a->counters().tx_delayed, 0u);
  EXPECT_EQ(a->counters().tx_delayed, bus.tx_delayed());
  // Every frame was delivered in order, none lost, though not all in its own period.
  EXPECT_LT(got.size(), 56u);
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], i);
  clock.advance_ns(10 * kMs);
  for (auto id : drain_ids(*b)) got.push_back(id);
  ASSERT_EQ(got.size(), 56u);
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], i);
  EXPECT_EQ(b->counters().rx_dropped, 0u);
}

TEST_F(CanVirtualBus, DelayedFramesAreStampedWithTheirPeriod) {
  auto a = bus.open_port();
  auto b = bus.open_port();
  const std::int64_t t0 = clock.now_ns();
  for (int i = 0; i < 8; ++i) ASSERT_EQ(a->send(frame(0x300)), CanIo::ok);
  EXPECT_EQ(drain_ids(*b).size(), 7u);
  clock.advance_ns(kMs / 2);
  EXPECT_TRUE(drain_ids(*b).empty());  // the next period has not begun
  clock.advance_ns(kMs / 2);
  CanFrame f;
  ASSERT_EQ(b->receive(f), CanIo::ok);
  EXPECT_EQ(f.timestamp_ns, t0 + kMs);
}

TEST_F(CanVirtualBus, TxBacklogBoundMakesSendBusy) {
  VirtualCanBus tight("tight", {.tx_queue_frames = 4}, clock);
  auto a = tight.open_port();
  auto b = tight.open_port();
  int ok = 0;
  CanIo io = CanIo::ok;
  while ((io = a->send(frame(0x400))) == CanIo::ok) ++ok;
  EXPECT_EQ(io, CanIo::busy);
  EXPECT_EQ(ok, 7 + 4);  // one period's worth plus the backlog
  EXPECT_EQ(a->counters().tx_busy, 1u);
  EXPECT_EQ(b->send(frame(0x401)), CanIo::ok);  // another node has its own TX queue
  clock.advance_ns(kMs);
  EXPECT_EQ(a->send(frame(0x400)), CanIo::ok);  // the backlog moved on
}

// Lock-step: the same sends against the same manual clock give the same deliveries.
std::vector<std::int64_t> lock_step_trace() {
  ManualCanClock clock(0);
  VirtualCanBus bus("det", {.bitrate_bps = 500'000}, clock);
  auto a = bus.open_port();
  auto b = bus.open_port();
  std::vector<std::int64_t> trace;
  for (int cycle = 0; cycle < 200; ++cycle) {
    const int n = (cycle * 7) % 6;
    for (int i = 0; i < n; ++i) (void)a->send(frame(static_cast<std::uint32_t>(cycle), 8));
    CanFrame f;
    while (b->receive(f) == CanIo::ok) trace.push_back(f.timestamp_ns * 1000 + f.id);
    clock.advance_ns(kMs);
  }
  trace.push_back(static_cast<std::int64_t>(a->counters().tx_delayed));
  trace.push_back(static_cast<std::int64_t>(a->counters().tx_busy));
  return trace;
}

TEST(CanVirtualBusClock, ManualClockIsDeterministic) {
  const auto first = lock_step_trace();
  EXPECT_EQ(first, lock_step_trace());
  EXPECT_GT(first[first.size() - 2], 0);  // the pattern over-subscribes some periods
}

TEST_F(CanVirtualBus, SendAndReceiveDoNotAllocate) {
  auto a = bus.open_port();
  auto b = bus.open_port();
  CanFrame f = frame(0x123);
  std::size_t received = 0;
  {
    test::AllocationCounter counter;
    for (int cycle = 0; cycle < 50; ++cycle) {
      for (int i = 0; i < 9; ++i) (void)a->send(f);
      CanFrame got;
      while (b->receive(got) == CanIo::ok) ++received;
      bus.inject_error_frame(make_can_error_frame(kCanErrCrtl, kCanErrCrtlRxWarning));
      clock.advance_ns(kMs);
    }
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_GT(received, 300u);
}

TEST_F(CanVirtualBus, InjectedFramesReachEveryEndpoint) {
  auto a = bus.open_port();
  auto b = bus.open_port();
  ASSERT_EQ(bus.inject_frame(frame(0x7FF, 3)), CanIo::ok);
  EXPECT_EQ(drain_ids(*a), (std::vector<std::uint32_t>{0x7FF}));
  EXPECT_EQ(drain_ids(*b), (std::vector<std::uint32_t>{0x7FF}));
}

TEST_F(CanVirtualBus, PortOutlivingItsBusReportsError) {
  std::unique_ptr<VirtualCanPort> orphan;
  {
    VirtualCanBus temporary("tmp", {}, clock);
    orphan = temporary.open_port();
  }
  CanFrame f;
  EXPECT_EQ(orphan->send(frame(1)), CanIo::error);
  EXPECT_EQ(orphan->receive(f), CanIo::error);
  EXPECT_EQ(orphan->state(), CanBusState::bus_off);
}

TEST(CanVirtualBusRegistry, SameNameSameBus) {
  auto a = virtual_can_bus("registry-test");
  auto b = virtual_can_bus("registry-test");
  EXPECT_EQ(a.get(), b.get());
  EXPECT_NE(a.get(), virtual_can_bus("registry-other").get());
}

TEST(CanVirtualBusOptions, BadOptionsAreRejected) {
  EXPECT_THROW(VirtualCanBus("x", {.bitrate_bps = 0}), std::invalid_argument);
  EXPECT_THROW(VirtualCanBus("x", {.budget_period_ns = -1}), std::invalid_argument);
  EXPECT_THROW(VirtualCanBus("x", {.rx_queue_frames = 0}), std::invalid_argument);
  VirtualCanBus full("full");
  std::vector<std::unique_ptr<VirtualCanPort>> ports;
  for (std::size_t i = 0; i < VirtualCanBus::kMaxEndpoints; ++i) ports.push_back(full.open_port());
  EXPECT_THROW((void)full.open_port(), std::length_error);
}

}  // namespace
}  // namespace teleassist::drivers
