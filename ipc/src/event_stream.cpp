// The shared-memory event stream [DESIGN §6]; protocol in event_stream.hpp and docs/ipc.md.

#include "teleassist/ipc/event_stream.hpp"

#include <fcntl.h>
#include <grp.h>
#include <linux/futex.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <new>
#include <string_view>
#include <system_error>
#include <thread>
#include <vector>

#include "teleassist/ipc/segment_safety.hpp"

namespace teleassist::ipc {

namespace {

constexpr std::uint64_t align_up(std::uint64_t n) noexcept {
  return (n + kCacheLineBytes - 1) / kCacheLineBytes * kCacheLineBytes;
}

std::string errno_text(int error) {
  return std::error_code(error, std::generic_category()).message();
}

std::string describe(const std::string& name) {
  return "event stream segment " + name;
}

// futex(2) on a word of the shared segment (not FUTEX_PRIVATE_FLAG: the peer is another
// process). Both return values are ignored: a failed wait is a spurious wake-up (the caller
// re-checks and waits again), a failed wake can only mean no one waits.
std::uint32_t* futex_word(std::atomic<std::uint32_t>& word) noexcept {
  return reinterpret_cast<std::uint32_t*>(&word);
}
void futex_wake_one(std::atomic<std::uint32_t>& word) noexcept {
  ::syscall(SYS_futex, futex_word(word), FUTEX_WAKE, 1, nullptr, nullptr, 0);
}
void futex_wait_while(std::atomic<std::uint32_t>& word, std::uint32_t expected,
                      std::chrono::nanoseconds timeout) noexcept {
  const auto ns = std::max<std::int64_t>(0, timeout.count());
  const timespec relative{static_cast<time_t>(ns / 1'000'000'000),
                          static_cast<long>(ns % 1'000'000'000)};
  ::syscall(SYS_futex, futex_word(word), FUTEX_WAIT, expected, &relative, nullptr, 0);
}

void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Liveness by lock (segment_safety.hpp): the writer locks byte 0, the reader byte 1.
constexpr off_t kWriterLockByte = 0;
constexpr off_t kReaderLockByte = 1;

// True when `name` still refers to the file open as `fd` (not unlinked, not replaced).
bool still_named(int fd, const std::string& name) noexcept {
  struct stat mine {};
  if (fstat(fd, &mine) != 0 || mine.st_nlink == 0) return false;
  const int other = shm_open(name.c_str(), O_RDONLY, 0);
  if (other < 0) return false;
  struct stat now {};
  const bool same =
      fstat(other, &now) == 0 && now.st_ino == mine.st_ino && now.st_dev == mine.st_dev;
  close(other);
  return same;
}

void check_options(const EventStreamOptions& options) {
  const auto& g = options.geometry;
  if (options.name.size() < 2 || options.name[0] != '/' ||
      options.name.find('/', 1) != std::string::npos || options.name.size() > 255) {
    throw IpcError("event stream name \"" + options.name +
                   "\": expected one leading '/' followed by 1-254 characters without '/'");
  }
  if (!is_power_of_two(g.event_capacity) || !is_power_of_two(g.sample_capacity)) {
    throw IpcError(describe(options.name) + ": capacities must be powers of two (event " +
                   std::to_string(g.event_capacity) + ", sample " +
                   std::to_string(g.sample_capacity) + ")");
  }
}

RingControl* control_at(const MappedSegment& s, std::uint64_t offset) noexcept {
  return std::launder(reinterpret_cast<RingControl*>(s.bytes() + offset));
}
template <class T>
T* slots_at(const MappedSegment& s, std::uint64_t offset) noexcept {
  return reinterpret_cast<T*>(s.bytes() + offset + sizeof(RingControl));
}

// Maps the whole of `fd` (its current size); throws on failure.
MappedSegment map_fd(int fd, const std::string& name) {
  struct stat st {};
  if (fstat(fd, &st) != 0) {
    const int e = errno;
    close(fd);
    throw IpcError(describe(name) + ": fstat failed: " + errno_text(e));
  }
  const auto bytes = static_cast<std::size_t>(st.st_size);
  if (bytes == 0) return MappedSegment(fd, nullptr, 0);
  void* base = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (base == MAP_FAILED) {
    const int e = errno;
    close(fd);
    throw IpcError(describe(name) + ": mmap failed: " + errno_text(e));
  }
  return MappedSegment(fd, base, bytes);
}

void apply_access(int fd, const EventStreamOptions& options) {
  // shm_open's mode is filtered by the umask; set it explicitly.
  const mode_t mode = options.access == SegmentAccess::group ? 0660 : 0600;
  if (options.access == SegmentAccess::group) {
    std::vector<char> buffer(16384);
    group entry{};
    group* found = nullptr;
    const int rc = getgrnam_r(options.group.c_str(), &entry, buffer.data(), buffer.size(), &found);
    if (rc != 0 || found == nullptr) {
      throw IpcError(describe(options.name) + ": group \"" + options.group + "\" does not exist");
    }
    if (fchown(fd, static_cast<uid_t>(-1), found->gr_gid) != 0) {
      throw IpcError(describe(options.name) + ": cannot give the segment to group \"" +
                     options.group + "\": " + errno_text(errno));
    }
  }
  if (fchmod(fd, mode) != 0) {
    throw IpcError(describe(options.name) + ": fchmod failed: " + errno_text(errno));
  }
}

// A fresh segment under `name`, locked for writing; nullopt if the name exists, or if another
// writer opened our fresh file and locked it first (it then owns it; look again).
std::optional<MappedSegment> create_segment(const EventStreamOptions& options) {
  const auto& g = options.geometry;
  const int fd = shm_open(options.name.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
  if (fd < 0) {
    if (errno == EEXIST) return std::nullopt;
    throw IpcError(describe(options.name) + ": shm_open(O_CREAT) failed: " + errno_text(errno));
  }
  // Locked, but possibly too late: a second writer may have opened our file before the lock,
  // taken it as a dead writer's uninitialised segment, unlinked it and released it again. The
  // lock is then ours on a file nobody can find; writing into it would make two live writers.
  if (!try_lock_byte(fd, kWriterLockByte) || !still_named(fd, options.name)) {
    close(fd);
    return std::nullopt;
  }
  try {
    apply_access(fd, options);
  } catch (...) {
    close(fd);
    shm_unlink(options.name.c_str());
    throw;
  }
  if (ftruncate(fd, static_cast<off_t>(g.segment_bytes())) != 0) {
    const int e = errno;
    close(fd);
    shm_unlink(options.name.c_str());
    throw IpcError(describe(options.name) + ": ftruncate to " + std::to_string(g.segment_bytes()) +
                   " bytes failed: " + errno_text(e));
  }
  MappedSegment segment = map_fd(fd, options.name);
  // ftruncate zero-fills; construct the shared objects in place (atomics need construction).
  auto* header = new (segment.bytes()) SegmentHeader{};
  new (segment.bytes() + g.event_ring_offset()) RingControl{};
  new (segment.bytes() + g.sample_ring_offset()) RingControl{};
  header->abi_version = kSegmentAbiVersion;
  header->header_bytes = sizeof(SegmentHeader);
  header->event_record_bytes = sizeof(FeatureEventRecord);
  header->sample_record_bytes = sizeof(SignalSampleRecord);
  header->event_capacity = g.event_capacity;
  header->sample_capacity = g.sample_capacity;
  header->event_ring_offset = g.event_ring_offset();
  header->sample_ring_offset = g.sample_ring_offset();
  header->segment_bytes = g.segment_bytes();
  // A reader that sees the magic (acquire) sees every field above.
  header->magic.store(kSegmentMagic, std::memory_order_release);
  return segment;
}

// An existing segment opened for writing: with the writer lock held (`segment`), held by a live
// writer (`live_writer`, its PID as far as the header tells), absent, or to be looked at again.
struct WriterOpen {
  enum class Status { absent, locked, live_writer, retry } status = Status::absent;
  std::optional<MappedSegment> segment;
  std::int32_t pid = 0;
};

WriterOpen open_for_writing(const std::string& name) {
  WriterOpen result;
  const int fd = shm_open(name.c_str(), O_RDWR, 0);
  if (fd < 0) {
    if (errno == ENOENT) return result;
    throw IpcError(describe(name) + ": shm_open failed: " + errno_text(errno));
  }
  const bool locked = try_lock_byte(fd, kWriterLockByte);
  if (locked && !still_named(fd, name)) {
    // Unlinked (or replaced) between our open and our lock by the writer that held it.
    close(fd);
    result.status = WriterOpen::Status::retry;
    return result;
  }
  MappedSegment segment = map_fd(fd, name);
  if (!locked) {
    result.status = WriterOpen::Status::live_writer;
    if (segment.size() >= sizeof(SegmentHeader)) {
      result.pid = segment.header().writer_pid.load(std::memory_order_relaxed);
    }
    return result;
  }
  result.status = WriterOpen::Status::locked;
  result.segment.emplace(std::move(segment));
  return result;
}

// Opens an existing segment; nullopt when it does not exist or is not initialised yet.
std::optional<MappedSegment> open_existing(const std::string& name) {
  const int fd = shm_open(name.c_str(), O_RDWR, 0);
  if (fd < 0) {
    if (errno == ENOENT) return std::nullopt;
    throw IpcError(describe(name) + ": shm_open failed: " + errno_text(errno));
  }
  MappedSegment segment = map_fd(fd, name);
  if (segment.size() < sizeof(SegmentHeader)) return std::nullopt;  // being created
  if (segment.header().magic.load(std::memory_order_acquire) == 0) return std::nullopt;
  // A fresh segment has epoch 0 until its writer has attached; a reader that attached earlier
  // would see the epoch change at its first pop and skip the writer's first records.
  if (segment.header().epoch.load(std::memory_order_acquire) == 0) return std::nullopt;
  return segment;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

std::uint64_t SegmentGeometry::event_ring_offset() const noexcept {
  return align_up(sizeof(SegmentHeader));
}
std::uint64_t SegmentGeometry::sample_ring_offset() const noexcept {
  return align_up(event_ring_offset() + sizeof(RingControl) +
                  event_capacity * sizeof(FeatureEventRecord));
}
std::uint64_t SegmentGeometry::segment_bytes() const noexcept {
  return align_up(sample_ring_offset() + sizeof(RingControl) +
                  sample_capacity * sizeof(SignalSampleRecord));
}

std::string check_segment_header(const SegmentHeader& header, std::size_t mapped_bytes,
                                 const SegmentGeometry& expected) {
  const auto mismatch = [](std::string_view field, auto got, auto want) {
    return std::string(field) + " is " + std::to_string(got) + ", expected " + std::to_string(want);
  };
  const std::uint64_t magic = header.magic.load(std::memory_order_acquire);
  if (magic != kSegmentMagic) return mismatch("magic", magic, kSegmentMagic);
  if (header.abi_version != kSegmentAbiVersion) {
    return mismatch("ABI version", header.abi_version, kSegmentAbiVersion);
  }
  if (header.header_bytes != sizeof(SegmentHeader)) {
    return mismatch("header size (bytes)", header.header_bytes, sizeof(SegmentHeader));
  }
  if (header.event_record_bytes != sizeof(FeatureEventRecord)) {
    return mismatch("event record size (bytes)", header.event_record_bytes,
                    sizeof(FeatureEventRecord));
  }
  if (header.sample_record_bytes != sizeof(SignalSampleRecord)) {
    return mismatch("sample record size (bytes)", header.sample_record_bytes,
                    sizeof(SignalSampleRecord));
  }
  if (header.event_capacity != expected.event_capacity) {
    return mismatch("event capacity (records)", header.event_capacity, expected.event_capacity);
  }
  if (header.sample_capacity != expected.sample_capacity) {
    return mismatch("sample capacity (records)", header.sample_capacity, expected.sample_capacity);
  }
  if (header.event_ring_offset != expected.event_ring_offset()) {
    return mismatch("event ring offset", header.event_ring_offset, expected.event_ring_offset());
  }
  if (header.sample_ring_offset != expected.sample_ring_offset()) {
    return mismatch("sample ring offset", header.sample_ring_offset, expected.sample_ring_offset());
  }
  if (header.segment_bytes != expected.segment_bytes()) {
    return mismatch("segment size (bytes)", header.segment_bytes, expected.segment_bytes());
  }
  if (mapped_bytes < header.segment_bytes) {
    return mismatch("mapped size (bytes)", mapped_bytes, header.segment_bytes);
  }
  return {};
}

std::int64_t monotonic_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

std::string_view to_string(WriterState state) noexcept {
  switch (state) {
    case WriterState::alive:
      return "alive";
    case WriterState::absent:
      return "absent";
    case WriterState::dead:
      return "dead";
    case WriterState::stale:
      return "stale";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// MappedSegment

MappedSegment::MappedSegment(int fd, void* base, std::size_t bytes) noexcept
    : fd_(fd), base_(base), bytes_(bytes) {
  if (base_ != nullptr) guard_slot_ = guard_mapping(base_, bytes_);
}

std::uint64_t MappedSegment::faults() const noexcept {
  return mapping_faults(guard_slot_);
}

MappedSegment::~MappedSegment() {
  reset();
}

MappedSegment::MappedSegment(MappedSegment&& other) noexcept
    : fd_(other.fd_), base_(other.base_), bytes_(other.bytes_), guard_slot_(other.guard_slot_) {
  other.fd_ = -1;
  other.base_ = nullptr;
  other.bytes_ = 0;
  other.guard_slot_ = -1;
}

MappedSegment& MappedSegment::operator=(MappedSegment&& other) noexcept {
  if (this != &other) {
    reset();
    fd_ = other.fd_;
    base_ = other.base_;
    bytes_ = other.bytes_;
    guard_slot_ = other.guard_slot_;
    other.fd_ = -1;
    other.base_ = nullptr;
    other.bytes_ = 0;
    other.guard_slot_ = -1;
  }
  return *this;
}

void MappedSegment::reset() noexcept {
  unguard_mapping(guard_slot_);
  guard_slot_ = -1;
  if (base_ != nullptr) munmap(base_, bytes_);
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  base_ = nullptr;
  bytes_ = 0;
}

// ---------------------------------------------------------------------------------------------
// Writer

EventStreamWriter::EventStreamWriter(std::string name, MappedSegment segment,
                                     const SegmentGeometry& geometry)
    : name_(std::move(name)), segment_(std::move(segment)) {
  // The rings come from this writer's own geometry, never from the shared header: a peer can
  // rewrite the header at any time, also between its validation and this line.
  if (segment_.size() < geometry.segment_bytes()) {
    throw IpcError(describe(name_) + ": mapped " + std::to_string(segment_.size()) +
                   " bytes, the geometry needs " + std::to_string(geometry.segment_bytes()));
  }
  SegmentHeader& h = segment_.header();
  events_ = SpscRingWriter<FeatureEventRecord>(
      control_at(segment_, geometry.event_ring_offset()),
      slots_at<FeatureEventRecord>(segment_, geometry.event_ring_offset()),
      geometry.event_capacity);
  samples_ = SpscRingWriter<SignalSampleRecord>(
      control_at(segment_, geometry.sample_ring_offset()),
      slots_at<SignalSampleRecord>(segment_, geometry.sample_ring_offset()),
      geometry.sample_capacity);
  h.writer_heartbeat_ns.store(monotonic_now_ns(), std::memory_order_relaxed);
  h.writer_pid.store(static_cast<std::int32_t>(getpid()), std::memory_order_relaxed);
  // The indices carry on from the previous writer (a reader may be mid-pop); the new epoch tells
  // readers to skip what the previous writer left (release: after the fields above).
  epoch_ = h.epoch.fetch_add(1, std::memory_order_acq_rel) + 1;
}

EventStreamWriter EventStreamWriter::create(const EventStreamOptions& options) {
  check_options(options);
  if (options.access == SegmentAccess::group && options.group.empty()) {
    throw IpcError(describe(options.name) + ": access 'group' needs a group name");
  }
  for (int attempt = 0; attempt < 5; ++attempt) {
    WriterOpen existing = open_for_writing(options.name);
    switch (existing.status) {
      case WriterOpen::Status::absent:
        if (auto created = create_segment(options)) {
          return EventStreamWriter(options.name, std::move(*created), options.geometry);
        }
        continue;  // another writer raced us; look again (and refuse it if it is live)
      case WriterOpen::Status::retry:
        continue;
      case WriterOpen::Status::live_writer:
        // The kernel holds the lock for a live writer only: no PID test (PIDs are reused and
        // mean nothing across PID namespaces).
        throw IpcError(describe(options.name) + " already has a live writer (pid " +
                       std::to_string(existing.pid) + ")");
      case WriterOpen::Status::locked:
        break;
    }
    MappedSegment& segment = *existing.segment;
    const bool initialised = segment.size() >= sizeof(SegmentHeader) &&
                             segment.header().magic.load(std::memory_order_acquire) != 0;
    if (initialised &&
        check_segment_header(segment.header(), segment.size(), options.geometry).empty()) {
      apply_access(segment.fd(), options);
      return EventStreamWriter(options.name, std::move(segment), options.geometry);
    }
    // Uninitialised (a writer died creating it) or incompatible (older build, other capacities),
    // and we hold the writer lock: replace it. Readers still mapping the old one see
    // segment_replaced().
    shm_unlink(options.name.c_str());
  }
  throw IpcError(describe(options.name) + ": could not create the segment (raced 5 times)");
}

void EventStreamWriter::wake_reader_if_waiting() noexcept {
  SegmentHeader& h = segment_.header();
  // seq_cst, after the seq_cst store of the write index (push_event): the writer's half of the
  // handshake in wait_for_event.
  if (h.event_waiter.load(std::memory_order_seq_cst) == 0) return;
  // A new futex value makes a reader that read the old one before sleeping return at once.
  h.event_futex.fetch_add(1, std::memory_order_release);
  futex_wake_one(h.event_futex);
  ++wakeups_;
}

void EventStreamWriter::remove(const std::string& name) noexcept {
  shm_unlink(name.c_str());
}

EventStreamWriter::~EventStreamWriter() {
  if (segment_.bytes() == nullptr) return;  // moved from
  auto& pid = segment_.header().writer_pid;
  std::int32_t self = static_cast<std::int32_t>(getpid());
  pid.compare_exchange_strong(self, 0, std::memory_order_acq_rel);
}

// ---------------------------------------------------------------------------------------------
// Reader

EventStreamReader::EventStreamReader(std::string name, MappedSegment segment,
                                     const SegmentGeometry& geometry)
    : name_(std::move(name)), segment_(std::move(segment)) {
  // As the writer: the reader's own (validated) geometry, not the header a peer may rewrite.
  SegmentHeader& h = segment_.header();
  events_ = SpscRingReader<FeatureEventRecord>(
      control_at(segment_, geometry.event_ring_offset()),
      slots_at<FeatureEventRecord>(segment_, geometry.event_ring_offset()),
      geometry.event_capacity);
  samples_ = SpscRingReader<SignalSampleRecord>(
      control_at(segment_, geometry.sample_ring_offset()),
      slots_at<SignalSampleRecord>(segment_, geometry.sample_ring_offset()),
      geometry.sample_capacity);
  // A reader that died asleep left its flag set (the writer then wakes nobody, harmlessly, on
  // every event); this is the only reader now, and it is awake.
  h.event_waiter.store(0, std::memory_order_relaxed);
  // Start at the current write position (counted as missed, like every resync).
  resync(h.epoch.load(std::memory_order_acquire));
  resyncs_ = 0;
}

std::optional<EventStreamReader> EventStreamReader::try_open(const EventStreamOptions& options) {
  check_options(options);
  std::optional<MappedSegment> segment = open_existing(options.name);
  if (!segment) return std::nullopt;
  const std::string problem =
      check_segment_header(segment->header(), segment->size(), options.geometry);
  if (!problem.empty()) throw IpcError(describe(options.name) + ": " + problem);

  // The reader lock, as the writer's: held while the reader has the segment open, released by
  // the kernel when it dies; the PID in the header is only for messages.
  auto& reader_pid = segment->header().reader_pid;
  if (!try_lock_byte(segment->fd(), kReaderLockByte)) {
    throw IpcError(describe(options.name) + " already has a live reader (pid " +
                   std::to_string(reader_pid.load(std::memory_order_relaxed)) +
                   "); the rings are single-consumer");
  }
  reader_pid.store(static_cast<std::int32_t>(getpid()), std::memory_order_release);
  return EventStreamReader(options.name, std::move(*segment), options.geometry);
}

std::optional<EventStreamReader> EventStreamReader::wait_for(const EventStreamOptions& options,
                                                             std::chrono::nanoseconds timeout,
                                                             std::chrono::nanoseconds poll) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (auto reader = try_open(options)) return reader;
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(poll);
  }
}

EventStreamReader::~EventStreamReader() {
  if (segment_.bytes() == nullptr) return;  // moved from
  auto& pid = segment_.header().reader_pid;
  std::int32_t self = static_cast<std::int32_t>(getpid());
  pid.compare_exchange_strong(self, 0, std::memory_order_acq_rel);
}

void EventStreamReader::resync(std::uint64_t new_epoch) noexcept {
  epoch_ = new_epoch;
  ++resyncs_;
  events_missed_ += events_.resync();
  samples_missed_ += samples_.resync();
}

bool EventStreamReader::wait_for_event(std::chrono::nanoseconds timeout,
                                       std::chrono::nanoseconds spin) noexcept {
  using Clock = std::chrono::steady_clock;
  follow_epoch();
  if (events_.available() > 0) return true;
  const auto start = Clock::now();
  const auto deadline = start + timeout;
  if (spin.count() > 0) {
    const auto spin_end = start + std::min(spin, timeout);
    while (Clock::now() < spin_end) {
      if (events_.available() > 0) return true;
      cpu_relax();
    }
  }
  SegmentHeader& h = segment_.header();
  bool ready = false;
  for (auto now = Clock::now(); now < deadline; now = Clock::now()) {
    // The futex value before the flag: a wake-up between here and the wait changes it, and the
    // wait then returns at once instead of sleeping through the event.
    const std::uint32_t ticket = h.event_futex.load(std::memory_order_acquire);
    // Reader's half of the handshake: flag (seq_cst), then the write index (seq_cst load in
    // available()). Either the writer's push comes first in the single total order and is
    // seen here, or the writer sees the flag after its push and wakes us.
    h.event_waiter.store(1, std::memory_order_seq_cst);
    ready = events_.available() > 0;
    if (ready) break;
    futex_wait_while(h.event_futex, ticket, deadline - now);
    ready = events_.available() > 0;
    if (ready) break;
  }
  h.event_waiter.store(0, std::memory_order_relaxed);
  return ready || events_.available() > 0;
}

WriterState EventStreamReader::writer_state(std::int64_t now_ns,
                                            std::int64_t stale_after_ns) const noexcept {
  const SegmentHeader& h = segment_.header();
  const pid_t pid = h.writer_pid.load(std::memory_order_relaxed);
  if (!byte_locked_by_other(segment_.fd(), kWriterLockByte)) {
    // Nobody holds the writer lock: detached cleanly (PID cleared) or died (PID left behind).
    return pid == 0 ? WriterState::absent : WriterState::dead;
  }
  if (now_ns - h.writer_heartbeat_ns.load(std::memory_order_relaxed) > stale_after_ns) {
    return WriterState::stale;
  }
  return WriterState::alive;
}

bool EventStreamReader::segment_replaced() const noexcept {
  return !still_named(segment_.fd(), name_);
}

}  // namespace teleassist::ipc
