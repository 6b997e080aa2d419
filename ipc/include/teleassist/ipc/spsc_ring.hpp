#pragma once
// Single-producer single-consumer ring over caller-provided memory (a shared-memory segment or
// a heap block), in the style of rigtorp/SPSCQueue [DESIGN §6].
//
// Protocol. `write` and `read` are free-running 64-bit counters (they never wrap in practice:
// 2^64 records at 1 MHz is 584 000 years); slot = counter & (capacity − 1). Each index has one
// owner that stores it; the other side only loads it:
//   writer: fills slot[write], then write.store(release)  — publishes the record;
//   reader: load write (acquire) → the record is visible; copies it, then read.store(release)
//           — hands the slot back; the writer's acquire load of `read` orders its next overwrite
//           of that slot after the reader's copy.
// Nothing stronger than acquire/release is needed because each index has a single writer. Each
// side caches the opposite index and reloads it only when the ring looks full (writer) or empty
// (reader), so in steady state a push or pop touches no cache line the other side writes.
// The writer never waits: when the ring is full the record is dropped and `dropped` counted.
// The writer keeps its own index (and drop count) locally and only stores them: in shared memory
// the reader's process can write anything into the control block, and a writer that re-read its
// index from there could be steered. Slots are always written at index & mask of the writer's
// own capacity, so no value a peer stores can move a write outside the ring.

#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>

namespace teleassist::ipc {

inline constexpr std::size_t kCacheLineBytes = 64;

// The indices of one ring, each on its own cache line (no false sharing between the sides).
struct RingControl {
  alignas(kCacheLineBytes) std::atomic<std::uint64_t> write{0};
  std::atomic<std::uint64_t> dropped{0};  // written by the writer only, next to its index
  alignas(kCacheLineBytes) std::atomic<std::uint64_t> read{0};
  char pad[kCacheLineBytes - sizeof(std::atomic<std::uint64_t>)] = {};
};
static_assert(sizeof(RingControl) == 2 * kCacheLineBytes);
static_assert(std::atomic<std::uint64_t>::is_always_lock_free,
              "ring indices in shared memory must be lock-free atomics");

[[nodiscard]] constexpr bool is_power_of_two(std::uint64_t n) noexcept {
  return n != 0 && (n & (n - 1)) == 0;
}

// Producer side. RT-safe: push is noexcept, allocation-free and never blocks.
template <class T>
class SpscRingWriter {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  SpscRingWriter() noexcept = default;
  // `capacity` must be a power of two (checked by whoever lays out the memory).
  // The indices carry on from what the control block holds (a restarted writer continues
  // where the previous one stopped; a reader may be mid-pop).
  SpscRingWriter(RingControl* control, T* slots, std::uint64_t capacity) noexcept
      : control_(control), slots_(slots), mask_(capacity - 1) {
    write_ = control_->write.load(std::memory_order_relaxed);
    dropped_ = control_->dropped.load(std::memory_order_relaxed);
    read_cache_ = control_->read.load(std::memory_order_acquire);
  }

  // Copies `record` into the ring; false (and one more drop counted) when the ring is full.
  // `publish` orders the store of the write index: release is all the ring needs; seq_cst (on
  // x86-64 one xchg instead of a mov) lets a caller follow it with a seq_cst load of a waiter
  // flag, the writer's half of a Dekker-style handshake with a sleeping reader
  // (EventStreamWriter::push_event).
  bool push(const T& record, std::memory_order publish = std::memory_order_release) noexcept {
    if (write_ - read_cache_ > mask_) {
      read_cache_ = control_->read.load(std::memory_order_acquire);
      if (write_ - read_cache_ > mask_) {
        control_->dropped.store(++dropped_, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[write_ & mask_] = record;
    control_->write.store(++write_, publish);
    return true;
  }

  [[nodiscard]] std::uint64_t capacity() const noexcept { return mask_ + 1; }
  [[nodiscard]] std::uint64_t written() const noexcept { return write_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  RingControl* control_ = nullptr;
  T* slots_ = nullptr;
  std::uint64_t mask_ = 0;
  std::uint64_t write_ = 0;    // own index, never re-read from the control block
  std::uint64_t dropped_ = 0;  // own count
  std::uint64_t read_cache_ = 0;
};

// Consumer side. pop is noexcept, allocation-free and never blocks.
template <class T>
class SpscRingReader {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  SpscRingReader() noexcept = default;
  SpscRingReader(RingControl* control, const T* slots, std::uint64_t capacity) noexcept
      : control_(control), slots_(slots), mask_(capacity - 1) {
    write_cache_ = control_->write.load(std::memory_order_acquire);
  }

  // Copies the oldest record into `out`; false when the ring is empty.
  bool pop(T& out) noexcept {
    const std::uint64_t r = control_->read.load(std::memory_order_relaxed);  // own index
    if (r == write_cache_) {
      write_cache_ = control_->write.load(std::memory_order_acquire);
      if (r == write_cache_) return false;
    }
    out = slots_[r & mask_];
    control_->read.store(r + 1, std::memory_order_release);
    return true;
  }

  // Skips everything unread: the read index jumps to the current write position. Returns the
  // number of records skipped (for a restarted reader, what it missed while it was away).
  std::uint64_t resync() noexcept {
    const std::uint64_t r = control_->read.load(std::memory_order_relaxed);
    write_cache_ = control_->write.load(std::memory_order_acquire);
    control_->read.store(write_cache_, std::memory_order_release);
    return write_cache_ - r;
  }

  // Records waiting (a snapshot; the writer may add more at any time). A seq_cst load (a plain
  // mov on x86-64): the reader's half of the handshake with a writer that checks a waiter flag.
  [[nodiscard]] std::uint64_t available() const noexcept {
    return control_->write.load(std::memory_order_seq_cst) -
           control_->read.load(std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint64_t capacity() const noexcept { return mask_ + 1; }
  [[nodiscard]] std::uint64_t dropped_by_writer() const noexcept {
    return control_->dropped.load(std::memory_order_relaxed);
  }

 private:
  RingControl* control_ = nullptr;
  const T* slots_ = nullptr;
  std::uint64_t mask_ = 0;
  std::uint64_t write_cache_ = 0;
};

// An in-process ring (threads of one process, tests, benchmarks): owns the control block and
// the slots, allocated once at construction.
template <class T>
class SpscRing {
 public:
  explicit SpscRing(std::uint64_t capacity)
      : capacity_(std::bit_ceil(capacity < 2 ? 2 : capacity)) {
    slots_ = new T[capacity_]();
  }
  ~SpscRing() { delete[] slots_; }
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;
  SpscRing(SpscRing&&) = delete;
  SpscRing& operator=(SpscRing&&) = delete;

  [[nodiscard]] SpscRingWriter<T> writer() noexcept { return {&control_, slots_, capacity_}; }
  [[nodiscard]] SpscRingReader<T> reader() noexcept { return {&control_, slots_, capacity_}; }
  [[nodiscard]] std::uint64_t capacity() const noexcept { return capacity_; }

 private:
  RingControl control_;
  std::uint64_t capacity_;
  T* slots_;
};

}  // namespace teleassist::ipc
