// Mailboxes: latest-value semantics, torn-read freedom under a hammering writer, no allocation.
#include "teleassist/ipc/mailbox.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include "alloc_counter.hpp"
#include "teleassist/ipc/messages.hpp"

namespace teleassist::ipc {
namespace {

// Every field equals the generation: a torn copy mixes generations.
struct Generation {
  std::array<std::uint64_t, 40> words{};  // 320 bytes: a copy takes long enough to be torn
  explicit Generation(std::uint64_t g = 0) noexcept { words.fill(g); }
  [[nodiscard]] bool consistent() const noexcept {
    for (auto w : words) {
      if (w != words[0]) return false;
    }
    return true;
  }
};

TEST(IpcSeqlockMailbox, EmptyThenFreshThenSame) {
  SeqlockMailbox<OperatorInput> box;
  std::uint64_t seen = 0;
  OperatorInput out;
  out.sequence = 77;
  EXPECT_EQ(box.read(out, seen), MailboxRead::empty);
  EXPECT_EQ(out.sequence, 77U);  // untouched
  OperatorInput in;
  in.sequence = 1;
  in.estop_pressed = 1;
  in.recovery_requests = 3;
  box.write(in);
  EXPECT_EQ(box.read(out, seen), MailboxRead::fresh);
  EXPECT_EQ(out.sequence, 1U);
  EXPECT_EQ(out.estop_pressed, 1);
  EXPECT_EQ(out.recovery_requests, 3U);
  EXPECT_EQ(box.read(out, seen), MailboxRead::same);
  in.sequence = 2;
  box.write(in);
  box.write(in);
  EXPECT_EQ(box.read(out, seen), MailboxRead::fresh);
  EXPECT_EQ(box.writes(), 3U);
}

TEST(IpcSeqlockMailbox, IndependentReadersTrackTheirOwnVersion) {
  SeqlockMailbox<ThresholdUpdate> box;
  ThresholdUpdate in;
  in.sequence = 5;
  in.thresholds[3][14] = 2.5;
  box.write(in);
  ThresholdUpdate a, b;
  std::uint64_t seen_a = 0, seen_b = 0;
  EXPECT_EQ(box.read(a, seen_a), MailboxRead::fresh);
  EXPECT_EQ(box.read(a, seen_a), MailboxRead::same);
  EXPECT_EQ(box.read(b, seen_b), MailboxRead::fresh);
  EXPECT_EQ(b.thresholds[3][14], 2.5);
}

TEST(IpcSeqlockMailbox, ConcurrentWriterNeverYieldsATornCopy) {
  SeqlockMailbox<Generation, 2> box;
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (std::uint64_t g = 1; !stop.load(std::memory_order_relaxed); ++g) box.write(Generation(g));
  });
  std::uint64_t seen = 0, fresh = 0, busy = 0, torn = 0, backwards = 0;
  Generation kept;  // what the RT side would use: the previous value when busy
  for (int i = 0; i < 300000 || fresh < 100; ++i) {
    Generation out(~0ULL);
    const auto r = box.read(out, seen);
    if (r == MailboxRead::busy) {
      ++busy;
      torn += out.words[0] == ~0ULL && out.consistent() ? 0U : 1U;  // untouched when busy
      continue;
    }
    if (r == MailboxRead::empty) continue;
    torn += out.consistent() ? 0U : 1U;
    backwards += out.words[0] < kept.words[0] ? 1U : 0U;
    if (r == MailboxRead::fresh) ++fresh;
    kept = out;
  }
  stop = true;
  writer.join();
  EXPECT_EQ(torn, 0U);
  EXPECT_EQ(backwards, 0U);
  EXPECT_GT(fresh, 0U);
  RecordProperty("busy_reads", static_cast<int>(busy));
}

TEST(IpcTripleBuffer, EmptyThenFreshThenSame) {
  TripleBuffer<TaskLabel> box;
  TaskLabel out;
  EXPECT_EQ(box.read(out), MailboxRead::empty);
  TaskLabel in;
  in.sequence = 9;
  box.write(in);
  EXPECT_EQ(box.read(out), MailboxRead::fresh);
  EXPECT_EQ(out.sequence, 9U);
  EXPECT_EQ(box.read(out), MailboxRead::same);
  EXPECT_EQ(out.sequence, 9U);
  for (std::uint64_t s = 10; s < 20; ++s) {
    in.sequence = s;
    box.write(in);  // the writer never waits, however often it writes
  }
  EXPECT_EQ(box.read(out), MailboxRead::fresh);
  EXPECT_EQ(out.sequence, 19U);  // only the newest survives
}

TEST(IpcTripleBuffer, ConcurrentWriterNeverYieldsATornOrOlderCopy) {
  TripleBuffer<Generation> box;
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (std::uint64_t g = 1; !stop.load(std::memory_order_relaxed); ++g) box.write(Generation(g));
  });
  std::uint64_t torn = 0, backwards = 0, fresh = 0, last = 0;
  for (int i = 0; i < 300000 || fresh < 100; ++i) {
    Generation out;
    const auto r = box.read(out);
    if (r == MailboxRead::empty) continue;
    torn += out.consistent() ? 0U : 1U;
    backwards += out.words[0] < last ? 1U : 0U;
    last = out.words[0];
    if (r == MailboxRead::fresh) ++fresh;
  }
  stop = true;
  writer.join();
  EXPECT_EQ(torn, 0U);
  EXPECT_EQ(backwards, 0U);
  EXPECT_GT(fresh, 0U);
}

TEST(IpcMailboxes, ReadsAndWritesAllocateNothing) {
  SeqlockMailbox<ThresholdUpdate> seqlock;
  TripleBuffer<TaskLabel> triple;
  ThresholdUpdate t;
  TaskLabel l;
  std::uint64_t seen = 0;
  teleassist::test::AllocationCounter counter;
  for (int i = 0; i < 100; ++i) {
    seqlock.write(t);
    (void)seqlock.read(t, seen);
    triple.write(l);
    (void)triple.read(l);
  }
  EXPECT_EQ(counter.count(), 0U);
}

TEST(IpcRtInbox, CarriesEachValueToTheLoop) {
  RtInbox inbox;
  TaskLabel l;
  l.sequence = 4;
  inbox.label.write(l);
  OperatorInput in;
  in.recovery_requests = 1;
  inbox.operator_input.write(in);
  TaskLabel l_out;
  OperatorInput in_out;
  ThresholdUpdate t_out;
  std::uint64_t seen_in = 0, seen_t = 0;
  teleassist::test::AllocationCounter counter;
  EXPECT_EQ(inbox.label.read(l_out), MailboxRead::fresh);
  EXPECT_EQ(inbox.operator_input.read(in_out, seen_in), MailboxRead::fresh);
  EXPECT_EQ(inbox.thresholds.read(t_out, seen_t), MailboxRead::empty);
  EXPECT_EQ(counter.count(), 0U);
  EXPECT_EQ(l_out.sequence, 4U);
  EXPECT_EQ(in_out.recovery_requests, 1U);
}

}  // namespace
}  // namespace teleassist::ipc
