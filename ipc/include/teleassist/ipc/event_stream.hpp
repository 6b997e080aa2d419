#pragma once
// The event stream, RT → classifier on one host [DESIGN §6]: one POSIX shared-memory segment
// with a versioned header and two SPSC rings (feature events, 1 kHz signal samples).
//
// Segment layout (offsets in bytes, every part cache-line aligned; docs/ipc.md has the table):
//   0                   SegmentHeader (magic last-written at creation, ABI version, sizes,
//                       capacities, offsets, epoch, writer PID, reader PID, writer heartbeat)
//   event_ring_offset   RingControl + event_capacity × FeatureEventRecord
//   sample_ring_offset  RingControl + sample_capacity × SignalSampleRecord
// No absolute pointers are stored: each process maps the segment wherever it likes.
//
// Liveness. The writer holds an OFD lock on byte 0 of the segment, the reader on byte 1, while
// they have it open; the kernel releases a lock when its process dies. A writer or reader starts
// only if it gets its lock (so a PID left behind, reused or from another PID namespace never
// blocks a start, and two writers starting at the same moment cannot both run); the PIDs in the
// header are for messages only.
//
// Broken or hostile peers. Each side builds its rings from its own geometry (validated against
// the header once) and the writer keeps its indices locally, so nothing a peer writes into the
// header or the control blocks moves an access outside the mapping. A peer that truncates the
// segment makes the next access raise SIGBUS; a process-wide guard replaces the faulting mapping
// by private zero pages and counts it (segment_faults()), so the RT process runs on without
// its stream instead of dying.
//
// Restarts. A reader always starts (and restarts) at the current write position and counts what
// it skipped as missed. A writer that finds a compatible segment without a live writer reuses it
// and bumps the epoch; readers see the new epoch at their next pop and resynchronise. A writer
// that finds an incompatible segment without a live writer replaces it (unlink + create); readers
// of the old one see `segment_replaced()` and reopen.

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "teleassist/ipc/messages.hpp"
#include "teleassist/ipc/spsc_ring.hpp"

namespace teleassist::ipc {

// Setup errors of the IPC layer (non-RT: opening, validating, configuring).
class IpcError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::uint64_t kSegmentMagic = 0x3152545345564154ULL;  // "TAEVSTR1" little-endian
inline constexpr std::uint32_t kSegmentAbiVersion = 2;                 // 2: the event wake-up line

// The padding clang-tidy reports is the cache-line separation of the three groups below.
struct SegmentHeader {                  // NOLINT(clang-analyzer-optin.performance.Padding)
  std::atomic<std::uint64_t> magic{0};  // kSegmentMagic, stored (release) after everything else
  std::uint32_t abi_version = 0;
  std::uint32_t header_bytes = 0;
  std::uint32_t event_record_bytes = 0;
  std::uint32_t sample_record_bytes = 0;
  std::uint64_t event_capacity = 0;   // records, power of two
  std::uint64_t sample_capacity = 0;  // records, power of two
  std::uint64_t event_ring_offset = 0;
  std::uint64_t sample_ring_offset = 0;
  std::uint64_t segment_bytes = 0;
  // Liveness and restarts, on their own cache line.
  alignas(kCacheLineBytes) std::atomic<std::uint64_t> epoch{0};  // +1 per writer (re)start
  std::atomic<std::int32_t> writer_pid{0};                       // 0 = no writer attached
  std::atomic<std::int32_t> reader_pid{0};                       // 0 = no reader attached
  std::atomic<std::int64_t> writer_heartbeat_ns{0};              // CLOCK_MONOTONIC
  // Waking a sleeping reader (docs/ipc.md "Waking the classifier"), on its own cache line: the
  // reader stores it only when it goes to sleep and wakes, the writer loads the flag once per
  // event. futex(2) on event_futex, shared between the processes (no FUTEX_PRIVATE_FLAG).
  alignas(kCacheLineBytes) std::atomic<std::uint32_t> event_waiter{0};  // 1: reader sleeps
  std::atomic<std::uint32_t> event_futex{0};  // futex word, +1 per wake-up from the writer
};
static_assert(std::atomic<std::int64_t>::is_always_lock_free);
static_assert(std::atomic<std::uint32_t>::is_always_lock_free &&
                  sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t),
              "the futex word must be a plain 32-bit integer in shared memory");
static_assert(std::atomic<std::int32_t>::is_always_lock_free);

// What a segment must look like for this build and this configuration.
struct SegmentGeometry {
  std::uint64_t event_capacity = 4096;
  std::uint64_t sample_capacity = 16384;

  [[nodiscard]] std::uint64_t event_ring_offset() const noexcept;
  [[nodiscard]] std::uint64_t sample_ring_offset() const noexcept;
  [[nodiscard]] std::uint64_t segment_bytes() const noexcept;
};

