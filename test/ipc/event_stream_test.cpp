// The shared-memory event stream: header validation, both start orders, reader and writer
// restarts, liveness (locks, not PIDs), two processes, and broken or hostile peers: a truncated
// segment (SIGBUS guard), a garbled header and control block, two writers starting at once.
#include "teleassist/ipc/event_stream.hpp"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <future>
#include <optional>
#include <thread>

#include "alloc_counter.hpp"
#include "ipc_test_support.hpp"

namespace teleassist::ipc {
namespace {

using test::ShmName;
using ::testing::HasSubstr;

FeatureEventRecord event(std::uint64_t sequence) {
  FeatureEventRecord r;
  r.sequence = sequence;
  r.timestamp_ns = static_cast<std::int64_t>(sequence);
  r.symbol = static_cast<std::uint32_t>(sequence % 256);
  r.signal_count = 4;
  r.signal_values = {static_cast<double>(sequence), 0.5, 0.25, 0.125};
  return r;
}

SignalSampleRecord sample(std::uint64_t sequence) {
  SignalSampleRecord r;
  r.sequence = sequence;
  r.signal_count = 2;
  r.signal_values = {static_cast<double>(sequence), -1.0, 0.0, 0.0};
  return r;
}

// Maps the named segment raw, to corrupt header fields like an old or foreign build would.
class RawSegment {
 public:
  explicit RawSegment(const std::string& name) {
    fd_ = shm_open(name.c_str(), O_RDWR, 0);
    struct stat st {};
    fstat(fd_, &st);
    bytes_ = static_cast<std::size_t>(st.st_size);
    base_ = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, 0);
  }
  ~RawSegment() {
    munmap(base_, bytes_);
    close(fd_);
  }
  RawSegment(const RawSegment&) = delete;
  RawSegment& operator=(const RawSegment&) = delete;
  RawSegment(RawSegment&&) = delete;
  RawSegment& operator=(RawSegment&&) = delete;
  SegmentHeader& header() { return *static_cast<SegmentHeader*>(base_); }
  RingControl& control_at(std::uint64_t offset) {
    return *reinterpret_cast<RingControl*>(static_cast<char*>(base_) + offset);
  }

