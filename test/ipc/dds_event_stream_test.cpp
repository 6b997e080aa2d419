// The event stream over DDS (remote classifier, docs/ipc.md): the RT side's EventForwarder
// (in-process rings, a non-RT forwarding thread) and the classifier side's
// RemoteEventStreamReader, in one process on the loopback profile: order, epoch, drop counting
// when the rings are full, allocation-free RT operations, what stop() publishes, sample gaps.
#include "teleassist/ipc/dds_event_stream.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"

// (Under TSan, dds_test.cpp's suppressions for the uninstrumented libddsc cover this file too.)

namespace teleassist::ipc::dds {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// A domain id per test process, so parallel test runs on this host do not meet.
std::uint32_t test_domain() {
  return 1 + static_cast<std::uint32_t>(getpid()) % 200;
}

FeatureEventRecord event(std::uint64_t sequence) {
  FeatureEventRecord e;
  e.sequence = sequence;
  e.timestamp_ns = 1'000'000 * static_cast<std::int64_t>(sequence);
  e.symbol = static_cast<std::uint32_t>(sequence % 256);
  e.active_assistance = static_cast<std::uint8_t>(sequence % kAssistanceCount);
  e.signal_count = 4;
  e.signal_values = {static_cast<double>(sequence), 0.5, -1.0, 2.0};
  return e;
}

SignalSampleRecord sample(std::uint64_t sequence) {
  SignalSampleRecord s;
  s.sequence = sequence;
  s.timestamp_ns = 1'000'000 * static_cast<std::int64_t>(sequence);
  s.signal_values = {static_cast<double>(sequence), 1.0, 2.0, 3.0};
  s.signal_count = 4;
  s.current_label = static_cast<std::uint8_t>(TaskId::positioning);
  return s;
}

template <class Pred>
bool eventually(Pred pred, Clock::duration timeout = 20s) {
  const auto deadline = Clock::now() + timeout;
  while (!pred()) {
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

class IpcDdsEventStream : public ::testing::Test {
 protected:
  Domain domain_{test_domain(), default_profile()};
  Participant rt_{domain_};
  Participant classifier_{domain_};
};

TEST_F(IpcDdsEventStream, EventsArriveInOrderWithTheRunsEpochAndSamplesWithoutDisorder) {
  constexpr std::uint64_t kSamples = 3000;  // 3 s of 1 kHz samples, pushed at about 1 kHz
  constexpr std::uint64_t kSamplesPerEvent = 5;
  EventForwarder forwarder(rt_, {});
  RemoteEventStreamReader reader(classifier_);
  ASSERT_TRUE(eventually([&] { return forwarder.matched_readers() == 1; }));
  ASSERT_TRUE(eventually([&] { return reader.matched_writers() == 1; }));
  EXPECT_NE(forwarder.epoch(), 0U);
  forwarder.start();

  // The "RT thread": the only producer, pushing at the pace of a cycle.
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kSamples; ++i) {
      EXPECT_TRUE(forwarder.push_sample(sample(i)));
      if (i % kSamplesPerEvent == 0) {
        EXPECT_TRUE(forwarder.push_event(event(i / kSamplesPerEvent)));
      }
      if (i % 10 == 9) std::this_thread::sleep_for(10ms);
    }
  });