// Checks a mapped header against the expected geometry; empty if it matches, otherwise one
// message naming the first mismatching field with the segment's and the expected value.
// `mapped_bytes` is the size of the mapping (the header's own sizes must fit in it).
[[nodiscard]] std::string check_segment_header(const SegmentHeader& header,
                                               std::size_t mapped_bytes,
                                               const SegmentGeometry& expected);

enum class SegmentAccess { owner, group };  // mode 0600, or 0660 with a named group

struct EventStreamOptions {
  std::string name = "/teleassist-events";  // POSIX shm name, one leading '/'
  SegmentGeometry geometry;
  SegmentAccess access = SegmentAccess::owner;
  std::string group;  // required for SegmentAccess::group
};

// CLOCK_MONOTONIC in ns (the time base of timestamps and heartbeats).
[[nodiscard]] std::int64_t monotonic_now_ns() noexcept;

// A mapped segment (shared by writer and reader; closes and unmaps on destruction).
class MappedSegment {
 public:
  MappedSegment() noexcept = default;
  MappedSegment(int fd, void* base, std::size_t bytes) noexcept;
  ~MappedSegment();
  MappedSegment(MappedSegment&& other) noexcept;
  MappedSegment& operator=(MappedSegment&& other) noexcept;
  MappedSegment(const MappedSegment&) = delete;
  MappedSegment& operator=(const MappedSegment&) = delete;

  [[nodiscard]] SegmentHeader& header() const noexcept {
    return *static_cast<SegmentHeader*>(base_);
  }
  [[nodiscard]] char* bytes() const noexcept { return static_cast<char*>(base_); }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] std::size_t size() const noexcept { return bytes_; }
  // SIGBUS faults the guard absorbed in this mapping (a peer truncated the segment): > 0 means
  // the mapping is private zero pages now and no longer reaches the peer. RT-safe.
  [[nodiscard]] std::uint64_t faults() const noexcept;

 private:
  void reset() noexcept;
  int fd_ = -1;
  void* base_ = nullptr;
  std::size_t bytes_ = 0;
  int guard_slot_ = -1;  // SIGBUS guard registration, -1 = unguarded
};

// RT side. create() is setup (may throw IpcError); push_*() and heartbeat() are RT-safe:
// noexcept, allocation-free, never block.
class EventStreamWriter {
 public:
  // Creates the segment, or takes over a compatible one without a live writer (new epoch), or
  // replaces an incompatible one without a live writer. Refuses a segment with a live writer.
  [[nodiscard]] static EventStreamWriter create(const EventStreamOptions& options);
  // Removes the name (tests, `teleassist` cleanup); mapped segments stay valid until unmapped.
  static void remove(const std::string& name) noexcept;

  ~EventStreamWriter();  // detaches (writer PID 0); the segment stays for the next writer
  EventStreamWriter(EventStreamWriter&&) noexcept = default;
  EventStreamWriter& operator=(EventStreamWriter&&) noexcept = default;
  EventStreamWriter(const EventStreamWriter&) = delete;
  EventStreamWriter& operator=(const EventStreamWriter&) = delete;

  // Also wakes the reader if it sleeps in wait_for_event(): the write index is published
  // seq_cst and the waiter flag then loaded seq_cst (the reader does the mirror image), so
  // either the reader sees the event before it sleeps or the writer sees the flag and makes one
  // FUTEX_WAKE call, which never blocks. A reader that is not asleep costs one xchg and one
  // load per event; no syscall.
  bool push_event(const FeatureEventRecord& record) noexcept {
    const bool pushed = events_.push(record, std::memory_order_seq_cst);
    wake_reader_if_waiting();
    return pushed;
  }
  bool push_sample(const SignalSampleRecord& record) noexcept { return samples_.push(record); }
  void heartbeat(std::int64_t now_ns) noexcept {
    segment_.header().writer_heartbeat_ns.store(now_ns, std::memory_order_relaxed);
  }

  [[nodiscard]] std::uint64_t epoch() const noexcept { return epoch_; }
  [[nodiscard]] std::uint64_t events_dropped() const noexcept { return events_.dropped(); }
  [[nodiscard]] std::uint64_t samples_dropped() const noexcept { return samples_.dropped(); }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] std::uint64_t events_written() const noexcept { return events_.written(); }
  // The reader has announced that it sleeps (its flag in the segment; a snapshot).
  [[nodiscard]] bool reader_waiting() const noexcept {
    return segment_.header().event_waiter.load(std::memory_order_relaxed) != 0;
  }
  // FUTEX_WAKE calls made by push_event (one per event pushed while the reader slept).
  [[nodiscard]] std::uint64_t reader_wakeups() const noexcept { return wakeups_; }
  // A peer truncated the segment under the writer (SIGBUS absorbed by the guard): the stream is
  // lost for this run (labels go stale, the assistance falls back to none); the RT side runs on.
  [[nodiscard]] std::uint64_t segment_faults() const noexcept { return segment_.faults(); }

 private:
  EventStreamWriter(std::string name, MappedSegment segment, const SegmentGeometry& geometry);
  void wake_reader_if_waiting() noexcept;
  std::string name_;
  MappedSegment segment_;
  std::uint64_t epoch_ = 0;
  std::uint64_t wakeups_ = 0;
  SpscRingWriter<FeatureEventRecord> events_;
  SpscRingWriter<SignalSampleRecord> samples_;
};

