// Cycle statistics [DESIGN §4]: seqlock-published histograms and counters (docs/realtime.md).
#include "teleassist/rt_core/cycle_statistics.hpp"

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <system_error>

namespace teleassist::rt_core {

namespace {

// The writer is the only thread that stores these, so a load + store is an increment. Release
// stores: inside the seqlock they keep every data store after the odd sequence store (a reader
// that sees a new value also sees the odd sequence), without a fence, which ThreadSanitizer does
// not model (-Wtsan). On x86-64 a release store is a plain move.
void bump(std::atomic<std::uint64_t>& a, std::uint64_t by = 1) noexcept {
  a.store(a.load(std::memory_order_relaxed) + by, std::memory_order_release);
}

std::uint64_t faults(int who) noexcept {
  rusage usage{};
  if (::getrusage(who, &usage) != 0) return 0;
  return static_cast<std::uint64_t>(usage.ru_minflt) + static_cast<std::uint64_t>(usage.ru_majflt);
}

}  // namespace

std::uint64_t process_page_faults() noexcept {
  return faults(RUSAGE_SELF);
}
std::uint64_t thread_page_faults() noexcept {
  return faults(RUSAGE_THREAD);
}

std::uint64_t HistogramSnapshot::percentile_ns(double q) const noexcept {
  if (count == 0) return 0;
  if (!(q > 0.0)) return min_ns;
  if (q >= 1.0) return max_ns;
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count))));
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    cumulative += counts[i];
    if (cumulative >= rank) {
      return std::clamp(HistogramLayout::upper(i), min_ns, max_ns);
    }
  }
  return max_ns;
}

double HistogramSnapshot::mean_ns() const noexcept {
  return count == 0 ? 0.0 : static_cast<double>(sum_ns) / static_cast<double>(count);
}

void LiveHistogram::add(std::uint64_t ns) noexcept {
  bump(counts[HistogramLayout::index(ns)]);
  const std::uint64_t n = count.load(std::memory_order_relaxed);
  if (n == 0 || ns < min_ns.load(std::memory_order_relaxed)) {
    min_ns.store(ns, std::memory_order_release);
  }
  if (ns > max_ns.load(std::memory_order_relaxed)) max_ns.store(ns, std::memory_order_release);
  count.store(n + 1, std::memory_order_release);
  bump(sum_ns, ns);
}

void LiveHistogram::copy_to(HistogramSnapshot& out) const noexcept {
  // Acquire loads: inside the seqlock they keep the sequence re-check after every data load.
  for (std::size_t i = 0; i < counts.size(); ++i) {
    out.counts[i] = counts[i].load(std::memory_order_acquire);
  }
  out.count = count.load(std::memory_order_acquire);
  out.min_ns = min_ns.load(std::memory_order_acquire);
  out.max_ns = max_ns.load(std::memory_order_acquire);
  out.sum_ns = sum_ns.load(std::memory_order_acquire);
}

CycleStatistics::CycleStatistics(std::int64_t period_ns) noexcept : period_ns_(period_ns) {}

void CycleStatistics::begin_record(const CycleSample& sample) noexcept {
  // Seqlock writer: odd sequence while the fields change; every data store is a release store
  // (bump), so no fence is needed (Boehm, "Can seqlocks get along with programming language
  // memory models?", 2012, §5: release stores / acquire loads instead of fences).
  const std::uint64_t seq = sequence_.load(std::memory_order_relaxed);
  sequence_.store(seq + 1, std::memory_order_relaxed);

  bump(cycles_);
  if (sample.overrun) bump(overruns_);
  if (sample.skipped_periods > 0) bump(skipped_, sample.skipped_periods);
  if (sample.consecutive_overruns > max_consecutive_.load(std::memory_order_relaxed)) {
    max_consecutive_.store(sample.consecutive_overruns, std::memory_order_release);
  }
  if (sample.overrun_limit_reached) bump(limit_events_);
  allocations_.store(sample.allocations_after_start, std::memory_order_release);
  const auto wake_ns =
      static_cast<std::uint64_t>(std::max<std::int64_t>(0, sample.wake_latency_ns));
  wake_.add(wake_ns);
  const std::uint64_t requested = window_requested_.load(std::memory_order_acquire);
  const bool new_window = requested != window_opened_.load(std::memory_order_relaxed);
  if (new_window || wake_ns > window_max_wake_.load(std::memory_order_relaxed)) {
    window_max_wake_.store(wake_ns, std::memory_order_release);
  }
  // After the maximum: a reader that sees the window opened sees this window's maximum.
  if (new_window) window_opened_.store(requested, std::memory_order_release);
}

