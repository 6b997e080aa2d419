// RtLoop wake-up latency next to cyclictest (rt-tests) in the same run, at the same priority,
// interval and duration (DESIGN §11: latency is reported as a ratio measured in one run, not
// asserted). Usage:
//   bench_rt_runtime [--rounds R] [--seconds N] [--priority P] [--compute-us C] [--cpu K]
//                    [--json FILE]
// With R > 1 the two alternate R times and the median of the per-round p99 ratios is printed,
// so a burst of load on this shared machine does not land on one side only.
// Runs the RtLoop first (a cycle that spins C µs), then `cyclictest -q -m -t 1 -p P -i 1000
// -D N -h 5000 [-a K]`, and prints p50/p99/max of both and the p99 ratio runtime/cyclictest.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "teleassist/rt_core/cycle_statistics.hpp"
#include "teleassist/rt_core/rt_runtime.hpp"

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using namespace teleassist::rt_core;  // NOLINT(google-build-using-namespace): a small program

struct Options {
  int rounds = 1;  // alternate RtLoop and cyclictest this many times (noise hits both alike)
  double seconds = 10.0;
  int priority = 80;
  double compute_us = 0.0;
  int cpu = -1;
  std::string json;
};

std::optional<Options> parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") return std::nullopt;
    if (i + 1 >= argc) return std::nullopt;
    const std::string value = argv[++i];
    if (arg == "--rounds") {
      o.rounds = std::stoi(value);
      if (o.rounds < 1 || o.rounds > 100) return std::nullopt;
    } else if (arg == "--seconds") {
      o.seconds = std::stod(value);
    } else if (arg == "--priority") {
      o.priority = std::stoi(value);
    } else if (arg == "--compute-us") {
      o.compute_us = std::stod(value);
    } else if (arg == "--cpu") {
      o.cpu = std::stoi(value);
    } else if (arg == "--json") {
      o.json = value;
    } else {
      return std::nullopt;
    }
  }
  if (!(o.seconds > 0.0) || o.priority < 1 || o.priority > 99 || !(o.compute_us >= 0.0)) {
    return std::nullopt;
  }
  return o;
}

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct SpinCycle {
  std::int64_t compute_ns = 0;
  void operator()(const CycleTiming& /*timing*/) noexcept {
    if (compute_ns <= 0) return;
    const std::int64_t until = monotonic_ns() + compute_ns;
    while (monotonic_ns() < until) {
    }
  }
};

struct Latency {
  double p50_us = kNaN;
  double p99_us = kNaN;
  double max_us = kNaN;
  std::uint64_t samples = 0;
};

// cyclictest -h prints one line per µs bin ("000042 000017") and "# Max Latencies: 00123",
// "# Histogram Overflows: 00000" summary lines.
std::optional<Latency> run_cyclictest(const Options& o, std::string& error) {
  const std::string command = fmt::format(
      "cyclictest -q -m -t 1 -p {} -i 1000 -D {} -h 5000{} 2>&1", o.priority,
      static_cast<long>(std::ceil(o.seconds)), o.cpu >= 0 ? fmt::format(" -a {}", o.cpu) : "");
  std::fprintf(stderr, "running: %s\n", command.c_str());
  std::FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) {
    error = "popen failed";
    return std::nullopt;
  }
  std::vector<std::uint64_t> bins;
  std::uint64_t overflows = 0;
  std::optional<double> max_us;
  std::string output;
  char line[512];
  while (std::fgets(line, sizeof line, pipe) != nullptr) {
    output += line;
    unsigned long long bin = 0;
    unsigned long long count = 0;
    unsigned long long value = 0;
    if (std::sscanf(line, "# Max Latencies: %llu", &value) == 1) {
      max_us = static_cast<double>(value);
    } else if (std::sscanf(line, "# Histogram Overflows: %llu", &value) == 1) {
      overflows = value;
    } else if (line[0] != '#' && std::sscanf(line, "%llu %llu", &bin, &count) == 2) {
      if (bins.size() <= bin) bins.resize(bin + 1, 0);
      bins[bin] = count;
    }
  }
  const int status = ::pclose(pipe);
  if (status != 0 || bins.empty() || !max_us) {
    error = fmt::format("cyclictest failed (status {}); output:\n{}", status, output);
    return std::nullopt;
  }
  Latency l;
  for (auto c : bins) l.samples += c;
  l.samples += overflows;
  const auto percentile = [&](double q) {
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(l.samples)));
    std::uint64_t cumulative = 0;
    for (std::size_t i = 0; i < bins.size(); ++i) {
      cumulative += bins[i];
      if (cumulative >= rank) return static_cast<double>(i);
    }
    return *max_us;  // in the overflow range: the maximum is the best bound there is
  };
  l.p50_us = percentile(0.5);
  l.p99_us = percentile(0.99);
  l.max_us = *max_us;
  return l;
}

}  // namespace