enum class WriterState {
  alive,   // the writer lock is held and the heartbeat is fresh
  absent,  // no writer attached (never started, or detached cleanly)
  dead,    // nobody holds the writer lock but a PID was left behind (the writer crashed)
  stale,   // the writer lock is held but the heartbeat is older than the limit (hung, stopped)
};
[[nodiscard]] std::string_view to_string(WriterState state) noexcept;

// Classifier side (one reader per segment). open()/wait_for() are setup; pop_*() are noexcept
// and allocation-free.
class EventStreamReader {
 public:
  // The segment if it exists and is initialised, nullopt if not (yet); throws IpcError when it
  // exists but does not match (wrong magic, version, record size, capacity) or has another live
  // reader.
  [[nodiscard]] static std::optional<EventStreamReader> try_open(const EventStreamOptions& options);
  // Polls try_open() every `poll` until it succeeds or `timeout` passes (nullopt). Call it from
  // a non-RT thread: it sleeps.
  [[nodiscard]] static std::optional<EventStreamReader> wait_for(
      const EventStreamOptions& options, std::chrono::nanoseconds timeout,
      std::chrono::nanoseconds poll = std::chrono::milliseconds(10));

  ~EventStreamReader();  // detaches (reader PID 0)
  EventStreamReader(EventStreamReader&&) noexcept = default;
  EventStreamReader& operator=(EventStreamReader&&) noexcept = default;
  EventStreamReader(const EventStreamReader&) = delete;
  EventStreamReader& operator=(const EventStreamReader&) = delete;

  bool pop_event(FeatureEventRecord& out) noexcept {
    follow_epoch();
    return events_.pop(out);
  }
  bool pop_sample(SignalSampleRecord& out) noexcept {
    follow_epoch();
    return samples_.pop(out);
  }

  // Not RT (the classifier's idle wait): true as soon as an event is waiting, false when
  // `timeout` passes without one. Re-checks the ring for up to `spin` first (spin-then-sleep),
  // then sleeps on the segment's futex with the waiter flag set until the writer's next
  // push_event wakes it. Samples do not wake it (they are not latency-critical): a caller that
  // also drains samples bounds the sleep with `timeout`.
  bool wait_for_event(std::chrono::nanoseconds timeout,
                      std::chrono::nanoseconds spin = std::chrono::nanoseconds(0)) noexcept;

  [[nodiscard]] WriterState writer_state(std::int64_t now_ns,
                                         std::int64_t stale_after_ns) const noexcept;
  // The name now refers to a different segment (or to none): reopen with try_open().
  [[nodiscard]] bool segment_replaced() const noexcept;

  [[nodiscard]] std::uint64_t epoch() const noexcept { return epoch_; }
  [[nodiscard]] std::uint64_t resyncs() const noexcept { return resyncs_; }
  // Records skipped at attach and at every writer restart.
  [[nodiscard]] std::uint64_t events_missed() const noexcept { return events_missed_; }
  [[nodiscard]] std::uint64_t samples_missed() const noexcept { return samples_missed_; }
  // Records the writer dropped because the ring was full (all epochs).
  [[nodiscard]] std::uint64_t events_dropped_by_writer() const noexcept {
    return events_.dropped_by_writer();
  }
  [[nodiscard]] std::uint64_t samples_dropped_by_writer() const noexcept {
    return samples_.dropped_by_writer();
  }
  [[nodiscard]] std::uint64_t events_available() const noexcept { return events_.available(); }

 private:
  EventStreamReader(std::string name, MappedSegment segment, const SegmentGeometry& geometry);
  void follow_epoch() noexcept {
    const auto e = segment_.header().epoch.load(std::memory_order_acquire);
    if (e != epoch_) resync(e);
  }
  void resync(std::uint64_t new_epoch) noexcept;

  std::string name_;
  MappedSegment segment_;
  std::uint64_t epoch_ = 0;
  std::uint64_t resyncs_ = 0;
  std::uint64_t events_missed_ = 0;
  std::uint64_t samples_missed_ = 0;
  SpscRingReader<FeatureEventRecord> events_;
  SpscRingReader<SignalSampleRecord> samples_;
};

}  // namespace teleassist::ipc
