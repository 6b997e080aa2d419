// Userspace CAN bus in POSIX shared memory: segment set-up and checks, the broadcast ring.
#include "teleassist/drivers/shm_can_port.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <new>
#include <stdexcept>
#include <thread>

#include "teleassist/drivers/can_bit_timing.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/drivers/shm_can_layout.hpp"
#include "teleassist/ipc/segment_safety.hpp"

namespace teleassist::drivers {

namespace shm_can {

std::size_t segment_bytes(std::size_t ring_frames) noexcept {
  return sizeof(Header) + ring_frames * sizeof(Slot);
}

void validate_header(const void* segment, std::size_t size, std::string_view uri) {
  const auto fail = [&](std::string_view field, const std::string& value,
                        const std::string& expected, std::string_view hint = {}) {
    throw std::runtime_error(fmt::format("{}: bad shared-memory header: {} is {}, expected {}{}",
                                         uri, field, value, expected, hint));
  };
  if (size < sizeof(Header)) {
    fail("segment size", fmt::format("{} bytes", size),
         fmt::format("at least the {}-byte header", sizeof(Header)),
         " (not a teleassist CAN bus segment)");
  }
  const auto* h = static_cast<const Header*>(segment);
  const std::uint64_t magic = h->magic.load(std::memory_order_acquire);
  if (magic != kMagic) {
    fail("magic", fmt::format("{:#018x}", magic), fmt::format("{:#018x} ('TACANBUS')", kMagic),
         " (not a teleassist CAN bus segment)");
  }
  if (h->abi_version != kAbiVersion) {
    fail("abi_version", fmt::format("{}", h->abi_version), fmt::format("{}", kAbiVersion),
         " (written by another teleassist version; stop it and remove the segment)");
  }
  if (h->header_bytes != sizeof(Header)) {
    fail("header_bytes", fmt::format("{}", h->header_bytes), fmt::format("{}", sizeof(Header)));
  }
  if (h->slot_bytes != sizeof(Slot)) {
    fail("slot_bytes", fmt::format("{}", h->slot_bytes), fmt::format("{}", sizeof(Slot)));
  }
  if (h->capacity < 2 || h->capacity > (1U << 20) || (h->capacity & (h->capacity - 1)) != 0) {
    fail("capacity", fmt::format("{}", h->capacity), "a power of two in [2, 1048576]");
  }
  if (h->max_endpoints != ShmCanPort::kMaxEndpoints) {
    fail("max_endpoints", fmt::format("{}", h->max_endpoints),
         fmt::format("{}", ShmCanPort::kMaxEndpoints));
  }
  if (size < segment_bytes(h->capacity)) {
    fail("segment size", fmt::format("{} bytes", size),
         fmt::format("{} bytes for {} slots", segment_bytes(h->capacity), h->capacity));
  }
  if (h->bitrate_bps <= 0) {
    fail("bitrate_bps", fmt::format("{}", h->bitrate_bps), "> 0");
  }
  if (h->data_bitrate_bps < 0) {
    fail("data_bitrate_bps", fmt::format("{}", h->data_bitrate_bps), ">= 0");
  }
  if (h->budget_period_ns < 0) {
    fail("budget_period_ns", fmt::format("{}", h->budget_period_ns), ">= 0");
  }
  if (h->state.load(std::memory_order_relaxed) > static_cast<std::uint32_t>(CanBusState::bus_off)) {
    fail("state", fmt::format("{}", h->state.load(std::memory_order_relaxed)), "0 to 3");
  }
}

}  // namespace shm_can

namespace {

using shm_can::Header;
using shm_can::Slot;

// The frame number a slot's seq names (a published frame or a writing mark), comparable with
// the reserved number s + 1 of a sender; 0 = never written.
std::uint64_t slot_frame(std::uint64_t seq) noexcept {
  return (seq & shm_can::kWriting) != 0 ? (seq & shm_can::kSeqMask) : seq;
}

bool valid_frame(const CanFrame& frame, bool fd) noexcept {
  if (frame.error()) return false;
  if (frame.fd()) {
    if (!fd || frame.remote()) return false;
    const std::uint8_t n = frame.length;
    return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
  }
  return frame.length <= kCanMaxClassicData;
}

CanBusState worse(CanBusState a, CanBusState b) noexcept {
  return static_cast<std::uint8_t>(a) > static_cast<std::uint8_t>(b) ? a : b;
}

std::string errno_text(int e) {
  return fmt::format("{} ({})", std::strerror(e), e);
}

}  // namespace

ShmCanPort::ShmCanPort(std::string_view name, const ShmCanOptions& options, CanClock& clock)
    : uri_(fmt::format("shm:{}", name)), name_(name), options_(options), clock_(&clock) {
  if (name.empty() || name.size() > 200 || name.find('/') != std::string_view::npos) {
    throw std::runtime_error(fmt::format(
        "{}: bad shared-memory bus name: expected 1 to 200 characters without '/'", uri_));
  }
  const std::size_t ring = options.ring_frames;
  if (ring < 2 || ring > (1U << 20) || (ring & (ring - 1)) != 0) {
    throw std::runtime_error(
        fmt::format("{}: ring_frames is {}, expected a power of two in [2, 1048576]", uri_, ring));
  }
  if (options.bus.bitrate_bps <= 0 || options.bus.budget_period_ns < 0 ||
      options.bus.data_bitrate_bps < 0 || options.bus.rx_queue_frames == 0 ||
      options.bus.tx_queue_frames == 0) {
    throw std::runtime_error(
        fmt::format("{}: bad bus options: expected bitrate_bps > 0, data_bitrate_bps >= 0, "
                    "budget_period_ns >= 0 and queue lengths >= 1",
                    uri_));
  }
  const std::string path = "/" + name_;
  bool created = false;
  int fd = ::shm_open(path.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
  if (fd >= 0) {
    created = true;
    if (::ftruncate(fd, static_cast<off_t>(shm_can::segment_bytes(ring))) != 0) {
      const int e = errno;
      ::close(fd);
      ::shm_unlink(path.c_str());
      throw std::runtime_error(
          fmt::format("{}: ftruncate of /dev/shm{} failed: {}", uri_, path, errno_text(e)));
    }
  } else if (errno == EEXIST) {
    fd = ::shm_open(path.c_str(), O_RDWR, 0600);
  }
  if (fd < 0) {
    throw std::runtime_error(
        fmt::format("{}: shm_open(\"{}\") failed: {}", uri_, path, errno_text(errno)));
  }
  struct stat st {};
  if (!created) {
    // Another local user may have pre-created the name to inject frames (TPDOs the drivers
    // would act on): attach only to a segment of this user that nobody else may open.
    if (::fstat(fd, &st) != 0) {
      const int e = errno;
      ::close(fd);
      throw std::runtime_error(
          fmt::format("{}: fstat of /dev/shm{} failed: {}", uri_, path, errno_text(e)));
    }
    if (st.st_uid != ::geteuid() || (st.st_mode & 077) != 0) {
      ::close(fd);
      throw std::runtime_error(fmt::format(
          "{}: /dev/shm{} is owned by uid {} with mode {:04o}; expected uid {} (this user) and "
          "mode 0600 (no group or other access): another user could inject frames; remove it "
          "and let teleassist create it",
          uri_, path, st.st_uid, st.st_mode & 07777, ::geteuid()));
    }
    // The creator may still be sizing and initialising the segment: wait for it (non-RT).
    for (int i = 0; i < 200; ++i) {
      if (::fstat(fd, &st) == 0 && static_cast<std::size_t>(st.st_size) >= sizeof(Header)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  } else {
    ::fstat(fd, &st);
  }
  map_bytes_ = static_cast<std::size_t>(st.st_size);
  if (map_bytes_ == 0) {
    ::close(fd);
    shm_can::validate_header(nullptr, 0, uri_);
  }
  map_ = ::mmap(nullptr, map_bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  const int map_errno = errno;
  if (map_ == MAP_FAILED) {
    ::close(fd);
    map_ = nullptr;
    throw std::runtime_error(
        fmt::format("{}: mmap of {} bytes failed: {}", uri_, map_bytes_, errno_text(map_errno)));
  }
  fd_ = fd;
  // A peer that truncates the segment must not kill this process with SIGBUS.
  guard_slot_ = ipc::guard_mapping(map_, map_bytes_);
  header_ = static_cast<Header*>(map_);
  try {
    if (created) {
      header_ = new (map_) Header();
      header_->abi_version = shm_can::kAbiVersion;
      header_->header_bytes = sizeof(Header);
      header_->slot_bytes = sizeof(Slot);
      header_->capacity = static_cast<std::uint32_t>(ring);
      header_->max_endpoints = kMaxEndpoints;
      header_->creator_pid = ::getpid();
      header_->bitrate_bps = options.bus.bitrate_bps;
      header_->data_bitrate_bps = options.bus.data_bitrate_bps;
      header_->budget_period_ns = options.bus.budget_period_ns;
      auto* slots = reinterpret_cast<Slot*>(static_cast<char*>(map_) + sizeof(Header));
      for (std::size_t i = 0; i < ring; ++i) new (&slots[i]) Slot();
      header_->magic.store(shm_can::kMagic, std::memory_order_release);
    } else {
      for (int i = 0; i < 200 && header_->magic.load(std::memory_order_acquire) == 0; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    shm_can::validate_header(map_, map_bytes_, uri_);
    const auto mismatch = [&](std::string_view field, std::int64_t segment, std::int64_t ours) {
      if (segment != ours) {
        throw std::runtime_error(fmt::format(
            "{}: the bus exists with {} = {}, this endpoint is configured with {} (every "
            "endpoint of a bus needs the same bus parameters)",
            uri_, field, segment, ours));
      }
    };
    mismatch("bitrate_bps", header_->bitrate_bps, options.bus.bitrate_bps);
    mismatch("data_bitrate_bps", header_->data_bitrate_bps, options.bus.data_bitrate_bps);
    mismatch("budget_period_ns", header_->budget_period_ns, options.bus.budget_period_ns);
  } catch (...) {
    ipc::unguard_mapping(guard_slot_);
    ::munmap(map_, map_bytes_);
    ::close(fd_);
    map_ = nullptr;
    throw;
  }
  slots_ = reinterpret_cast<Slot*>(static_cast<char*>(map_) + sizeof(Header));
  mask_ = header_->capacity - 1U;

  // Attach: the first entry whose lock is free — never used, detached, or left by a process
  // that died (the kernel released its lock; its PID may have been reused since, which a PID
  // test would take for alive).
  const std::int32_t me = ::getpid();
  bool attached = false;
  for (std::size_t i = 0; i < kMaxEndpoints && !attached; ++i) {
    if (!ipc::try_lock_byte(fd_, static_cast<off_t>(i))) continue;
    shm_can::Endpoint& e = header_->endpoints[i];
    e.generation.fetch_add(1, std::memory_order_acq_rel);
    e.reserving.store(0, std::memory_order_relaxed);
    e.heartbeat_ns.store(clock_->now_ns(), std::memory_order_relaxed);
    e.pid.store(me, std::memory_order_release);
    index_ = i;
    attached = true;
  }
  if (!attached) {
    ipc::unguard_mapping(guard_slot_);
    ::munmap(map_, map_bytes_);
    ::close(fd_);
    map_ = nullptr;
    throw std::runtime_error(
        fmt::format("{}: all {} endpoints of the bus are in use by live "
                    "processes",
                    uri_, kMaxEndpoints));
  }
  // A new endpoint hears what is sent from now on (like a socket bound now).
  cursor_ = header_->head.load(std::memory_order_acquire);
  own_delayed_.assign(options.bus.tx_queue_frames, 0);
}

ShmCanPort::~ShmCanPort() {
  if (map_ == nullptr) return;
  header_->endpoints[index_].pid.store(0, std::memory_order_release);
  ipc::unguard_mapping(guard_slot_);
  ::munmap(map_, map_bytes_);
  ::close(fd_);  // releases the endpoint's lock
}

std::uint64_t ShmCanPort::segment_faults() const noexcept {
  return ipc::mapping_faults(guard_slot_);
}

bool ShmCanPort::endpoint_alive(std::size_t index) const noexcept {
  return index == index_ || ipc::byte_locked_by_other(fd_, static_cast<off_t>(index));
}

bool ShmCanPort::remove(std::string_view name) {
  // Appended, not "/" + std::string(name): GCC 12 at -O3 reports a false -Wrestrict in the
  // inlined operator+ of a literal and a temporary string (GCC bug 105329).
  std::string path(1, '/');
  path.append(name);
  return ::shm_unlink(path.c_str()) == 0;
}

bool ShmCanPort::fd_enabled() const noexcept {
  // The bus parameters are this endpoint's own copy (equal to the header's, checked at attach):
  // a peer that rewrites or truncates the header cannot make the send path divide by zero.
  return options_.bus.data_bitrate_bps > 0;
}

CanBusState ShmCanPort::state() const noexcept {
  const auto bus = static_cast<CanBusState>(header_->state.load(std::memory_order_acquire));
  return worse(bus, decoded_);
}

bool ShmCanPort::set_filters(std::span<const CanFilter> filters, std::uint32_t error_mask) {
  filters_.assign(filters, error_mask);
  return true;
}

std::int64_t ShmCanPort::wire_time_ns() const noexcept {
  return header_->wire_time_ns.load(std::memory_order_relaxed);
}

std::uint64_t ShmCanPort::bus_tx_delayed() const noexcept {
  return header_->tx_delayed.load(std::memory_order_relaxed);
}

std::vector<ShmCanEndpointInfo> ShmCanPort::endpoints() const {
  std::vector<ShmCanEndpointInfo> out;
  for (std::size_t i = 0; i < kMaxEndpoints; ++i) {
    const shm_can::Endpoint& e = header_->endpoints[i];
    const std::int32_t pid = e.pid.load(std::memory_order_acquire);
    if (pid == 0) continue;
    out.push_back({i, pid, endpoint_alive(i), e.heartbeat_ns.load(std::memory_order_relaxed)});
  }
  return out;
}

bool ShmCanPort::publish(const CanFrame& frame, std::uint64_t meta, std::int64_t visible_ns,
                         std::int64_t now) noexcept {
  // `reserving` is up from before the reservation until the slot is marked (see receive()).
  shm_can::Endpoint& self = header_->endpoints[index_];
  std::atomic<std::uint32_t>& reserving = self.reserving;
  reserving.store(1, std::memory_order_seq_cst);
  const std::uint64_t s = header_->head.fetch_add(1, std::memory_order_seq_cst);
  Slot& slot = slots_[s & mask_];
  const std::uint64_t generation =
      self.generation.load(std::memory_order_relaxed) & shm_can::kGenerationMask;
  const std::uint64_t mark = shm_can::kWriting | (generation << shm_can::kGenerationShift) |
                             (static_cast<std::uint64_t>(index_) << shm_can::kWriterShift) |
                             ((s + 1) & shm_can::kSeqMask);
  // Claim the slot with compare-and-swap, only over an older frame. A sender stalled for a lap
  // between its fetch_add and here (SIGSTOP, or ~100 ms at the hard-drive frame rate) finds a
  // newer frame or a newer sender's mark in the slot and abandons its frame instead of
  // overwriting the newer one under a reader.
  std::uint64_t current = slot.seq.load(std::memory_order_acquire);
  for (;;) {
    if (slot_frame(current) >= ((s + 1) & shm_can::kSeqMask)) {
      reserving.store(0, std::memory_order_release);
      ++tx_lapped_;
      return false;
    }
    if (slot.seq.compare_exchange_weak(current, mark, std::memory_order_seq_cst,
                                       std::memory_order_acquire)) {
      break;
    }
  }
  reserving.store(0, std::memory_order_release);
  // Seqlock write: mark, payload, publish. The payload stores are release stores, so a reader
  // that sees any of them (acquire) also sees the mark and detects the overwrite; no fences
  // (ThreadSanitizer does not model them). On x86-64 all of these are plain moves.
  std::uint64_t words[shm_can::kFrameWords];
  std::memcpy(words, &frame, sizeof(frame));
  for (std::size_t i = 0; i < shm_can::kFrameWords; ++i) {
    slot.words[i].store(words[i], std::memory_order_release);
  }
  slot.meta.store(meta, std::memory_order_release);
  slot.sent_ns.store(now, std::memory_order_release);
  slot.visible_ns.store(visible_ns, std::memory_order_release);
  // Publish only if the mark is still ours (a newer lap may have claimed the slot meanwhile).
  std::uint64_t expected = mark;
  if (!slot.seq.compare_exchange_strong(expected, s + 1, std::memory_order_release,
                                        std::memory_order_relaxed)) {
    ++tx_lapped_;
    return false;
  }
  return true;
}

CanIo ShmCanPort::send(const CanFrame& frame) noexcept {
  if (!valid_frame(frame, fd_enabled())) return CanIo::invalid;
  if (state() == CanBusState::bus_off) return CanIo::bus_off;
  const std::int64_t now = clock_->now_ns();
  header_->endpoints[index_].heartbeat_ns.store(now, std::memory_order_relaxed);
  while (own_count_ > 0 && own_delayed_[own_head_] <= now) {
    own_head_ = (own_head_ + 1) % own_delayed_.size();
    --own_count_;
  }
  const std::int64_t wire =
      can_wire_time_ns(can_frame_bits(frame), options_.bus.bitrate_bps,
                       options_.bus.data_bitrate_bps);  // own copy, see fd_enabled()
  const std::int64_t period = options_.bus.budget_period_ns;
  std::int64_t visible = now;
  bool delayed = false;
  if (period > 0) {
    std::int64_t position = header_->position_ns.load(std::memory_order_relaxed);
    CanBudgetPlacement place;
    do {
      place = can_budget_place(position, now, period, wire);
      if (place.delayed && own_count_ == own_delayed_.size()) {
        ++counters_.tx_busy;
        return CanIo::busy;
      }
    } while (!header_->position_ns.compare_exchange_weak(position, place.end_ns,
                                                         std::memory_order_relaxed));
    visible = place.visible_ns;
    delayed = place.delayed;
  }
  if (!publish(frame, index_, visible, now)) return CanIo::busy;  // lapped: counted, abandoned
  header_->wire_time_ns.fetch_add(wire, std::memory_order_relaxed);
  ++counters_.tx_frames;
  if (delayed) {
    header_->tx_delayed.fetch_add(1, std::memory_order_relaxed);
    ++counters_.tx_delayed;
    own_delayed_[(own_head_ + own_count_) % own_delayed_.size()] = visible;
    ++own_count_;
  }
  return CanIo::ok;
}

void ShmCanPort::inject_error_frame(const CanFrame& frame) noexcept {
  CanFrame f = frame;
  f.id |= kCanErrFlag;
  const std::int64_t now = clock_->now_ns();
  (void)publish(f, index_ | shm_can::kToAll, now, now);
}

void ShmCanPort::set_bus_state(CanBusState state) noexcept {
  const std::int64_t now = clock_->now_ns();
  if (state == CanBusState::bus_off) {
    header_->bus_off_ns.store(now, std::memory_order_release);
    header_->position_ns.store(0, std::memory_order_relaxed);
  }
  header_->state.store(static_cast<std::uint32_t>(state), std::memory_order_release);
  (void)publish(make_can_state_frame(state), index_ | shm_can::kToAll, now, now);
}

bool ShmCanPort::live_reserver() const noexcept {
  for (std::size_t i = 0; i < kMaxEndpoints; ++i) {
    const shm_can::Endpoint& e = header_->endpoints[i];
    if (e.reserving.load(std::memory_order_seq_cst) == 0) continue;
    if (endpoint_alive(i)) return true;
  }
  return false;
}

bool ShmCanPort::writer_dead(std::uint64_t marker) const noexcept {
  const auto writer =
      static_cast<std::size_t>((marker >> shm_can::kWriterShift) & shm_can::kWriterMask);
  if (writer >= kMaxEndpoints) return true;
  // The entry changed hands since the mark was written: its writer is gone, whoever holds the
  // entry now (the generation is bumped at every attach).
  const std::uint64_t generation = (marker >> shm_can::kGenerationShift) & shm_can::kGenerationMask;
  const std::uint64_t current =
      header_->endpoints[writer].generation.load(std::memory_order_acquire) &
      shm_can::kGenerationMask;
  if (generation != current) return true;
  return !endpoint_alive(writer);
}

CanIo ShmCanPort::receive(CanFrame& frame) noexcept {
  const std::int64_t now = clock_->now_ns();
  header_->endpoints[index_].heartbeat_ns.store(now, std::memory_order_relaxed);
  const std::uint64_t capacity = mask_ + 1;
  const std::uint64_t rx_bound =
      options_.bus.rx_queue_frames < capacity ? options_.bus.rx_queue_frames : capacity;
  for (;;) {
    const std::uint64_t head = header_->head.load(std::memory_order_seq_cst);
    if (cursor_ >= head) return CanIo::empty;
    if (head - cursor_ > rx_bound) {
      // Queue overflow: the oldest frames are lost (see docs/can.md: ring order, oldest first).
      const std::uint64_t skip_to = head - rx_bound;
      const std::uint64_t lost = skip_to - cursor_;
      counters_.rx_dropped += lost;
      if (head - cursor_ > capacity) counters_.rx_overruns += (head - capacity) - cursor_;
      cursor_ = skip_to;
      stall_since_ns_ = -1;
    }
    Slot& slot = slots_[cursor_ & mask_];
    const std::uint64_t expected = cursor_ + 1;
    const std::uint64_t s1 = slot.seq.load(std::memory_order_acquire);
    if (s1 != expected) {
      const bool writing = (s1 & shm_can::kWriting) != 0;
      const std::uint64_t s_seq = writing ? (s1 & shm_can::kSeqMask) : s1;
      const bool ours = writing ? s_seq == (expected & shm_can::kSeqMask) : s1 < expected;
      if (!ours && (writing || s1 > expected)) {
        // Overwritten by a later lap while we were behind.
        ++counters_.rx_dropped;
        ++counters_.rx_overruns;
        ++cursor_;
        continue;
      }
      // Reserved but not (completely) written yet: wait for a live writer, skip a dead one.
      // Without the writing mark the reserver is one of the endpoints whose `reserving` flag
      // is up (set before its fetch_add on head); if no live endpoint has it up, the reserver
      // died between fetch_add and marking.
      if (!writing && !live_reserver()) {
        if (slot.seq.load(std::memory_order_acquire) != s1) continue;  // it just arrived
        ++counters_.rx_dropped;
        ++cursor_;
        stall_since_ns_ = -1;
        continue;
      }
      if (writing && writer_dead(s1)) {
        ++counters_.rx_dropped;
        ++cursor_;
        stall_since_ns_ = -1;
        continue;
      }
      if (stall_since_ns_ < 0) stall_since_ns_ = now;
      if (now - stall_since_ns_ > options_.stall_timeout_ns) {
        ++counters_.rx_dropped;
        ++cursor_;
        stall_since_ns_ = -1;
        continue;
      }
      return CanIo::empty;
    }
    stall_since_ns_ = -1;
    std::uint64_t words[shm_can::kFrameWords];
    for (std::size_t i = 0; i < shm_can::kFrameWords; ++i) {
      words[i] = slot.words[i].load(std::memory_order_acquire);
    }
    const std::uint64_t meta = slot.meta.load(std::memory_order_acquire);
    const std::int64_t sent = slot.sent_ns.load(std::memory_order_acquire);
    const std::int64_t visible = slot.visible_ns.load(std::memory_order_acquire);
    // The acquire loads keep this re-check after them (seqlock read).
    if (slot.seq.load(std::memory_order_relaxed) != s1) continue;  // torn: re-examine
    if (visible > now) return CanIo::empty;  // delayed by the budget; later frames wait too
    ++cursor_;
    const std::int64_t bus_off = header_->bus_off_ns.load(std::memory_order_acquire);
    if (bus_off >= 0 && sent <= bus_off && visible > bus_off) continue;  // flushed by bus-off
    const bool to_all = (meta & shm_can::kToAll) != 0;
    if (!to_all && (meta & 0xFF) == index_ && !options_.endpoint.receive_own) continue;
    CanFrame f;
    std::memcpy(&f, words, sizeof(f));
    if (!filters_.accepts(f)) continue;
    f.timestamp_ns = visible;
    if (f.error()) {
      apply_can_error_frame(f, decoded_, counters_);
      continue;
    }
    frame = f;
    ++counters_.rx_frames;
    return CanIo::ok;
  }
}

}  // namespace teleassist::drivers
