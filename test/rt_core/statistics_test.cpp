// CycleStatistics: histogram layout and percentiles on known data, allocation-free recording,
// consistent snapshots while the RT side writes, and the JSON file read back with yaml-cpp.
#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <random>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "teleassist/rt_core/cycle_statistics.hpp"

namespace teleassist::rt_core {
namespace {

using L = HistogramLayout;

TEST(StatisticsHistogram, BinsAreContiguousAndNarrow) {
  for (std::size_t i = 0; i + 1 < L::kBins; ++i) {
    ASSERT_LE(L::lower(i), L::upper(i)) << i;
    ASSERT_EQ(L::upper(i) + 1, L::lower(i + 1)) << i;
    ASSERT_EQ(L::index(L::lower(i)), i);
    ASSERT_EQ(L::index(L::upper(i)), i);
    // Bin width ≤ lower edge / 64 above the exact range.
    if (i >= L::kExact) {
      ASSERT_LE(static_cast<double>(L::upper(i) - L::lower(i) + 1),
                static_cast<double>(L::lower(i)) / 64.0 + 1e-9)
          << i;
    }
  }
  EXPECT_EQ(L::index(0), 0U);
  EXPECT_EQ(L::index(127), 127U);
  EXPECT_EQ(L::index(std::uint64_t{1} << 32), L::kOverflowBin);
  EXPECT_EQ(L::index(UINT64_MAX), L::kOverflowBin);
  EXPECT_EQ(L::upper(L::kOverflowBin - 1), (std::uint64_t{1} << 32) - 1);
}

StatisticsSnapshot record_all(const std::vector<std::int64_t>& latencies) {
  CycleStatistics stats(1'000'000);
  for (auto v : latencies) {
    CycleSample sample;
    sample.wake_latency_ns = v;
    sample.compute_ns = v / 2;
    stats.record(sample);
  }
  return stats.snapshot();
}

// Exact nearest-rank percentile of the data.
std::uint64_t nearest_rank(std::vector<std::int64_t> v, double q) {
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return static_cast<std::uint64_t>(v[std::max<std::size_t>(rank, 1) - 1]);
}

TEST(StatisticsHistogram, PercentilesOfKnownData) {
  // 1 µs … 1000 µs in 1 µs steps, shuffled: p50 = 500 µs, p99 = 990 µs, p999 = 999 µs.
  std::vector<std::int64_t> data(1000);
  std::iota(data.begin(), data.end(), 1);
  for (auto& v : data) v *= 1000;
  std::shuffle(data.begin(), data.end(), std::mt19937(7));
  const StatisticsSnapshot s = record_all(data);
  EXPECT_EQ(s.cycles, 1000U);
  EXPECT_EQ(s.wake_latency.count, 1000U);
  EXPECT_EQ(s.wake_latency.min_ns, 1000U);
  EXPECT_EQ(s.wake_latency.max_ns, 1'000'000U);
  EXPECT_EQ(s.wake_latency.percentile_ns(1.0), 1'000'000U);
  EXPECT_DOUBLE_EQ(s.wake_latency.mean_ns(), 500500.0);
  for (double q : {0.5, 0.9, 0.99, 0.999}) {
    const double truth = static_cast<double>(nearest_rank(data, q));
    const double got = static_cast<double>(s.wake_latency.percentile_ns(q));
    EXPECT_GE(got, truth) << q;
    EXPECT_LE(got, truth * (1.0 + 1.0 / 64.0)) << q;
  }
  EXPECT_EQ(nearest_rank(data, 0.5), 500'000U);
  EXPECT_EQ(nearest_rank(data, 0.99), 990'000U);
  EXPECT_EQ(s.compute.max_ns, 500'000U);
}

TEST(StatisticsHistogram, SmallValuesAreExactAndSkewedDataIsRight) {
  // 990 samples of 50 ns and 10 of 5 ms: p50 and p99 are exactly 50 ns, p999 is 5 ms.
  std::vector<std::int64_t> data(990, 50);
  data.insert(data.end(), 10, 5'000'000);
  const StatisticsSnapshot s = record_all(data);
  EXPECT_EQ(s.wake_latency.percentile_ns(0.5), 50U);
  EXPECT_EQ(s.wake_latency.percentile_ns(0.99), 50U);
  EXPECT_EQ(s.wake_latency.percentile_ns(0.999), 5'000'000U);  // clamped to the exact max
  EXPECT_EQ(s.wake_latency.percentile_ns(0.0), 50U);
}

TEST(StatisticsHistogram, OverflowAndNegativeValues) {
  const StatisticsSnapshot s = record_all({-5, 10'000'000'000});
  EXPECT_EQ(s.wake_latency.min_ns, 0U);
  EXPECT_EQ(s.wake_latency.max_ns, 10'000'000'000U);
  EXPECT_EQ(s.wake_latency.counts[L::kOverflowBin], 1U);
  EXPECT_EQ(s.wake_latency.percentile_ns(0.99), 10'000'000'000U);
}

TEST(StatisticsHistogram, EmptySnapshot) {
  CycleStatistics stats(1'000'000);
  const StatisticsSnapshot s = stats.snapshot();
  EXPECT_EQ(s.cycles, 0U);
  EXPECT_EQ(s.wake_latency.percentile_ns(0.99), 0U);
  EXPECT_EQ(s.wake_latency.mean_ns(), 0.0);
  EXPECT_FALSE(s.allocations_after_start.has_value());
  EXPECT_FALSE(s.page_faults_after_start.has_value());
  EXPECT_FALSE(s.rt_thread_page_faults_after_start.has_value());
}

TEST(StatisticsCounters, OverrunsSkipsAndLimitEvents) {
  CycleStatistics stats(1'000'000);
  stats.mark_started(process_page_faults(), true);
  for (std::uint32_t i = 0; i < 10; ++i) {
    CycleSample sample;
    sample.overrun = i >= 3 && i < 8;
    sample.skipped_periods = sample.overrun ? 2 : 0;
    sample.consecutive_overruns = sample.overrun ? i - 2 : 0;
    sample.overrun_limit_reached = i == 6;
    sample.allocations_after_start = 4;
    stats.record(sample);
  }
  stats.mark_finished(3);
  const StatisticsSnapshot s = stats.snapshot();
  EXPECT_EQ(s.overruns, 5U);
  EXPECT_EQ(s.skipped_periods, 10U);
  EXPECT_EQ(s.max_consecutive_overruns, 5U);
  EXPECT_EQ(s.overrun_limit_events, 1U);
  EXPECT_EQ(s.allocations_after_start, 4U);
  EXPECT_TRUE(s.page_faults_after_start.has_value());
  EXPECT_EQ(s.rt_thread_page_faults_after_start, 3U);
}

TEST(StatisticsCounters, AllocationsAreNullWithoutACountingAllocator) {
  CycleStatistics stats(1'000'000);
  stats.mark_started(process_page_faults(), false);
  stats.record({});
  EXPECT_FALSE(stats.snapshot().allocations_after_start.has_value());
}

TEST(StatisticsRecording, AllocatesNothing) {
  CycleStatistics stats(1'000'000);
  std::size_t allocations = 0;
  {
    test::AllocationCounter counter;
    for (std::int64_t i = 0; i < 100000; ++i) {
      CycleSample sample;
      sample.wake_latency_ns = (i * 7919) % 3'000'000;
      sample.compute_ns = (i * 104729) % 2'000'000;
      sample.overrun = i % 1000 == 0;
      stats.record(sample);
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_EQ(stats.snapshot().cycles, 100000U);
}

TEST(StatisticsSnapshot, IsConsistentWhileTheWriterRuns) {
  // Every snapshot must be one state of the writer: as many samples in each histogram as
  // cycles, and the bins must add up — a torn copy would break one of these.
  auto stats = std::make_unique<CycleStatistics>(1'000'000);
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    std::int64_t i = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      CycleSample sample;
      sample.wake_latency_ns = (i * 7919) % 200'000;
      sample.compute_ns = (i * 31) % 50'000;
      stats->record(sample);
      ++i;
    }
  });
  StatisticsSnapshot s;
  std::uint64_t previous = 0;
  int checked = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
  while (std::chrono::steady_clock::now() < until) {
    stats->snapshot(s);
    const auto wake_sum = std::accumulate(s.wake_latency.counts.begin(),
                                          s.wake_latency.counts.end(), std::uint64_t{0});
    const auto compute_sum =
        std::accumulate(s.compute.counts.begin(), s.compute.counts.end(), std::uint64_t{0});
    ASSERT_EQ(s.wake_latency.count, s.cycles);
    ASSERT_EQ(s.compute.count, s.cycles);
    ASSERT_EQ(wake_sum, s.cycles);
    ASSERT_EQ(compute_sum, s.cycles);
    ASSERT_GE(s.cycles, previous);
    previous = s.cycles;
    ++checked;
  }
  stop = true;
  writer.join();
  EXPECT_GT(checked, 10);
  EXPECT_GT(previous, 0U);
}

class StatisticsJson : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("teleassist_statistics_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(StatisticsJson, WrittenAtomicallyWithAllKeys) {
  CycleStatistics stats(1'000'000);
  stats.mark_started(process_page_faults(), true);
  for (std::int64_t i = 1; i <= 2000; ++i) {
    CycleSample sample;
    sample.wake_latency_ns = i * 10;  // 10 ns … 20 µs
    sample.compute_ns = 3000;
    sample.overrun = i == 1000;
    stats.record(sample);
  }
  stats.mark_finished(0);
  const StatisticsSnapshot s = stats.snapshot();
  const auto path = dir_ / "stats.json";
  write_statistics_json(s, path);
  // Only the final file remains (the temporary was renamed).
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1U);

  const YAML::Node json = YAML::LoadFile(path.string());  // JSON is YAML
  EXPECT_EQ(json["cycles"].as<std::uint64_t>(), 2000U);
  EXPECT_EQ(json["overruns"].as<std::uint64_t>(), 1U);
  EXPECT_EQ(json["allocations_after_start"].as<std::uint64_t>(), 0U);
  EXPECT_TRUE(json["page_faults_after_start"].IsScalar());
  EXPECT_EQ(json["rt_thread_page_faults_after_start"].as<std::uint64_t>(), 0U);
  EXPECT_EQ(json["period_us"].as<double>(), 1000.0);
  for (const char* key : {"wake_latency_us", "compute_us"}) {
    const YAML::Node h = json[key];
    ASSERT_TRUE(h.IsMap()) << key;
    for (const char* p : {"p50", "p99", "p999", "max"}) {
      ASSERT_TRUE(h[p].IsScalar()) << key << "." << p;
    }
  }
  EXPECT_DOUBLE_EQ(json["wake_latency_us"]["max"].as<double>(), 20.0);
  EXPECT_DOUBLE_EQ(json["wake_latency_us"]["p50"].as<double>(),
                   static_cast<double>(s.wake_latency.percentile_ns(0.5)) / 1000.0);
  EXPECT_DOUBLE_EQ(json["wake_latency_us"]["p999"].as<double>(),
                   static_cast<double>(s.wake_latency.percentile_ns(0.999)) / 1000.0);
  EXPECT_DOUBLE_EQ(json["compute_us"]["p99"].as<double>(), 3.0);
}

// The timing report (scripts/timing_report.sh) plots the whole distribution, not only the
// percentiles: every histogram carries its non-empty bins as [lower_us, upper_us, count].
TEST_F(StatisticsJson, HistogramsCarryTheirNonEmptyBins) {
  CycleStatistics stats(1'000'000);
  stats.mark_started(0, true);
  for (int i = 0; i < 300; ++i) {
    CycleSample sample;
    sample.wake_latency_ns = i < 200 ? 50 : 250'000;
    sample.compute_ns = 3000;
    stats.record(sample);
  }
  const auto path = dir_ / "bins.json";
  write_statistics_json(stats.snapshot(), path);
  const YAML::Node json = YAML::LoadFile(path.string());
  const YAML::Node bins = json["wake_latency_us"]["bins"];
  ASSERT_TRUE(bins.IsSequence());
  ASSERT_EQ(bins.size(), 2U);
  EXPECT_DOUBLE_EQ(bins[0][0].as<double>(), 0.05);
  EXPECT_DOUBLE_EQ(bins[0][1].as<double>(), 0.05);
  EXPECT_EQ(bins[0][2].as<std::uint64_t>(), 200U);
  EXPECT_LE(bins[1][0].as<double>(), 250.0);
  EXPECT_GE(bins[1][1].as<double>(), 250.0);
  EXPECT_EQ(bins[1][2].as<std::uint64_t>(), 100U);
  EXPECT_EQ(json["compute_us"]["bins"].size(), 1U);
}

TEST_F(StatisticsJson, UnavailableCountersAreNull) {
  CycleStatistics stats(500'000);
  const auto path = dir_ / "empty.json";
  write_statistics_json(stats.snapshot(), path);
  const YAML::Node json = YAML::LoadFile(path.string());
  EXPECT_TRUE(json["allocations_after_start"].IsNull());
  EXPECT_TRUE(json["page_faults_after_start"].IsNull());
  EXPECT_EQ(json["cycles"].as<int>(), 0);
  EXPECT_EQ(json["period_us"].as<double>(), 500.0);
}

TEST_F(StatisticsJson, UnwritableDirectoryIsAnErrorNamingThePath) {
  CycleStatistics stats(1'000'000);
  const auto path = dir_ / "missing" / "stats.json";
  try {
    write_statistics_json(stats.snapshot(), path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir_ / "missing").string()), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace teleassist::rt_core
