#pragma once
// The time base of the userspace CAN buses. The bit-time budget, RX timestamps and delayed
// delivery all read one CanClock, so the same bus runs against the real CLOCK_MONOTONIC (HIL,
// `teleassist-rt`) or against a ManualCanClock that a lock-step simulation advances by exactly
// one period per step — deterministic and as fast as the CPU allows.

#include <time.h>

#include <atomic>
#include <cstdint>

namespace teleassist::drivers {

class CanClock {
 public:
  CanClock() = default;
  CanClock(const CanClock&) = delete;
  CanClock& operator=(const CanClock&) = delete;
  CanClock(CanClock&&) = delete;
  CanClock& operator=(CanClock&&) = delete;
  virtual ~CanClock() = default;
  // RT-safe. Nanoseconds on a monotonic time line (CLOCK_MONOTONIC or simulation time).
  [[nodiscard]] virtual std::int64_t now_ns() const noexcept = 0;
};

[[nodiscard]] inline std::int64_t monotonic_now_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

class MonotonicCanClock final : public CanClock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return monotonic_now_ns(); }
};

// The process-wide CLOCK_MONOTONIC clock (what buses use unless given another one).
[[nodiscard]] inline CanClock& monotonic_can_clock() noexcept {
  static MonotonicCanClock clock;
  return clock;
}

// Time that moves only when told to. Readable from any thread; set/advance from one.
class ManualCanClock final : public CanClock {
 public:
  explicit ManualCanClock(std::int64_t start_ns = 0) noexcept : now_(start_ns) {}
  [[nodiscard]] std::int64_t now_ns() const noexcept override {
    return now_.load(std::memory_order_acquire);
  }
  void set_ns(std::int64_t t) noexcept { now_.store(t, std::memory_order_release); }
  void advance_ns(std::int64_t dt) noexcept { now_.fetch_add(dt, std::memory_order_acq_rel); }

 private:
  std::atomic<std::int64_t> now_;
};

}  // namespace teleassist::drivers