int main(int argc, char** argv) {
  const auto options = parse(argc, argv);
  if (!options) {
    std::fprintf(stderr,
                 "usage: bench_rt_runtime [--rounds R] [--seconds N] [--priority 1-99] "
                 "[--compute-us C] [--cpu K] [--json FILE]\n");
    return 2;
  }
  const Options& o = *options;
  teleassist::config::RuntimeParameters runtime;
  runtime.priority = o.priority;
  if (o.cpu >= 0) runtime.cpu_affinity = {o.cpu};
  RtProcess process(runtime, RtPolicy::warn);
  std::vector<double> ratios;
  std::printf("%-5s %-12s %10s %10s %10s %10s\n", "round", "wake-up (µs)", "p50", "p99", "max",
              "samples");
  for (int round = 1; round <= o.rounds; ++round) {
    CycleStatistics statistics(1'000'000);
    RtLoopOptions loop_options;
    loop_options.period_ns = 1'000'000;
    loop_options.duration_s = o.seconds;
    loop_options.runtime = runtime;
    loop_options.policy = RtPolicy::warn;
    SpinCycle cycle{static_cast<std::int64_t>(o.compute_us * 1000.0)};
    RtLoop loop(loop_options, statistics);
    std::fprintf(stderr,
                 "round %d/%d: RtLoop %.1f s at 1 kHz, SCHED_FIFO %d, compute %.1f µs, then "
                 "cyclictest %.1f s\n",
                 round, o.rounds, o.seconds, o.priority, o.compute_us, o.seconds);
    const RtSetupReport report = loop.start(cycle, &process);
    loop.wait();
    if (round == 1) std::fprintf(stderr, "RT set-up:\n%s\n", report.describe().c_str());
    const StatisticsSnapshot s = statistics.snapshot();
    if (!o.json.empty() && round == o.rounds) write_statistics_json(s, o.json);

    Latency ours;
    ours.p50_us = static_cast<double>(s.wake_latency.percentile_ns(0.5)) / 1000.0;
    ours.p99_us = static_cast<double>(s.wake_latency.percentile_ns(0.99)) / 1000.0;
    ours.max_us = static_cast<double>(s.wake_latency.max_ns) / 1000.0;
    ours.samples = s.cycles;

    std::string error;
    const auto reference = run_cyclictest(o, error);
    std::printf(
        "%-5d %-12s %10.1f %10.1f %10.1f %10llu   (overruns %llu, compute p99 %.2f µs, "
        "allocations %s)\n",
        round, "RtLoop", ours.p50_us, ours.p99_us, ours.max_us,
        static_cast<unsigned long long>(ours.samples), static_cast<unsigned long long>(s.overruns),
        static_cast<double>(s.compute.percentile_ns(0.99)) / 1000.0,
        s.allocations_after_start ? std::to_string(*s.allocations_after_start).c_str() : "n/a");
    if (!reference) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    std::printf("%-5d %-12s %10.1f %10.1f %10.1f %10llu\n", round, "cyclictest", reference->p50_us,
                reference->p99_us, reference->max_us,
                static_cast<unsigned long long>(reference->samples));
    if (reference->p99_us > 0.0) ratios.push_back(ours.p99_us / reference->p99_us);
    std::fflush(stdout);
  }
  std::sort(ratios.begin(), ratios.end());
  std::printf("p99 ratio RtLoop / cyclictest per round:");
  for (double r : ratios) std::printf(" %.2f", r);
  std::printf("\nmedian p99 ratio: %.2f (cyclictest bins are 1 µs, RtLoop ≤ 1.6 %%)\n",
              ratios.empty() ? kNaN : ratios[ratios.size() / 2]);
  return 0;
}