  constexpr std::uint64_t kEvents = kSamples / kSamplesPerEvent;
  std::uint64_t next_event = 0;
  std::uint64_t samples = 0;
  std::uint64_t last_sample = 0;
  bool sample_order = true;
  const auto deadline = Clock::now() + 60s;
  while (next_event < kEvents && Clock::now() < deadline) {
    reader.wait(50ms);
    FeatureEventRecord e;
    while (reader.pop_event(e)) {
      ASSERT_EQ(e.sequence, next_event) << "reliable events arrive in order, none lost";
      EXPECT_EQ(e.symbol, event(next_event).symbol);
      EXPECT_EQ(e.signal_values, event(next_event).signal_values);
      EXPECT_EQ(reader.epoch(), forwarder.epoch());
      ++next_event;
    }
    SignalSampleRecord s;
    while (reader.pop_sample(s)) {
      if (samples > 0 && s.sequence <= last_sample) sample_order = false;
      last_sample = s.sequence;
      ++samples;
    }
  }
  producer.join();
  EXPECT_EQ(next_event, kEvents);
  EXPECT_EQ(reader.epochs_seen(), 1U);
  // Samples are best effort: any that arrive are in order, and the reader's gap count accounts
  // for every one that did not (up to the last one received). Drain until the stream is quiet.
  ASSERT_TRUE(
      eventually([&] { return forwarder.counters().samples_published.load() == kSamples; }));
  while (reader.wait(300ms)) {
    SignalSampleRecord s;
    while (reader.pop_sample(s)) {
      if (samples > 0 && s.sequence <= last_sample) sample_order = false;
      last_sample = s.sequence;
      ++samples;
    }
  }
  EXPECT_TRUE(sample_order);
  EXPECT_GT(samples, 0U);
  EXPECT_EQ(samples + reader.samples_missed(), last_sample + 1);
  std::printf("samples received %llu of %llu (best effort), missed %llu\n",
              static_cast<unsigned long long>(samples), static_cast<unsigned long long>(kSamples),
              static_cast<unsigned long long>(reader.samples_missed()));

  forwarder.stop();
  EXPECT_EQ(forwarder.counters().events_published.load(), kEvents);
  EXPECT_EQ(forwarder.counters().samples_published.load(), kSamples);
  EXPECT_EQ(forwarder.counters().publish_errors.load(), 0U);
  EXPECT_EQ(forwarder.events_dropped(), 0U);
  EXPECT_EQ(forwarder.samples_dropped(), 0U);
}

TEST_F(IpcDdsEventStream, AFullRingDropsAndCountsAndTheRestIsForwardedInOrder) {
  config::EventStreamParameters p;
  p.event_capacity = 8;
  p.sample_capacity = 16;
  EventForwarder forwarder(rt_, event_forwarder_options(p));
  EXPECT_EQ(forwarder.event_capacity(), 8U);
  EXPECT_EQ(forwarder.sample_capacity(), 16U);
  RemoteEventStreamReader reader(classifier_);
  ASSERT_TRUE(eventually([&] { return forwarder.matched_readers() == 1; }));

  // No forwarding thread yet: nothing drains, the rings fill up and the producer never waits.
  for (std::uint64_t i = 0; i < 20; ++i) {
    EXPECT_EQ(forwarder.push_event(event(i)), i < 8) << i;
  }
  for (std::uint64_t i = 0; i < 30; ++i) {
    EXPECT_EQ(forwarder.push_sample(sample(i)), i < 16) << i;
  }
  EXPECT_EQ(forwarder.events_dropped(), 12U);
  EXPECT_EQ(forwarder.samples_dropped(), 14U);
  EXPECT_EQ(forwarder.counters().events_published.load(), 0U);

  EXPECT_EQ(forwarder.forward_pending(), 8U + 16U);
  EXPECT_EQ(forwarder.forward_pending(), 0U);
  EXPECT_EQ(forwarder.counters().events_published.load(), 8U);
  EXPECT_EQ(forwarder.counters().samples_published.load(), 16U);
  // Room again after draining.
  EXPECT_TRUE(forwarder.push_event(event(20)));
  EXPECT_EQ(forwarder.events_dropped(), 12U);
  EXPECT_EQ(forwarder.forward_pending(), 1U);

  // The classifier sees the first 8, then the gap (a sequence jump: events_missed there).
  std::vector<std::uint64_t> got;
  ASSERT_TRUE(eventually([&] {
    reader.wait(10ms);
    FeatureEventRecord e;
    while (reader.pop_event(e)) got.push_back(e.sequence);
    return got.size() >= 9;
  }));
  EXPECT_EQ(got, (std::vector<std::uint64_t>{0, 1, 2, 3, 4, 5, 6, 7, 20}));
}

