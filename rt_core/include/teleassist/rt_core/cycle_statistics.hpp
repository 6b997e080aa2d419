#pragma once
// Cycle statistics of the RT loop [DESIGN §4]: wake-up latency and compute time histograms,
// overruns, allocations and page faults after start. The RT thread records one sample per
// cycle without allocating or locking; any other thread copies a consistent snapshot through a
// seqlock (the writer never waits; a reader retries while a cycle is being recorded).
// How to read the numbers: docs/realtime.md.

#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace teleassist::rt_core {

// Log-linear bins over nanoseconds (the layout of HdrHistogram with 64 sub-buckets): values
// below 128 ns get one bin each, above that every octave [2^k, 2^(k+1)) is split into 64 equal
// bins, so a bin is never wider than 1/64 (1.6 %) of its lower edge. Values ≥ 2^32 ns (4.3 s)
// go to one overflow bin; the exact maximum is kept separately.
struct HistogramLayout {
  static constexpr unsigned kSubBucketBits = 6;
  static constexpr std::uint64_t kSubBuckets = std::uint64_t{1} << kSubBucketBits;  // 64
  static constexpr std::uint64_t kExact = 2 * kSubBuckets;                          // 128
  static constexpr unsigned kTopBit = 32;
  static constexpr std::size_t kBins =
      static_cast<std::size_t>(kExact + (kTopBit - kSubBucketBits - 1) * kSubBuckets + 1);
  static constexpr std::size_t kOverflowBin = kBins - 1;

  [[nodiscard]] static constexpr std::size_t index(std::uint64_t ns) noexcept {
    if (ns < kExact) return static_cast<std::size_t>(ns);
    const auto k = static_cast<unsigned>(std::bit_width(ns)) - 1U;  // ≥ kSubBucketBits + 1
    if (k >= kTopBit) return kOverflowBin;
    const unsigned shift = k - kSubBucketBits;
    const std::uint64_t sub = (ns >> shift) - kSubBuckets;  // [0, 64)
    return static_cast<std::size_t>(kExact + (k - kSubBucketBits - 1) * kSubBuckets + sub);
  }
  // Smallest value of bin i.
  [[nodiscard]] static constexpr std::uint64_t lower(std::size_t i) noexcept {
    if (i < kExact) return i;
    if (i >= kOverflowBin) return std::uint64_t{1} << kTopBit;
    const std::uint64_t j = i - kExact;
    const auto k = static_cast<unsigned>(j / kSubBuckets) + kSubBucketBits + 1U;
    return (kSubBuckets + j % kSubBuckets) << (k - kSubBucketBits);
  }
  // Largest value of bin i (inclusive); the overflow bin has no bound.
  [[nodiscard]] static constexpr std::uint64_t upper(std::size_t i) noexcept {
    if (i < kExact) return i;
    if (i >= kOverflowBin) return UINT64_MAX;
    return lower(i + 1) - 1;
  }
};

// A plain copy of one histogram (non-RT side).
struct HistogramSnapshot {
  std::array<std::uint64_t, HistogramLayout::kBins> counts{};
  std::uint64_t count = 0;
  std::uint64_t min_ns = 0;  // exact; 0 when empty
  std::uint64_t max_ns = 0;  // exact; 0 when empty
  std::uint64_t sum_ns = 0;

  // Nearest-rank percentile, q in [0, 1]: the upper edge of the bin holding the
  // ⌈q·count⌉-th smallest sample, clamped to [min_ns, max_ns]. So it is never below the true
  // percentile and at most one bin width (≤ 1.6 %) above it; q = 1 gives the exact maximum.
  [[nodiscard]] std::uint64_t percentile_ns(double q) const noexcept;
  [[nodiscard]] double mean_ns() const noexcept;
};

struct StatisticsSnapshot {
  std::int64_t period_ns = 0;
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;         // cycles that ended after the next planned wake-up
  std::uint64_t skipped_periods = 0;  // period slots dropped when re-basing after overruns
  std::uint32_t max_consecutive_overruns = 0;
  std::uint64_t overrun_limit_events = 0;  // times the consecutive-overrun limit was reached
  // Allocations made by the RT thread after the loop started (inside cycles, including the
  // statistics recording); nullopt when no counting allocator is linked (allocation_hook.hpp).
  std::optional<std::uint64_t> allocations_after_start;
  // Minor + major page faults of the whole process since the loop started (getrusage
  // RUSAGE_SELF, read by the snapshotting thread); nullopt before the loop started.
  std::optional<std::uint64_t> page_faults_after_start;
  // Minor + major page faults of the RT thread itself during the loop (RUSAGE_THREAD, read by
  // the RT thread before the first and after the last cycle); nullopt while it runs.
  std::optional<std::uint64_t> rt_thread_page_faults_after_start;
  HistogramSnapshot wake_latency;  // actual wake − planned wake
  HistogramSnapshot compute;       // cycle callable + statistics bookkeeping, wake to end
};

