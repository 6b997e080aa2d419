#pragma once
// The event stream over DDS, for a classifier on another host (DESIGN §6 "Remote classifier",
// docs/ipc.md): selected by ipc.event_stream.transport: dds, the same records as the shm
// segment, on the topics rt/teleassist/feature_events and rt/teleassist/signal_samples.
//
// RT side: EventForwarder. The RT thread never calls DDS: push_event/push_sample copy the record
// into an in-process SpscRing (noexcept, allocation-free, never waits; a full ring drops and
// counts, like the shm segment). A non-RT forwarding thread drains both rings every
// `poll_period` and publishes each record, stamped with the run's epoch.
//
// Classifier side: RemoteEventStreamReader takes the records back, in order, with the same
// pop_event/pop_sample/epoch interface as EventStreamReader; a new epoch is a restarted RT
// process (the classifier resets its history, as on the shm path).

#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <thread>

#include "teleassist/config/ipc.hpp"
#include "teleassist/ipc/dds.hpp"
#include "teleassist/ipc/messages.hpp"
#include "teleassist/ipc/spsc_ring.hpp"

namespace teleassist::ipc::dds {

// A random non-zero epoch for one RT run (random_device mixed with the clock and the PID): it
// must differ between runs on any host, a counter in a file would not survive a host change.
[[nodiscard]] std::uint64_t make_writer_epoch();

struct EventForwarderOptions {
  std::uint64_t event_capacity = 4096;  // in-process ring sizes, rounded up to powers of two
  std::uint64_t sample_capacity = 16384;
  // The forwarding thread drains the rings this often when they are empty: the added
  // event-to-label latency is at most this (an event per period at 1 kHz needs no less).
  std::chrono::nanoseconds poll_period = std::chrono::milliseconds(1);
  std::uint64_t epoch = 0;  // 0 = make_writer_epoch()
};

// ipc.event_stream's capacities.
[[nodiscard]] EventForwarderOptions event_forwarder_options(const config::EventStreamParameters& p);

// Counters, readable from any thread (relaxed atomics; each has one writing thread).
struct EventForwarderCounters {
  std::atomic<std::uint64_t> events_published{0};
  std::atomic<std::uint64_t> samples_published{0};
  // Records the DDS write refused (it throws only on a broken participant or a writer blocked
  // past its max_blocking_time) or any other exception of a write: lost, counted, the thread
  // goes on (ThreadFaults).
  std::atomic<std::uint64_t> publish_errors{0};
};

class EventForwarder {
 public:
  // Creates the two DDS writers and the rings; the forwarding thread starts with start().
  EventForwarder(const Participant& participant, const EventForwarderOptions& options);
  ~EventForwarder();  // stop()
  EventForwarder(const EventForwarder&) = delete;
  EventForwarder& operator=(const EventForwarder&) = delete;
  EventForwarder(EventForwarder&&) = delete;
  EventForwarder& operator=(EventForwarder&&) = delete;

  // RT thread (one producer): noexcept, allocation-free, never waits. False = ring full, the
  // record is dropped and counted (events_dropped / samples_dropped).
  bool push_event(const FeatureEventRecord& event) noexcept { return events_in_.push(event); }
  bool push_sample(const SignalSampleRecord& sample) noexcept { return samples_in_.push(sample); }

  // Starts the forwarding thread (idempotent).
  void start();
  // Stops the thread after it published what the rings hold (idempotent; the producer must
  // have stopped pushing for "everything" to mean everything).
  void stop();
  // Drains both rings once and publishes, oldest first; the number of records taken. The
  // forwarding thread calls it; without a started thread a test may call it (one consumer).
  std::size_t forward_pending();

  [[nodiscard]] std::uint64_t epoch() const noexcept { return epoch_; }
  [[nodiscard]] const EventForwarderCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] std::uint64_t events_dropped() const noexcept { return events_in_.dropped(); }
  [[nodiscard]] std::uint64_t samples_dropped() const noexcept { return samples_in_.dropped(); }
  [[nodiscard]] std::uint64_t event_capacity() const noexcept { return events_.capacity(); }
  [[nodiscard]] std::uint64_t sample_capacity() const noexcept { return samples_.capacity(); }
  // Readers matched on both topics (the fewer of the two).
  [[nodiscard]] std::uint32_t matched_readers() const;

 private:
  void run() noexcept;

  std::uint64_t epoch_;
  ThreadFaults faults_{"event forwarder"};
  std::chrono::nanoseconds poll_period_;
  SpscRing<FeatureEventRecord> events_;
  SpscRing<SignalSampleRecord> samples_;
  SpscRingWriter<FeatureEventRecord> events_in_;
  SpscRingWriter<SignalSampleRecord> samples_in_;
  SpscRingReader<FeatureEventRecord> events_out_;
  SpscRingReader<SignalSampleRecord> samples_out_;
  Writer<RemoteFeatureEvent> event_writer_;
  Writer<RemoteSignalSample> sample_writer_;
  EventForwarderCounters counters_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

// Classifier side: the two topics' readers and one waitset over both. Non-RT, one thread.
class RemoteEventStreamReader {
 public:
  explicit RemoteEventStreamReader(const Participant& participant);
  ~RemoteEventStreamReader();
  RemoteEventStreamReader(const RemoteEventStreamReader&) = delete;
  RemoteEventStreamReader& operator=(const RemoteEventStreamReader&) = delete;
  RemoteEventStreamReader(RemoteEventStreamReader&&) = delete;
  RemoteEventStreamReader& operator=(RemoteEventStreamReader&&) = delete;

  // Blocks until either topic has data or `timeout` passes; true when there is data.
  bool wait(std::chrono::nanoseconds timeout);
  // The oldest received event, false when none is waiting. epoch() is then the popped event's
  // writer epoch.
  bool pop_event(FeatureEventRecord& out);
  // The oldest received sample, false when none is waiting. Sequence gaps within one epoch
  // (best effort: lost on the way) are counted in samples_missed().
  bool pop_sample(SignalSampleRecord& out);

  // Epoch of the last popped event; 0 before the first.
  [[nodiscard]] std::uint64_t epoch() const noexcept { return epoch_; }
  // Distinct epochs seen on the event topic (RT runs followed).
  [[nodiscard]] std::uint64_t epochs_seen() const noexcept { return epochs_seen_; }
  [[nodiscard]] std::uint64_t samples_missed() const noexcept { return samples_missed_; }
  // RT processes currently publishing events (DDS discovery: "alive" or "absent").
  [[nodiscard]] std::uint32_t matched_writers() const { return events_.matched_writers(); }

 private:
  static constexpr std::size_t kBatch = 64;
  Reader<RemoteFeatureEvent> events_;
  Reader<RemoteSignalSample> samples_;
  dds_entity_t waitset_;
  dds_entity_t event_condition_;
  dds_entity_t sample_condition_;
  std::array<RemoteFeatureEvent, kBatch> event_batch_{};
  std::size_t event_next_ = 0;
  std::size_t event_count_ = 0;
  std::array<RemoteSignalSample, kBatch> sample_batch_{};
  std::size_t sample_next_ = 0;
  std::size_t sample_count_ = 0;
  std::uint64_t epoch_ = 0;
  std::uint64_t epochs_seen_ = 0;
  std::uint64_t sample_epoch_ = 0;
  std::uint64_t next_sample_sequence_ = 0;
  std::uint64_t samples_missed_ = 0;
};

}  // namespace teleassist::ipc::dds