 private:
  int fd_ = -1;
  void* base_ = nullptr;
  std::size_t bytes_ = 0;
};

TEST(IpcEventStream, WriterToReaderBothRings) {
  ShmName name;
  auto writer = EventStreamWriter::create(test::options_for(name));
  auto reader = EventStreamReader::try_open(test::options_for(name));
  ASSERT_TRUE(reader);
  for (std::uint64_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(writer.push_event(event(i)));
    ASSERT_TRUE(writer.push_sample(sample(i)));
  }
  FeatureEventRecord e;
  SignalSampleRecord s;
  for (std::uint64_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(reader->pop_event(e));
    EXPECT_EQ(e.sequence, i);
    EXPECT_EQ(e.signal_values[3], 0.125);
    ASSERT_TRUE(reader->pop_sample(s));
    EXPECT_EQ(s.sequence, i);
    EXPECT_EQ(s.signal_values[1], -1.0);
  }
  EXPECT_FALSE(reader->pop_event(e));
  EXPECT_FALSE(reader->pop_sample(s));
  EXPECT_EQ(reader->epoch(), writer.epoch());
  EXPECT_EQ(reader->events_missed(), 0U);
}

TEST(IpcEventStream, SegmentIsOwnerOnlyByDefault) {
  ShmName name;
  auto writer = EventStreamWriter::create(test::options_for(name));
  const int fd = shm_open(name.str().c_str(), O_RDONLY, 0);
  ASSERT_GE(fd, 0);
  struct stat st {};
  ASSERT_EQ(fstat(fd, &st), 0);
  close(fd);
  EXPECT_EQ(st.st_mode & 0777, 0600U);
}

TEST(IpcEventStream, GroupAccessGivesTheSegmentToTheGroup) {
  ShmName name;
  auto options = test::options_for(name);
  options.access = SegmentAccess::group;
  options.group = "root";  // gid 0 exists everywhere; a non-root owner must be a member
  if (getuid() != 0) GTEST_SKIP() << "needs a group the test user belongs to";
  auto writer = EventStreamWriter::create(options);
  const int fd = shm_open(name.str().c_str(), O_RDONLY, 0);
  struct stat st {};
  ASSERT_EQ(fstat(fd, &st), 0);
  close(fd);
  EXPECT_EQ(st.st_mode & 0777, 0660U);
  EXPECT_EQ(st.st_gid, 0U);
}

TEST(IpcEventStream, UnknownGroupIsAnError) {
  ShmName name;
  auto options = test::options_for(name);
  options.access = SegmentAccess::group;
  options.group = "no-such-group-teleassist";
  EXPECT_THAT([&] { (void)EventStreamWriter::create(options); },
              ::testing::ThrowsMessage<IpcError>(
                  HasSubstr("group \"no-such-group-teleassist\" does not exist")));
  options.group.clear();
  EXPECT_THAT([&] { (void)EventStreamWriter::create(options); },
              ::testing::ThrowsMessage<IpcError>(HasSubstr("access 'group' needs a group name")));
}

TEST(IpcEventStream, BadNamesAndCapacitiesAreRefused) {
  EventStreamOptions o;
  o.name = "no-slash";
  EXPECT_THAT([&] { (void)EventStreamWriter::create(o); },
              ::testing::ThrowsMessage<IpcError>(HasSubstr("expected one leading '/'")));
  o.name = "/ok";
  o.geometry.event_capacity = 100;
  EXPECT_THAT([&] { (void)EventStreamReader::try_open(o); },
              ::testing::ThrowsMessage<IpcError>(HasSubstr("powers of two (event 100")));
}

TEST(IpcEventStream, ReaderBeforeWriterWaitsForTheSegment) {
  ShmName name;
  const auto options = test::options_for(name);
  EXPECT_FALSE(EventStreamReader::try_open(options));  // absent: not an error
  auto pending = std::async(std::launch::async, [&] {
    return EventStreamReader::wait_for(options, std::chrono::seconds(20),
                                       std::chrono::milliseconds(1));
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  auto writer = EventStreamWriter::create(options);
  auto reader = pending.get();
  ASSERT_TRUE(reader);
  ASSERT_TRUE(writer.push_event(event(7)));
  FeatureEventRecord e;
  ASSERT_TRUE(reader->pop_event(e));
  EXPECT_EQ(e.sequence, 7U);
}

TEST(IpcEventStream, WaitForGivesUpAfterTheTimeout) {
  ShmName name;
  EXPECT_FALSE(EventStreamReader::wait_for(test::options_for(name), std::chrono::milliseconds(20),
                                           std::chrono::milliseconds(5)));
}

TEST(IpcEventStream, ReaderAfterWriterStartsAtTheWritePositionAndCountsTheRest) {
  ShmName name;
  auto writer = EventStreamWriter::create(test::options_for(name));
  for (std::uint64_t i = 0; i < 5; ++i) ASSERT_TRUE(writer.push_event(event(i)));
  auto reader = EventStreamReader::try_open(test::options_for(name));
  ASSERT_TRUE(reader);
  EXPECT_EQ(reader->events_missed(), 5U);
  FeatureEventRecord e;
  EXPECT_FALSE(reader->pop_event(e));
  ASSERT_TRUE(writer.push_event(event(5)));
  ASSERT_TRUE(reader->pop_event(e));
  EXPECT_EQ(e.sequence, 5U);
}

TEST(IpcEventStream, RestartedReaderResynchronisesAndCountsWhatItMissed) {
  ShmName name;
  auto writer = EventStreamWriter::create(test::options_for(name, 8));
  {
    auto reader = EventStreamReader::try_open(test::options_for(name, 8));
    ASSERT_TRUE(reader);
    ASSERT_TRUE(writer.push_event(event(0)));
  }  // reader gone with one record unread
  // While no reader runs, the ring fills and the writer drops (never waits).
  for (std::uint64_t i = 1; i < 20; ++i) writer.push_event(event(i));
  EXPECT_EQ(writer.events_dropped(), 12U);  // 8 slots, 20 pushed
  auto reader = EventStreamReader::try_open(test::options_for(name, 8));
  ASSERT_TRUE(reader);
  EXPECT_EQ(reader->events_missed(), 8U);
  EXPECT_EQ(reader->events_dropped_by_writer(), 12U);
  ASSERT_TRUE(writer.push_event(event(20)));
  FeatureEventRecord e;
  ASSERT_TRUE(reader->pop_event(e));
  EXPECT_EQ(e.sequence, 20U);
}

TEST(IpcEventStream, CrashedReaderIsReplacedButALiveOneIsNot) {
  ShmName name;
  const auto options = test::options_for(name);
  auto writer = EventStreamWriter::create(options);
  // A reader that dies without detaching (its PID stays in the header).
  const pid_t child = test::fork_child([&] {
    auto reader = EventStreamReader::try_open(options);
    if (!reader) return 1;
    _exit(0);  // no destructor: a crash
    return 0;
  });
  ASSERT_EQ(test::wait_child(child), 0);
  auto reader = EventStreamReader::try_open(options);
  ASSERT_TRUE(reader);
  // A second live reader is refused (the rings are single-consumer).
  const pid_t second = test::fork_child([&] {
    try {
      (void)EventStreamReader::try_open(options);
    } catch (const IpcError& e) {
      return std::string(e.what()).find("already has a live reader") != std::string::npos ? 0 : 2;
    }
    return 1;
  });
  EXPECT_EQ(test::wait_child(second), 0);
}

TEST(IpcEventStream, RestartedWriterBumpsTheEpochAndReadersResync) {
  ShmName name;
  const auto options = test::options_for(name);
  std::optional<EventStreamWriter> writer(EventStreamWriter::create(options));
  const std::uint64_t first_epoch = writer->epoch();
  auto reader = EventStreamReader::try_open(options);
  ASSERT_TRUE(reader);
  for (std::uint64_t i = 0; i < 3; ++i) ASSERT_TRUE(writer->push_event(event(i)));
  writer.reset();  // the RT process stops with 3 records unread
  writer.emplace(EventStreamWriter::create(options));
  EXPECT_EQ(writer->epoch(), first_epoch + 1);
  ASSERT_TRUE(writer->push_event(event(100)));  // sequence restarts in a real run; any value
  // The reader sees the new epoch at its next pop: the old epoch's 3 records and the one pushed
  // before it looked are skipped and counted; records after that arrive.
  FeatureEventRecord e;
  EXPECT_FALSE(reader->pop_event(e));
  EXPECT_EQ(reader->epoch(), writer->epoch());
  EXPECT_EQ(reader->resyncs(), 1U);
  EXPECT_EQ(reader->events_missed(), 4U);
  ASSERT_TRUE(writer->push_event(event(101)));
  ASSERT_TRUE(reader->pop_event(e));
  EXPECT_EQ(e.sequence, 101U);
}

TEST(IpcEventStream, ALiveWriterIsNotTakenOver) {
  ShmName name;
  const auto options = test::options_for(name);
  auto writer = EventStreamWriter::create(options);
  const pid_t child = test::fork_child([&] {
    try {
      (void)EventStreamWriter::create(options);
    } catch (const IpcError& e) {
      return std::string(e.what()).find("already has a live writer (pid " +
                                        std::to_string(getppid())) != std::string::npos
                 ? 0
                 : 2;
    }
    return 1;
  });
  EXPECT_EQ(test::wait_child(child), 0);
}

TEST(IpcEventStream, ReaderTellsAbsentAliveStaleAndDeadWriters) {
  ShmName name;
  const auto options = test::options_for(name);
  constexpr std::int64_t kStale = 1'000'000'000;
  std::optional<EventStreamWriter> writer(EventStreamWriter::create(options));
  auto reader = EventStreamReader::try_open(options);
  ASSERT_TRUE(reader);
  const std::int64_t now = monotonic_now_ns();
  writer->heartbeat(now);
  EXPECT_EQ(reader->writer_state(now, kStale), WriterState::alive);
  EXPECT_EQ(reader->writer_state(now + 2 * kStale, kStale), WriterState::stale);
  writer.reset();  // clean detach
  EXPECT_EQ(reader->writer_state(now, kStale), WriterState::absent);

  // A writer process that crashes (no destructor): its PID is gone.
  const pid_t child = test::fork_child([&] {
    auto w = EventStreamWriter::create(options);
    w.heartbeat(monotonic_now_ns());
    _exit(0);
    return 0;
  });
  ASSERT_EQ(test::wait_child(child), 0);
  EXPECT_EQ(reader->writer_state(monotonic_now_ns(), kStale), WriterState::dead);
  EXPECT_EQ(to_string(WriterState::dead), "dead");
  // A new writer takes over a dead writer's segment.
  auto next = EventStreamWriter::create(options);
  EXPECT_EQ(reader->writer_state(monotonic_now_ns(), kStale), WriterState::alive);
}

TEST(IpcEventStream, IncompatibleSegmentIsReplacedAndOldReadersNotice) {
  ShmName name;
  auto small = test::options_for(name, 16);
  std::optional<EventStreamWriter> writer(EventStreamWriter::create(small));
  auto reader = EventStreamReader::try_open(small);
  ASSERT_TRUE(reader);
  EXPECT_FALSE(reader->segment_replaced());
  writer.reset();
  auto large = test::options_for(name, 32);
  writer.emplace(EventStreamWriter::create(large));  // new capacity: a new segment
  EXPECT_TRUE(reader->segment_replaced());
  EXPECT_THAT(
      [&] { (void)EventStreamReader::try_open(small); },
      ::testing::ThrowsMessage<IpcError>(HasSubstr("event capacity (records) is 32, expected 16")));
  EXPECT_TRUE(EventStreamReader::try_open(large));
}

// Each header field a foreign or older build could get wrong, refused with both values.
TEST(IpcEventStream, BadHeaderFieldsAreRefusedNamingFieldAndValues) {
  struct Case {
    const char* message;
    void (*corrupt)(SegmentHeader&);
  };
  const Case cases[] = {
      {"magic is 1, expected 3553995772571042132", [](SegmentHeader& h) { h.magic.store(1); }},
      {"ABI version is 99, expected 2", [](SegmentHeader& h) { h.abi_version = 99; }},
      {"header size (bytes) is 8, expected", [](SegmentHeader& h) { h.header_bytes = 8; }},
      {"event record size (bytes) is 48, expected 56",
       [](SegmentHeader& h) { h.event_record_bytes = 48; }},
      {"sample record size (bytes) is 64, expected 56",
       [](SegmentHeader& h) { h.sample_record_bytes = 64; }},
      {"sample capacity (records) is 256, expected 128",
       [](SegmentHeader& h) { h.sample_capacity = 256; }},
      {"event ring offset is 0, expected", [](SegmentHeader& h) { h.event_ring_offset = 0; }},
      {"sample ring offset is 1, expected", [](SegmentHeader& h) { h.sample_ring_offset = 1; }},
      {"segment size (bytes) is 2, expected", [](SegmentHeader& h) { h.segment_bytes = 2; }},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.message);
    ShmName name;
    const auto options = test::options_for(name);
    { auto writer = EventStreamWriter::create(options); }
    {
      RawSegment raw(name.str());
      c.corrupt(raw.header());
    }
    EXPECT_THAT([&] { (void)EventStreamReader::try_open(options); },
                ::testing::ThrowsMessage<IpcError>(
                    HasSubstr("event stream segment " + name.str() + ": " + c.message)));
  }
}

TEST(IpcEventStream, TruncatedMappingIsRefused) {
  ShmName name;
  SegmentGeometry g;
  g.event_capacity = 64;
  g.sample_capacity = 128;
  auto writer = EventStreamWriter::create(test::options_for(name));
  RawSegment raw(name.str());
  EXPECT_THAT(check_segment_header(raw.header(), sizeof(SegmentHeader), g),
              HasSubstr("mapped size (bytes) is"));
  EXPECT_EQ(check_segment_header(raw.header(), g.segment_bytes(), g), "");
}

TEST(IpcEventStream, UninitialisedSegmentIsNotYetThere) {
  ShmName name;
  // A writer that died between shm_open and writing the magic: readers keep waiting...
  const int fd = shm_open(name.str().c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(ftruncate(fd, 4096), 0);
  close(fd);
  EXPECT_FALSE(EventStreamReader::try_open(test::options_for(name)));
  // ...and the next writer starts afresh.
  std::optional<EventStreamWriter> writer(EventStreamWriter::create(test::options_for(name)));
  EXPECT_TRUE(EventStreamReader::try_open(test::options_for(name)));
  // Epoch 0 = initialised but no writer attached yet: a reader attaching then would resync at
  // its first pop and skip the writer's first records, so it waits instead.
  writer.reset();
  RawSegment raw(name.str());
  raw.header().epoch.store(0);
  EXPECT_FALSE(EventStreamReader::try_open(test::options_for(name)));
}

TEST(IpcEventStream, RtOperationsAllocateNothing) {
  ShmName name;
  auto writer = EventStreamWriter::create(test::options_for(name, 8, 8));
  auto reader = EventStreamReader::try_open(test::options_for(name, 8, 8));
  ASSERT_TRUE(reader);
  FeatureEventRecord e;
  SignalSampleRecord s;
  teleassist::test::AllocationCounter counter;
  for (std::uint64_t i = 0; i < 100; ++i) {
    writer.push_event(event(i));
    writer.push_sample(sample(i));
    writer.heartbeat(static_cast<std::int64_t>(i));
    reader->pop_event(e);
    reader->pop_sample(s);
  }
  EXPECT_EQ(counter.count(), 0U);
}

// ---- Event wake-up (futex with a waiter flag, docs/ipc.md) -----------------------------------

// Waits until the reader has announced that it sleeps (the flag the writer checks).
void wait_until_reader_sleeps(const EventStreamWriter& writer) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!writer.reader_waiting() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

// The classifier slept a fixed 500 µs whenever the ring was empty, so an event waited up to
// that long before it was even read. A reader waiting for an event must wake on the push, not at
// the end of its timeout (30 s here: returning at all before it means the push woke it).
TEST(IpcEventStreamWakeUp, AReaderWaitingForAnEventWakesWhenOneIsPushed) {
  ShmName name;
  auto writer = EventStreamWriter::create(test::options_for(name));
  auto reader = EventStreamReader::try_open(test::options_for(name));
  ASSERT_TRUE(reader);
  const auto started = std::chrono::steady_clock::now();
  auto woke = std::async(std::launch::async, [&] {
    return reader->wait_for_event(std::chrono::seconds(30), std::chrono::nanoseconds(0));
  });
  wait_until_reader_sleeps(writer);
  ASSERT_TRUE(writer.reader_waiting());
  EXPECT_TRUE(writer.push_event(event(7)));
  ASSERT_EQ(woke.wait_for(std::chrono::seconds(20)), std::future_status::ready);
  EXPECT_TRUE(woke.get());
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(25));
  EXPECT_EQ(writer.reader_wakeups(), 1U);
  EXPECT_FALSE(writer.reader_waiting());
  FeatureEventRecord e;
  ASSERT_TRUE(reader->pop_event(e));
  EXPECT_EQ(e.sequence, 7U);
}

// The RT side pays a wake-up (one FUTEX_WAKE) only while the reader sleeps: a reader that is
// busy, or spinning, costs the writer one load of the waiter flag per event and nothing else.
TEST(IpcEventStreamWakeUp, TheWriterWakesOnlyASleepingReader) {
  ShmName name;
  auto writer = EventStreamWriter::create(test::options_for(name));
  auto reader = EventStreamReader::try_open(test::options_for(name));
  ASSERT_TRUE(reader);
  for (std::uint64_t i = 0; i < 10; ++i) ASSERT_TRUE(writer.push_event(event(i)));
  EXPECT_EQ(writer.reader_wakeups(), 0U);
  // Events already waiting: the reader does not sleep at all.
  EXPECT_TRUE(reader->wait_for_event(std::chrono::seconds(30), std::chrono::nanoseconds(0)));
  EXPECT_FALSE(writer.reader_waiting());
  // Samples never wake the reader (only events are latency-critical); the wait times out.
  FeatureEventRecord e;
  while (reader->pop_event(e)) {
  }
  ASSERT_TRUE(writer.push_sample(sample(1)));
  EXPECT_FALSE(reader->wait_for_event(std::chrono::milliseconds(2), std::chrono::nanoseconds(0)));
  EXPECT_EQ(writer.reader_wakeups(), 0U);
}

// A spinning reader (spin-then-sleep) sees an event pushed during its spin without sleeping.
TEST(IpcEventStreamWakeUp, ASpinningReaderSeesTheEventWithoutAWakeUp) {
  ShmName name;
  auto writer = EventStreamWriter::create(test::options_for(name));
  auto reader = EventStreamReader::try_open(test::options_for(name));
  ASSERT_TRUE(reader);
  auto woke = std::async(std::launch::async, [&] {
    return reader->wait_for_event(std::chrono::seconds(30), std::chrono::seconds(30));
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_TRUE(writer.push_event(event(1)));
  ASSERT_EQ(woke.wait_for(std::chrono::seconds(20)), std::future_status::ready);
  EXPECT_TRUE(woke.get());
  EXPECT_EQ(writer.reader_wakeups(), 0U);
}

// The wake-up is allocation-free on the RT side, also when it makes the FUTEX_WAKE call.
TEST(IpcEventStreamWakeUp, WakingTheReaderAllocatesNothing) {
  ShmName name;
  auto writer = EventStreamWriter::create(test::options_for(name));
  auto reader = EventStreamReader::try_open(test::options_for(name));
  ASSERT_TRUE(reader);
  std::uint64_t woken = 0;
  for (std::uint64_t i = 0; i < 5; ++i) {
    auto woke = std::async(std::launch::async, [&] {
      return reader->wait_for_event(std::chrono::seconds(30), std::chrono::nanoseconds(0));
    });
    wait_until_reader_sleeps(writer);
    {
      teleassist::test::AllocationCounter counter;
      EXPECT_TRUE(writer.push_event(event(i)));
      EXPECT_EQ(counter.count(), 0U);
    }
    woken += woke.get() ? 1U : 0U;
    FeatureEventRecord e;
    while (reader->pop_event(e)) {
    }
  }
  EXPECT_EQ(woken, 5U);
  EXPECT_EQ(writer.reader_wakeups(), 5U);
}

// A reader in another process sleeps on the shared futex and the writer's push wakes it.
TEST(IpcEventStreamWakeUp, AReaderInAnotherProcessIsWoken) {
  ShmName name;
  const auto options = test::options_for(name);
  auto writer = EventStreamWriter::create(options);
  const pid_t child = test::fork_child([&] {
    auto r = EventStreamReader::try_open(options);
    if (!r) return 3;
    FeatureEventRecord e;
    for (std::uint64_t i = 0; i < 20; ++i) {
      while (!r->pop_event(e)) {
        // Timed out: the push did not wake us.
        if (!r->wait_for_event(std::chrono::seconds(30), std::chrono::nanoseconds(0))) return 4;
      }
      if (e.sequence != i) return 5;
    }
    return 0;
  });
  for (std::uint64_t i = 0; i < 20; ++i) {
    wait_until_reader_sleeps(writer);
    ASSERT_TRUE(writer.push_event(event(i)));
  }
  EXPECT_EQ(test::wait_child(child), 0);
  EXPECT_GE(writer.reader_wakeups(), 1U);
}

// Two processes: a forked writer streams a million events and samples, retrying when full (a
// test of the protocol, not of the RT policy); the reader sees every one of them in order.
TEST(IpcEventStream, TwoProcessesStreamInOrderWithoutLoss) {
  ShmName name;
  const auto options = test::options_for(name, 1024, 1024);
  constexpr std::uint64_t kRecords = 1'000'000;
  int go[2];
  ASSERT_EQ(pipe(go), 0);
  const pid_t child = test::fork_child([&] {
    auto w = EventStreamWriter::create(options);
    char byte = 0;
    if (read(go[0], &byte, 1) != 1) return 3;  // the reader has attached
    for (std::uint64_t i = 0; i < kRecords; ++i) {
      while (!w.push_event(event(i))) std::this_thread::yield();
      while (!w.push_sample(sample(i))) std::this_thread::yield();
    }
    return 0;
  });
  auto reader =
      EventStreamReader::wait_for(options, std::chrono::seconds(30), std::chrono::milliseconds(1));
  ASSERT_TRUE(reader);
  ASSERT_EQ(write(go[1], "x", 1), 1);
  std::uint64_t events = 0;
  std::uint64_t samples = 0;
  bool in_order = true;
  FeatureEventRecord e;
  SignalSampleRecord s;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while ((events < kRecords || samples < kRecords) && std::chrono::steady_clock::now() < deadline) {
    bool progress = false;
    while (reader->pop_event(e)) {
      in_order =
          in_order && e.sequence == events && e.signal_values[0] == static_cast<double>(events);
      ++events;
      progress = true;
    }
    while (reader->pop_sample(s)) {
      in_order = in_order && s.sequence == samples;
      ++samples;
      progress = true;
    }
    if (!progress) std::this_thread::yield();
  }
  EXPECT_EQ(test::wait_child(child), 0);
  close(go[0]);
  close(go[1]);
  EXPECT_TRUE(in_order);
  EXPECT_EQ(events, kRecords);
  EXPECT_EQ(samples, kRecords);
  EXPECT_EQ(reader->events_missed(), 0U);
  EXPECT_EQ(reader->resyncs(), 0U);
}

// ---- Broken or hostile peers -----------------------------------------------------------------

// A peer that may open the segment read-write (the classifier's user in group mode) truncates it
// while the writer runs. Without the SIGBUS guard the writer's next push past the new end kills
// its process (teleassist-rt died of signal 7). In a child: the guard absorbs the fault, counts
// it, and the writer carries on.
TEST(IpcEventStreamPeer, APeerTruncatingTheSegmentDoesNotKillTheWriter) {
  ShmName name;
  const auto options = test::options_for(name, 64, 1024);  // the sample ring lies past 4096 bytes
  const pid_t child = test::fork_child([&] {
    auto w = EventStreamWriter::create(options);
    const int fd = shm_open(name.str().c_str(), O_RDWR, 0);
    if (fd < 0 || ftruncate(fd, 4096) != 0) return 3;  // `truncate -s 4096` of the segment
    close(fd);
    for (std::uint64_t i = 0; i < 2000; ++i) {
      (void)w.push_event(event(i));
      (void)w.push_sample(sample(i));
      w.heartbeat(static_cast<std::int64_t>(i));
    }
    return w.segment_faults() > 0 ? 0 : 2;
  });
  EXPECT_EQ(test::wait_child(child), 0) << "-1: the writer died (SIGBUS); 2: fault not counted";
}

// The same for the classifier: the RT side's segment shrinks under a reader.
TEST(IpcEventStreamPeer, ATruncatedSegmentDoesNotKillTheReader) {
  ShmName name;
  const auto options = test::options_for(name, 64, 1024);
  auto w = EventStreamWriter::create(options);
  const pid_t child = test::fork_child([&] {
    auto reader = EventStreamReader::try_open(options);
    if (!reader) return 3;
    // Records after the reader's start (the child's copy of the writer shares the mapping), in
    // slots past the first 4096 bytes.
    for (std::uint64_t i = 0; i < 100; ++i) (void)w.push_sample(sample(i));
    const int fd = shm_open(name.str().c_str(), O_RDWR, 0);
    if (fd < 0 || ftruncate(fd, 4096) != 0) return 4;
    close(fd);
    SignalSampleRecord s;
    for (int i = 0; i < 100; ++i) (void)reader->pop_sample(s);
    (void)reader->writer_state(monotonic_now_ns(), 1'000'000'000);
    return 0;
  });
  EXPECT_EQ(test::wait_child(child), 0) << "-1: the reader died (SIGBUS)";
}

// A SIGBUS outside every guarded mapping still ends the process as before (the guard hides no
// genuine fault).
TEST(IpcEventStreamPeer, ASigbusElsewhereStillKillsTheProcess) {
  ShmName name;
  const auto options = test::options_for(name);
  const pid_t child = fork();
  if (child == 0) {
    auto w = EventStreamWriter::create(options);  // installs the guard
    char path[] = "/tmp/teleassist-sigbus-XXXXXX";
    const int fd = mkstemp(path);
    unlink(path);
    if (fd < 0 || ftruncate(fd, 4096) != 0) _exit(3);
    auto* p =
        static_cast<volatile char*>(mmap(nullptr, 8192, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0));
    p[4096] = 1;  // past the end of the file: SIGBUS
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  // Killed by SIGBUS (or, under ASan, ASan's own SIGBUS report and exit).
  EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  if (WIFSIGNALED(status)) {
    EXPECT_EQ(WTERMSIG(status), SIGBUS);
  }
}

// A peer rewrites the header (capacities, offsets, sizes, magic) and the ring's write index
// after the writer attached: the writer keeps its own geometry and index.
TEST(IpcEventStreamPeer, AGarbledHeaderAndControlBlockDoNotMoveTheWriter) {
  ShmName name;
  const auto options = test::options_for(name, 64, 128);
  auto w = EventStreamWriter::create(options);
  for (std::uint64_t i = 0; i < 3; ++i) ASSERT_TRUE(w.push_event(event(i)));
  {
    RawSegment peer(name.str());
    peer.header().event_capacity = std::uint64_t{1} << 40U;
    peer.header().sample_capacity = 3;
    peer.header().event_ring_offset = std::uint64_t{1} << 40U;
    peer.header().sample_ring_offset = ~std::uint64_t{0};
    peer.header().segment_bytes = 1;
    peer.header().magic.store(0xBAD);
    peer.control_at(options.geometry.event_ring_offset()).write.store(std::uint64_t{1} << 50U);
  }
  for (std::uint64_t i = 3; i < 40; ++i) (void)w.push_event(event(i));
  for (std::uint64_t i = 0; i < 40; ++i) (void)w.push_sample(sample(i));
  EXPECT_EQ(w.events_written(), 40U);  // its own index: 3 + 37, not the peer's 2^50 + 37
  EXPECT_EQ(w.segment_faults(), 0U);
}

// ---- Liveness by lock, not by PID
// ----------------------------------------------------------------

// The writer crashed and its PID was reused (here: PID 1, alive for kill(pid, 0) — EPERM for a
// user): a PID test refused every new writer for ever. The lock is free, so a new writer starts.
TEST(IpcEventStreamLiveness, AReusedPidLeftBehindDoesNotBlockANewWriter) {
  ShmName name;
  const auto options = test::options_for(name);
  { auto first = EventStreamWriter::create(options); }
  RawSegment(name.str()).header().writer_pid.store(1);
  EXPECT_NO_THROW({ auto next = EventStreamWriter::create(options); });
}

TEST(IpcEventStreamLiveness, AReusedPidLeftBehindDoesNotBlockANewReaderAndReadsAsDead) {
  ShmName name;
  const auto options = test::options_for(name);
  std::optional<EventStreamWriter> w(EventStreamWriter::create(options));
  RawSegment(name.str()).header().reader_pid.store(1);
  auto reader = EventStreamReader::try_open(options);
  ASSERT_TRUE(reader);
  // The writer dies without detaching; its PID is reused by a live process.
  w.reset();
  RawSegment(name.str()).header().writer_pid.store(1);
  EXPECT_EQ(reader->writer_state(monotonic_now_ns(), 1'000'000'000), WriterState::dead);
}

// Epoch 0 used to mean "absent": a second writer that looked while the first one was between
// creating its segment and bumping the epoch unlinked the fresh segment and created its own, and
// both ran. The first writer's lock now refuses the second.
TEST(IpcEventStreamLiveness, ASecondWriterNeverTakesAFreshSegmentOfALiveOne) {
  ShmName name;
  const auto options = test::options_for(name);
  auto first = EventStreamWriter::create(options);
  RawSegment(name.str()).header().epoch.store(0);  // the first writer's state before its bump
  EXPECT_THROW({ auto second = EventStreamWriter::create(options); }, IpcError);
  RawSegment(name.str()).header().epoch.store(first.epoch());
  auto reader = EventStreamReader::try_open(options);
  ASSERT_TRUE(reader);
  ASSERT_TRUE(first.push_event(event(7)));
  FeatureEventRecord e;
  ASSERT_TRUE(reader->pop_event(e));  // the name still leads to the first writer's segment
  EXPECT_EQ(e.sequence, 7U);
}

TEST(IpcEventStreamLiveness, TwoWritersStartingAtOnceNeverBothRun) {
  for (int round = 0; round < 50; ++round) {
    ShmName name;
    const auto options = test::options_for(name);
    std::atomic<int> ready{0};
    auto start = [&] {
      ready.fetch_add(1);
      while (ready.load() < 2) {
      }
      try {
        return std::optional<EventStreamWriter>(EventStreamWriter::create(options));
      } catch (const IpcError&) {
        return std::optional<EventStreamWriter>();
      }
    };
    auto a = std::async(std::launch::async, start);
    auto b = std::async(std::launch::async, start);
    auto wa = a.get();
    auto wb = b.get();
    ASSERT_EQ(static_cast<int>(wa.has_value()) + static_cast<int>(wb.has_value()), 1)
        << "round " << round;
  }
}

}  // namespace
}  // namespace teleassist::ipc