TEST_F(IpcDdsEventStream, PushingAllocatesNothingEvenWhenTheRingIsFull) {
  EventForwarderOptions o;
  o.event_capacity = 4;
  o.sample_capacity = 4;
  EventForwarder forwarder(rt_, o);
  const FeatureEventRecord e = event(1);
  const SignalSampleRecord s = sample(1);
  std::size_t allocations = 0;
  {
    teleassist::test::AllocationCounter counter;
    for (int i = 0; i < 10; ++i) {  // 4 fit, 6 are dropped
      (void)forwarder.push_event(e);
      (void)forwarder.push_sample(s);
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_EQ(forwarder.events_dropped(), 6U);
  EXPECT_EQ(forwarder.samples_dropped(), 6U);
}

TEST_F(IpcDdsEventStream, StopPublishesWhatTheRingsStillHold) {
  EventForwarderOptions o;
  o.poll_period = 50ms;  // the thread is most likely asleep when stop() comes
  EventForwarder forwarder(rt_, o);
  forwarder.start();
  for (std::uint64_t i = 0; i < 100; ++i) {
    ASSERT_TRUE(forwarder.push_event(event(i)));
    ASSERT_TRUE(forwarder.push_sample(sample(i)));
  }
  forwarder.stop();
  EXPECT_EQ(forwarder.counters().events_published.load(), 100U);
  EXPECT_EQ(forwarder.counters().samples_published.load(), 100U);
  forwarder.stop();  // idempotent
}

TEST_F(IpcDdsEventStream, ARestartedRtProcessIsANewEpoch) {
  EXPECT_NE(make_writer_epoch(), 0U);
  EXPECT_NE(make_writer_epoch(), make_writer_epoch());
  RemoteEventStreamReader reader(classifier_);
  EXPECT_EQ(reader.epoch(), 0U);
  std::vector<std::uint64_t> epochs;
  for (int run = 0; run < 2; ++run) {
    EventForwarder forwarder(rt_, {});
    epochs.push_back(forwarder.epoch());
    ASSERT_TRUE(eventually([&] { return forwarder.matched_readers() == 1; }));
    forwarder.start();
    for (std::uint64_t i = 0; i < 3; ++i) ASSERT_TRUE(forwarder.push_event(event(i)));
    std::uint64_t n = 0;
    ASSERT_TRUE(eventually([&] {
      reader.wait(10ms);
      FeatureEventRecord e;
      while (reader.pop_event(e)) {
        EXPECT_EQ(e.sequence, n++);  // every run's sequence starts at 0
        EXPECT_EQ(reader.epoch(), forwarder.epoch());
      }
      return n == 3;
    }));
  }
  EXPECT_NE(epochs[0], epochs[1]);
  EXPECT_EQ(reader.epochs_seen(), 2U);

  EventForwarderOptions fixed;
  fixed.epoch = 5;
  EventForwarder forwarder(rt_, fixed);
  EXPECT_EQ(forwarder.epoch(), 5U);
}

TEST_F(IpcDdsEventStream, SampleGapsWithinARunAreCountedAsMissed) {
  Writer<RemoteSignalSample> writer(rt_);
  RemoteEventStreamReader reader(classifier_);
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  // Best effort: send each sample until it arrives (a repeated sequence is no gap).
  auto deliver = [&](std::uint64_t epoch, std::uint64_t sequence) {
    RemoteSignalSample m;
    m.epoch = epoch;
    m.sample = sample(sequence);
    return eventually([&] {
      writer.write(m);
      reader.wait(10ms);
      SignalSampleRecord s;
      bool seen = false;
      while (reader.pop_sample(s)) seen = seen || s.sequence == sequence;
      return seen;
    });
  };
  ASSERT_TRUE(deliver(7, 0));
  ASSERT_TRUE(deliver(7, 1));
  ASSERT_TRUE(deliver(7, 4));  // 2 and 3 lost
  EXPECT_EQ(reader.samples_missed(), 2U);
  ASSERT_TRUE(deliver(8, 0));  // a new run starts at 0: no gap
  ASSERT_TRUE(deliver(8, 1));
  EXPECT_EQ(reader.samples_missed(), 2U);
}

}  // namespace
}  // namespace teleassist::ipc::dds