// One cycle's measurement, as the RT loop records it.
struct CycleSample {
  std::int64_t wake_latency_ns = 0;  // negative values are recorded as 0
  std::int64_t compute_ns = 0;
  bool overrun = false;
  std::uint64_t skipped_periods = 0;
  std::uint32_t consecutive_overruns = 0;
  bool overrun_limit_reached = false;  // the limit was reached in this cycle (edge)
  std::uint64_t allocations_after_start = 0;
};

// A histogram with one writer thread (add: RT-safe, relaxed atomics) and any number of readers
// (copy_to). Inside CycleStatistics a seqlock makes the copy consistent; used alone (e.g. the
// event-to-label latency of teleassist-rt) a copy taken while the writer adds may be off by the
// one sample being added, which is fine for a report.
struct LiveHistogram {
  std::array<std::atomic<std::uint64_t>, HistogramLayout::kBins> counts{};
  std::atomic<std::uint64_t> count{0};
  std::atomic<std::uint64_t> min_ns{0};
  std::atomic<std::uint64_t> max_ns{0};
  std::atomic<std::uint64_t> sum_ns{0};
  void add(std::uint64_t ns) noexcept;
  void copy_to(HistogramSnapshot& out) const noexcept;
};

class CycleStatistics {
 public:
  explicit CycleStatistics(std::int64_t period_ns) noexcept;
  CycleStatistics(const CycleStatistics&) = delete;
  CycleStatistics& operator=(const CycleStatistics&) = delete;
  CycleStatistics(CycleStatistics&&) = delete;
  CycleStatistics& operator=(CycleStatistics&&) = delete;
  ~CycleStatistics() = default;

  // RT-safe, single writer (the RT thread). record() = begin_record() + finish_record(
  // sample.compute_ns). The RT loop uses the two halves so that the compute time it records
  // includes the bookkeeping of begin_record() (everything but the compute histogram's own add).
  void record(const CycleSample& sample) noexcept;
  void begin_record(const CycleSample& sample) noexcept;  // sample.compute_ns is ignored
  void finish_record(std::int64_t compute_ns) noexcept;

  // Called by the RT thread right before the first / after the last cycle (not in a cycle).
  void mark_started(std::uint64_t process_page_faults, bool allocation_counting) noexcept;
  // `allocations_after_start`: the RT thread's count after the last cycle (also counts what the
  // last record() allocated); nullopt without a counting allocator.
  void mark_finished(std::uint64_t rt_thread_page_faults,
                     std::optional<std::uint64_t> allocations_after_start = std::nullopt) noexcept;

  // Any thread (non-RT: reads getrusage). Never blocks the writer.
  void snapshot(StatisticsSnapshot& out) const;
  [[nodiscard]] StatisticsSnapshot snapshot() const;

  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }

  // Lock-free, one caller (the status publisher): the largest wake-up latency recorded since the
  // previous call (RtStatus::max_wakeup_latency_ns), 0 when no cycle was recorded since. Each
  // call starts a new window, which the RT thread opens at its next record().
  [[nodiscard]] std::int64_t take_window_max_wake_latency_ns() noexcept;

 private:
  std::int64_t period_ns_;
  std::atomic<std::uint64_t> sequence_{0};  // odd while the writer updates
  std::atomic<std::uint64_t> cycles_{0};
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::uint64_t> skipped_{0};
  std::atomic<std::uint32_t> max_consecutive_{0};
  std::atomic<std::uint64_t> limit_events_{0};
  std::atomic<std::uint64_t> allocations_{0};
  LiveHistogram wake_;
  LiveHistogram compute_;
  // The wake-up latency window: the reader bumps window_requested_; the RT thread, seeing it,
  // acknowledges it in window_opened_ and restarts window_max_wake_ from its current sample.
  std::atomic<std::uint64_t> window_requested_{0};
  std::atomic<std::uint64_t> window_opened_{0};
  std::atomic<std::uint64_t> window_max_wake_{0};
  // Written outside the cycles.
  std::atomic<bool> started_{false};
  std::atomic<bool> allocation_counting_{false};
  std::atomic<std::uint64_t> process_faults_at_start_{0};
  std::atomic<bool> finished_{false};
  std::atomic<std::uint64_t> rt_thread_faults_{0};
  std::atomic<std::uint64_t> final_allocations_{0};
};

// Minor + major page faults (getrusage); RUSAGE_SELF or RUSAGE_THREAD of the caller.
[[nodiscard]] std::uint64_t process_page_faults() noexcept;
[[nodiscard]] std::uint64_t thread_page_faults() noexcept;

// Non-RT: writes the snapshot as JSON to `path` atomically (temporary file in the same
// directory, then rename). Keys: docs/realtime.md. Throws std::runtime_error on I/O failure.
void write_statistics_json(const StatisticsSnapshot& snapshot, const std::filesystem::path& path);
// The non-empty bins of a histogram as a JSON array of [lower_us, upper_us, count] (inclusive
// edges; the overflow bin's upper edge is the exact maximum), for plots of the distribution.
[[nodiscard]] std::string histogram_bins_json(const HistogramSnapshot& histogram);
// The JSON text written by write_statistics_json.
[[nodiscard]] std::string statistics_json(const StatisticsSnapshot& snapshot);

}  // namespace teleassist::rt_core
