// SpscRing semantics: order, capacity, drop-and-count, resync, two threads, no allocation.
#include <gtest/gtest.h>

#include <cstdint>
#include <thread>

#include "alloc_counter.hpp"
#include "teleassist/ipc/messages.hpp"
#include "teleassist/ipc/spsc_ring.hpp"

namespace teleassist::ipc {
namespace {

FeatureEventRecord event(std::uint64_t sequence) {
  FeatureEventRecord r;
  r.sequence = sequence;
  r.timestamp_ns = static_cast<std::int64_t>(sequence) * 1000;
  r.symbol = static_cast<std::uint32_t>(sequence & 0xFFFF);
  r.signal_values = {static_cast<double>(sequence), 1.0, 2.0, 3.0};
  return r;
}

TEST(IpcRing, CapacityIsRoundedUpToAPowerOfTwo) {
  EXPECT_EQ(SpscRing<int>(5).capacity(), 8U);
  EXPECT_EQ(SpscRing<int>(8).capacity(), 8U);
  EXPECT_EQ(SpscRing<int>(0).capacity(), 2U);
  EXPECT_TRUE(is_power_of_two(64));
  EXPECT_FALSE(is_power_of_two(0));
  EXPECT_FALSE(is_power_of_two(96));
}

TEST(IpcRing, PopsInOrderAndReportsEmpty) {
  SpscRing<FeatureEventRecord> ring(8);
  auto w = ring.writer();
  auto r = ring.reader();
  FeatureEventRecord out;
  EXPECT_FALSE(r.pop(out));
  for (std::uint64_t i = 0; i < 5; ++i) ASSERT_TRUE(w.push(event(i)));
  EXPECT_EQ(r.available(), 5U);
  for (std::uint64_t i = 0; i < 5; ++i) {
    ASSERT_TRUE(r.pop(out));
    EXPECT_EQ(out.sequence, i);
    EXPECT_EQ(out.signal_values[0], static_cast<double>(i));
  }
  EXPECT_FALSE(r.pop(out));
}

TEST(IpcRing, FullRingDropsNewRecordsAndCountsThem) {
  SpscRing<FeatureEventRecord> ring(4);
  auto w = ring.writer();
  auto r = ring.reader();
  for (std::uint64_t i = 0; i < 4; ++i) ASSERT_TRUE(w.push(event(i)));
  EXPECT_FALSE(w.push(event(4)));
  EXPECT_FALSE(w.push(event(5)));
  EXPECT_EQ(w.dropped(), 2U);
  EXPECT_EQ(r.dropped_by_writer(), 2U);
  FeatureEventRecord out;
  ASSERT_TRUE(r.pop(out));
  EXPECT_EQ(out.sequence, 0U);    // the oldest survives; drops are the newest
  ASSERT_TRUE(w.push(event(6)));  // one slot free again
  std::uint64_t expected[] = {1, 2, 3, 6};
  for (auto e : expected) {
    ASSERT_TRUE(r.pop(out));
    EXPECT_EQ(out.sequence, e);
  }
  EXPECT_FALSE(r.pop(out));
}

TEST(IpcRing, WrapsAroundManyTimes) {
  SpscRing<std::uint64_t> ring(4);
  auto w = ring.writer();
  auto r = ring.reader();
  std::uint64_t out = 0;
  for (std::uint64_t i = 0; i < 1000; ++i) {
    ASSERT_TRUE(w.push(i));
    ASSERT_TRUE(r.pop(out));
    ASSERT_EQ(out, i);
  }
  EXPECT_EQ(w.written(), 1000U);
}

TEST(IpcRing, ResyncSkipsToTheWritePositionAndCountsTheSkipped) {
  SpscRing<std::uint64_t> ring(16);
  auto w = ring.writer();
  auto r = ring.reader();
  for (std::uint64_t i = 0; i < 10; ++i) ASSERT_TRUE(w.push(i));
  EXPECT_EQ(r.resync(), 10U);
  std::uint64_t out = 0;
  EXPECT_FALSE(r.pop(out));
  ASSERT_TRUE(w.push(42));
  ASSERT_TRUE(r.pop(out));
  EXPECT_EQ(out, 42U);
  EXPECT_EQ(r.resync(), 0U);
}

TEST(IpcRing, PushAndPopAllocateNothing) {
  SpscRing<FeatureEventRecord> ring(4);
  auto w = ring.writer();
  auto r = ring.reader();
  FeatureEventRecord out;
  teleassist::test::AllocationCounter counter;
  for (std::uint64_t i = 0; i < 100; ++i) {
    w.push(event(i));
    w.push(event(i));  // fills, then drops
    r.pop(out);
  }
  r.resync();
  EXPECT_EQ(counter.count(), 0U);
}

// Two threads, far more records than the capacity: the reader sees every record in order when
// the writer retries (no loss below capacity); with a non-retrying writer, every record is either
// delivered in order or counted as dropped.
TEST(IpcRing, TwoThreadsDeliverMillionsInOrderWithoutLoss) {
  constexpr std::uint64_t kRecords = 2'000'000;
  SpscRing<FeatureEventRecord> ring(1024);
  auto w = ring.writer();
  auto r = ring.reader();
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kRecords; ++i) {
      while (!w.push(event(i))) std::this_thread::yield();
    }
  });
  std::uint64_t next = 0;
  bool consistent = true;
  FeatureEventRecord out;
  while (next < kRecords) {
    if (!r.pop(out)) continue;
    consistent = consistent && out.sequence == next &&
                 out.signal_values[0] == static_cast<double>(next) &&
                 out.timestamp_ns == static_cast<std::int64_t>(next) * 1000;
    ++next;
  }
  producer.join();
  EXPECT_TRUE(consistent);
  EXPECT_FALSE(r.pop(out));
  EXPECT_EQ(w.written(), kRecords);
}

TEST(IpcRing, TwoThreadsNeverWaitingWriterDropsAndCounts) {
  constexpr std::uint64_t kRecords = 1'000'000;
  SpscRing<std::uint64_t> ring(64);
  auto w = ring.writer();
  auto r = ring.reader();
  std::atomic<bool> done{false};
  std::uint64_t accepted = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kRecords; ++i) accepted += w.push(i) ? 1U : 0U;
    done.store(true, std::memory_order_release);
  });
  std::uint64_t received = 0;
  std::uint64_t last = 0;
  bool increasing = true;
  std::uint64_t out = 0;
  for (;;) {
    const bool finished = done.load(std::memory_order_acquire);
    while (r.pop(out)) {
      increasing = increasing && (received == 0 || out > last);
      last = out;
      ++received;
    }
    if (finished) break;
  }
  producer.join();
  EXPECT_TRUE(increasing);
  EXPECT_EQ(received, accepted);
  EXPECT_EQ(received + w.dropped(), kRecords);
}

}  // namespace
}  // namespace teleassist::ipc
