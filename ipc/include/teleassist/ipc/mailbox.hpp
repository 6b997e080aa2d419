#pragma once
// Latest-value mailboxes from non-RT threads (DDS subscribers, supervisor) to the RT loop
// [DESIGN §6]. Both keep only the newest value; both sides are noexcept and allocation-free.
//
// SeqlockMailbox<T>: one writer, any number of readers; the writer never waits, a reader that
//   overlaps a write retries a bounded number of times and then reports `busy` (the RT side keeps
//   its previous value). Cheap for the writer, good for values written rarely.
// TripleBuffer<T>: one writer, one reader, wait-free on both sides (no retry, never busy); costs
//   three copies of T. Good for values written often (labels after every event).

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "teleassist/ipc/messages.hpp"

namespace teleassist::ipc {

enum class MailboxRead {
  fresh,  // a value newer than the last one this reader saw
  same,   // the value is the one seen last time (copied again)
  empty,  // nothing was ever written; `out` untouched
  busy,   // (seqlock only) every attempt overlapped a write; `out` untouched
};

// Memory-ordering argument (Boehm, "Can seqlocks get along with programming language memory
// models?", MSPC 2012). The payload is stored as 64-bit words in relaxed-or-stronger atomics so
// that a read racing a write is not a data race (it is detected and discarded instead):
//   writer: seq ← odd (relaxed); every word stored with release; seq ← even (release).
//   reader: s1 ← seq (acquire); every word loaded with acquire; s2 ← seq (relaxed).
// If s1 is even, the acquire on s1 makes the whole write that ended with s1 visible. If any word
// came from a later write, that word's release store follows the later write's odd seq store in
// the writer, and the reader's acquire load of the word makes that seq store visible to the
// s2 load sequenced after it, so s2 ≠ s1 and the copy is discarded. No fences are used (TSan
// models acquire/release on atomics exactly, not standalone fences).
template <class T, int kMaxAttempts = 4>
class SeqlockMailbox {
  static_assert(std::is_trivially_copyable_v<T>);
  static_assert(kMaxAttempts >= 1);
  static constexpr std::size_t kWords = (sizeof(T) + 7) / 8;

 public:
  // Single writer (non-RT or RT): never waits.
  void write(const T& value) noexcept {
    std::array<std::uint64_t, kWords> words{};
    std::memcpy(words.data(), &value, sizeof(T));
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    for (std::size_t i = 0; i < kWords; ++i) data_[i].store(words[i], std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);
  }

  // Reader: at most kMaxAttempts copies, never blocks. `last_seen` (0 initially) is the reader's
  // own record of the version it saw last, so several readers can share one mailbox.
  MailboxRead read(T& out, std::uint64_t& last_seen) const noexcept {
    for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
      const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
      if (s1 == 0) return MailboxRead::empty;
      if ((s1 & 1U) != 0) continue;  // a write is in progress
      std::array<std::uint64_t, kWords> words;
      for (std::size_t i = 0; i < kWords; ++i) words[i] = data_[i].load(std::memory_order_acquire);
      const std::uint64_t s2 = seq_.load(std::memory_order_relaxed);
      if (s1 != s2) continue;  // torn: overlapped a write
      std::memcpy(static_cast<void*>(&out), words.data(), sizeof(T));
      const bool fresh = s1 != last_seen;
      last_seen = s1;
      return fresh ? MailboxRead::fresh : MailboxRead::same;
    }
    return MailboxRead::busy;
  }

  // Number of completed writes.
  [[nodiscard]] std::uint64_t writes() const noexcept {
    return seq_.load(std::memory_order_relaxed) / 2;
  }

 private:
  alignas(64) std::atomic<std::uint64_t> seq_{0};
  alignas(64) std::array<std::atomic<std::uint64_t>, kWords> data_{};
};

// Triple buffer: the writer owns one slot, the reader one, the third sits in the middle with a
// "new" flag. Publishing and taking are one atomic exchange each of the middle's index:
//   writer: fill slot[back]; back ← exchange(middle, back | new, acq_rel)
//   reader: if middle has `new`: front ← exchange(middle, front, acq_rel) & index_mask
// The release half of the writer's exchange publishes the slot it hands over; the acquire half of
// the reader's exchange makes it visible before the reader reads it. The slot the writer gets
// back was released by the reader's exchange (its reads happen-before the writer's refill). A
// slot is only ever touched by the side that holds its index, so the slots need no atomics.
template <class T>
class TripleBuffer {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  // Single writer: wait-free.
  void write(const T& value) noexcept {
    slots_[back_].value = value;
    const auto previous =
        middle_.exchange(static_cast<std::uint8_t>(back_ | kNew), std::memory_order_acq_rel);
    back_ = previous & kIndexMask;
  }

  // Single reader: wait-free. Copies the newest value into `out` (fresh), or the one taken last
  // time (same), or reports empty.
  MailboxRead read(T& out) noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kNew) != 0) {
      const auto previous = middle_.exchange(front_, std::memory_order_acq_rel);
      front_ = previous & kIndexMask;
      has_value_ = true;
      out = slots_[front_].value;
      return MailboxRead::fresh;
    }
    if (!has_value_) return MailboxRead::empty;
    out = slots_[front_].value;
    return MailboxRead::same;
  }

 private:
  static constexpr std::uint8_t kNew = 0x4;
  static constexpr std::uint8_t kIndexMask = 0x3;
  struct alignas(64) Slot {
    T value{};
  };
  std::array<Slot, 3> slots_{};
  alignas(64) std::atomic<std::uint8_t> middle_{1};
  alignas(64) std::uint8_t back_ = 0;   // writer-owned
  alignas(64) std::uint8_t front_ = 2;  // reader-owned
  bool has_value_ = false;              // reader-owned
};

// What the non-RT threads of teleassist-rt hand to the loop (DESIGN §1): the DDS subscriptions
// write, the RT cycle reads. Labels change after every event (wait-free triple buffer); the
// thresholds and the operator's switches with the recovery counter change rarely (seqlock).
struct RtInbox {
  TripleBuffer<TaskLabel> label;
  SeqlockMailbox<ThresholdUpdate> thresholds;
  SeqlockMailbox<OperatorInput> operator_input;
};

}  // namespace teleassist::ipc