std::int64_t CycleStatistics::take_window_max_wake_latency_ns() noexcept {
  const std::uint64_t requested = window_requested_.load(std::memory_order_relaxed);
  // Acquire: the maximum read below is at least as new as the window the RT thread opened.
  const bool recorded_since = window_opened_.load(std::memory_order_acquire) == requested;
  const std::uint64_t window_max = window_max_wake_.load(std::memory_order_acquire);
  window_requested_.store(requested + 1, std::memory_order_release);
  return recorded_since ? static_cast<std::int64_t>(window_max) : 0;
}

void CycleStatistics::finish_record(std::int64_t compute_ns) noexcept {
  compute_.add(static_cast<std::uint64_t>(std::max<std::int64_t>(0, compute_ns)));
  sequence_.store(sequence_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
}

void CycleStatistics::record(const CycleSample& sample) noexcept {
  begin_record(sample);
  finish_record(sample.compute_ns);
}

void CycleStatistics::mark_started(std::uint64_t process_page_faults,
                                   bool allocation_counting) noexcept {
  process_faults_at_start_.store(process_page_faults, std::memory_order_relaxed);
  allocation_counting_.store(allocation_counting, std::memory_order_relaxed);
  started_.store(true, std::memory_order_release);
}

void CycleStatistics::mark_finished(std::uint64_t rt_thread_page_faults,
                                    std::optional<std::uint64_t> allocations_after_start) noexcept {
  rt_thread_faults_.store(rt_thread_page_faults, std::memory_order_relaxed);
  // The RT thread's count after the last cycle: includes what the last record() allocated.
  if (allocations_after_start) {
    final_allocations_.store(*allocations_after_start, std::memory_order_relaxed);
  }
  finished_.store(true, std::memory_order_release);
}

void CycleStatistics::snapshot(StatisticsSnapshot& out) const {
  out.period_ns = period_ns_;
  std::uint64_t allocations = 0;
  for (;;) {
    const std::uint64_t before = sequence_.load(std::memory_order_acquire);
    if ((before & 1U) != 0) continue;  // a cycle is being recorded (takes well under 1 µs)
    out.cycles = cycles_.load(std::memory_order_relaxed);
    out.overruns = overruns_.load(std::memory_order_relaxed);
    out.skipped_periods = skipped_.load(std::memory_order_relaxed);
    out.max_consecutive_overruns = max_consecutive_.load(std::memory_order_relaxed);
    out.overrun_limit_events = limit_events_.load(std::memory_order_relaxed);
    allocations = allocations_.load(std::memory_order_relaxed);
    wake_.copy_to(out.wake_latency);
    compute_.copy_to(out.compute);
    // The acquire loads above keep this re-check after them (no fence: -Wtsan).
    if (sequence_.load(std::memory_order_relaxed) == before) break;
  }
  const bool started = started_.load(std::memory_order_acquire);
  out.allocations_after_start.reset();
  if (started && allocation_counting_.load(std::memory_order_relaxed)) {
    out.allocations_after_start = allocations;
  }
  out.page_faults_after_start.reset();
  if (started) {
    out.page_faults_after_start =
        process_page_faults() - process_faults_at_start_.load(std::memory_order_relaxed);
  }
  out.rt_thread_page_faults_after_start.reset();
  if (finished_.load(std::memory_order_acquire)) {
    out.rt_thread_page_faults_after_start = rt_thread_faults_.load(std::memory_order_relaxed);
    if (out.allocations_after_start) {
      out.allocations_after_start = std::max(*out.allocations_after_start,
                                             final_allocations_.load(std::memory_order_relaxed));
    }
  }
}

StatisticsSnapshot CycleStatistics::snapshot() const {
  StatisticsSnapshot out;
  snapshot(out);
  return out;
}

// ---------------------------------------------------------------------------------------------
// JSON

namespace {

std::string errno_message(int error) {
  return std::error_code(error, std::generic_category()).message();
}

std::string optional_count(const std::optional<std::uint64_t>& v) {
  return v ? fmt::format("{}", *v) : std::string("null");
}

std::string microseconds(std::uint64_t ns) {
  return fmt::format("{}", static_cast<double>(ns) / 1000.0);
}

std::string histogram_json(const HistogramSnapshot& h) {
  return fmt::format(
      "{{\"p50\": {}, \"p99\": {}, \"p999\": {}, \"max\": {}, \"min\": {}, \"mean\": {}, "
      "\"samples\": {}, \"bins\": {}}}",
      microseconds(h.percentile_ns(0.5)), microseconds(h.percentile_ns(0.99)),
      microseconds(h.percentile_ns(0.999)), microseconds(h.max_ns), microseconds(h.min_ns),
      h.mean_ns() / 1000.0, h.count, histogram_bins_json(h));
}

}  // namespace

std::string histogram_bins_json(const HistogramSnapshot& h) {
  std::string out = "[";
  for (std::size_t i = 0; i < h.counts.size(); ++i) {
    if (h.counts[i] == 0) continue;
    // The overflow bin has no upper edge: the exact maximum stands in for it.
    const std::uint64_t upper =
        i == HistogramLayout::kOverflowBin ? h.max_ns : HistogramLayout::upper(i);
    out += fmt::format("{}[{}, {}, {}]", out.size() > 1 ? ", " : "",
                       microseconds(HistogramLayout::lower(i)), microseconds(upper), h.counts[i]);
  }
  return out + "]";
}

std::string statistics_json(const StatisticsSnapshot& s) {
  std::string out = "{\n";
  out += fmt::format("  \"period_us\": {},\n", static_cast<double>(s.period_ns) / 1000.0);
  out += fmt::format("  \"cycles\": {},\n", s.cycles);
  out += fmt::format("  \"overruns\": {},\n", s.overruns);
  out += fmt::format("  \"skipped_periods\": {},\n", s.skipped_periods);
  out += fmt::format("  \"max_consecutive_overruns\": {},\n", s.max_consecutive_overruns);
  out += fmt::format("  \"overrun_limit_events\": {},\n", s.overrun_limit_events);
  out += fmt::format("  \"allocations_after_start\": {},\n",
                     optional_count(s.allocations_after_start));
  out += fmt::format("  \"page_faults_after_start\": {},\n",
                     optional_count(s.page_faults_after_start));
  out += fmt::format("  \"rt_thread_page_faults_after_start\": {},\n",
                     optional_count(s.rt_thread_page_faults_after_start));
  out += fmt::format("  \"histogram_relative_resolution\": {},\n",
                     1.0 / static_cast<double>(HistogramLayout::kSubBuckets));
  out += fmt::format("  \"wake_latency_us\": {},\n", histogram_json(s.wake_latency));
  out += fmt::format("  \"compute_us\": {}\n", histogram_json(s.compute));
  out += "}\n";
  return out;
}

void write_statistics_json(const StatisticsSnapshot& snapshot, const std::filesystem::path& path) {
  const std::string text = statistics_json(snapshot);
  std::filesystem::path tmp = path;
  tmp += fmt::format(".tmp.{}", ::getpid());
  std::FILE* file = std::fopen(tmp.c_str(), "wb");
  if (file == nullptr) {
    throw std::runtime_error(
        fmt::format("cannot write statistics to {}: {}", tmp.string(), errno_message(errno)));
  }
  const bool written = std::fwrite(text.data(), 1, text.size(), file) == text.size() &&
                       std::fflush(file) == 0 && ::fsync(::fileno(file)) == 0;
  const int error = errno;
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed) {
    std::remove(tmp.c_str());
    throw std::runtime_error(fmt::format("cannot write statistics to {}: {}", tmp.string(),
                                         errno_message(written ? errno : error)));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error(
        fmt::format("cannot rename {} to {}: {}", tmp.string(), path.string(), ec.message()));
  }
}

}  // namespace teleassist::rt_core
