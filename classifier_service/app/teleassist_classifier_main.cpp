// teleassist-classifier — the classifier process [DESIGN §7, §10]: reads the RT process's event
// stream (shared memory), answers every feature event with a TaskLabel on
// rt/teleassist/task_label and publishes adapted thresholds on rt/teleassist/thresholds.
// Exit codes: 0 success (also after SIGINT/SIGTERM), 2 bad input (arguments, configuration,
// model file, alphabet mismatch), 1 any other failure. docs/classifier_service.md.

#include <fmt/format.h>
#include <sched.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>
#include <vector>

#include "teleassist/classifier_service/classifier_service.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/config/error.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/config/program_main.hpp"
#include "teleassist/ipc/dds.hpp"
#include "teleassist/ipc/dds_event_stream.hpp"
#include "teleassist/ipc/event_stream.hpp"
#include "teleassist/ipc/from_config.hpp"

namespace {

namespace cls = teleassist::classifier;
namespace ipc = teleassist::ipc;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int /*signal*/) {
  g_stop.store(true, std::memory_order_relaxed);
}

struct BadInput : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// classify_us in 1 µs bins up to 100 ms (fixed memory however long the run), plus the exact max.
class LatencyHistogram {
 public:
  void add(double us) {
    max_ = std::max(max_, us);
    const auto bin = static_cast<std::size_t>(std::clamp(us, 0.0, double{kBins - 1}));
    ++bins_[bin];
    ++count_;
  }
  [[nodiscard]] double quantile(double q) const {
    if (count_ == 0) return 0.0;
    const auto target = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
      seen += bins_[b];
      if (seen >= std::max<std::uint64_t>(target, 1)) return std::min(double(b) + 1.0, max_);
    }
    return max_;
  }
  [[nodiscard]] double max() const { return max_; }

 private:
  static constexpr std::size_t kBins = 100'000;
  std::vector<std::uint64_t> bins_ = std::vector<std::uint64_t>(kBins, 0);
  std::uint64_t count_ = 0;
  double max_ = 0.0;
};

// DESIGN §7: below the RT loop. SCHED_FIFO at the configured priority (SCHED_OTHER for 0);
// not being permitted (no CAP_SYS_NICE / rtprio limit) is a warning: the classifier still
// works, only with worse latency.
void apply_scheduling(const teleassist::config::ClassifierProcessParameters& p) {
  sched_param sp{};
  sp.sched_priority = p.priority;
  const int policy = p.priority > 0 ? SCHED_FIFO : SCHED_OTHER;
  if (::sched_setscheduler(0, policy, &sp) != 0) {
    std::cerr << fmt::format(
        "teleassist-classifier: warning: cannot set {} priority {} ({}); running with the "
        "default scheduling\n",
        policy == SCHED_FIFO ? "SCHED_FIFO" : "SCHED_OTHER", p.priority, std::strerror(errno));
  }
  if (!p.cpu_affinity.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int cpu : p.cpu_affinity) CPU_SET(static_cast<std::size_t>(cpu), &set);
    if (::sched_setaffinity(0, sizeof(set), &set) != 0) {
      std::cerr << fmt::format(
          "teleassist-classifier: warning: cannot pin to CPUs ({}): {}; running unpinned\n",
          fmt::join(p.cpu_affinity, ", "), std::strerror(errno));
    }
  }
}

struct Options {
  std::string config;
  std::string models;
  double duration_s = 0.0;
  std::string stats_json;
};

int run(const Options& opt) {
  const auto cfg = teleassist::config::load_configuration(opt.config);
  const cls::ModelSet models = cls::read_model_file(opt.models);
  if (const auto problem = cls::check_alphabet(cfg.recognition.features, models);
      !problem.empty()) {
    throw BadInput(fmt::format("{}: {} (config {})", opt.models, problem, opt.config));
  }
  const std::uint64_t instance = cls::make_classifier_instance();
  std::optional<cls::ClassifierService> service;
  try {
    service.emplace(models.classifiers, cls::service_options(cfg.recognition, models, instance));
  } catch (const std::invalid_argument& e) {
    throw BadInput(fmt::format("{}: {} (recognition.classifier.mode: {})", opt.models, e.what(),
                               cfg.recognition.classifier.mode == cls::ClassifierMode::pooled
                                   ? "pooled"
                                   : "per_assistance"));
  }

  apply_scheduling(cfg.ipc.classifier);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  ::sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);

  const auto profile =
      cfg.ipc.dds.profile.empty() ? ipc::dds::default_profile() : cfg.ipc.dds.profile;
  ipc::dds::Domain domain(static_cast<std::uint32_t>(cfg.ipc.dds.domain_id), profile);
  ipc::dds::Participant participant(domain);
  ipc::dds::Writer<ipc::TaskLabel> label_writer(participant);
  ipc::dds::Writer<ipc::ThresholdUpdate> threshold_writer(participant);

  const ipc::EventStreamOptions stream = ipc::event_stream_options(cfg.ipc.event_stream);
  // transport dds (remote classifier, docs/ipc.md): the events come over DDS, not the segment.
  const bool remote_stream =
      cfg.ipc.event_stream.transport == teleassist::config::EventStreamTransport::dds;
  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  const auto start = Clock::now();
  const auto deadline = opt.duration_s > 0.0
                            ? start + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(opt.duration_s))
                            : Clock::time_point::max();
  std::cerr << fmt::format(
      "teleassist-classifier: instance {:016x}, waiting for {}\n", instance,
      remote_stream ? std::string(ipc::dds::kFeatureEventsTopic) + " (DDS)" : stream.name);

  std::optional<ipc::EventStreamReader> reader;
  std::uint64_t epoch = 0;
  std::uint64_t skipped_closed = 0;  // events skipped at attach/resync by earlier readers
  std::uint64_t labels_published = 0;
  std::uint64_t updates_published = 0;
  LatencyHistogram latency;
  auto next_status = start + std::chrono::seconds(1);
  std::string writer_state = "absent";

  std::optional<ipc::dds::RemoteEventStreamReader> remote;
  if (remote_stream) {
    remote.emplace(participant);
    // No segment to attach to: publish the thresholds now (transient-local, so an RT process
    // that starts later gets them at once); its feature extraction waits for them.
    if (auto update = service->threshold_update(ipc::monotonic_now_ns())) {
      threshold_writer.write(*update);
      ++updates_published;
    }
  }
  while (remote && !g_stop.load(std::memory_order_relaxed) && Clock::now() < deadline) {
    remote->wait(std::chrono::milliseconds(100));
    ipc::FeatureEventRecord event;
    for (int i = 0; i < 256 && remote->pop_event(event); ++i) {
      const auto popped = Clock::now();
      if (remote->epoch() != epoch) {  // a new RT run: its symbols start afresh
        epoch = remote->epoch();
        service->writer_restarted(epoch);
        std::cerr << fmt::format("teleassist-classifier: following the RT run {:016x} on {}\n",
                                 epoch, ipc::dds::kFeatureEventsTopic);
      }
      if (auto label = service->on_event(event, ipc::monotonic_now_ns())) {
        label_writer.write(*label);
        ++labels_published;
        latency.add(std::chrono::duration<double, std::micro>(Clock::now() - popped).count());
      }
    }
    ipc::SignalSampleRecord sample;
    for (int i = 0; i < 4096 && remote->pop_sample(sample); ++i) {
      if (auto update = service->on_sample(sample, ipc::monotonic_now_ns())) {
        threshold_writer.write(*update);
        ++updates_published;
      }
    }
    writer_state = remote->matched_writers() > 0 ? "alive" : "absent";
    if (terminal && Clock::now() >= next_status) {
      next_status += std::chrono::seconds(1);
      const auto& s = service->stats();
      std::cerr << fmt::format(
          "\rteleassist-classifier: events {} labels {} gaps {} thresholds {} writer {}   ",
          s.events, labels_published, s.events_missed, updates_published, writer_state);
    }
  }
  while (!remote && !g_stop.load(std::memory_order_relaxed) && Clock::now() < deadline) {
    if (!reader) {
      reader = ipc::EventStreamReader::try_open(stream);  // IpcError (mismatch) → exit 1
      if (!reader) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        continue;
      }
      epoch = reader->epoch();
      service->writer_restarted(epoch);
      std::cerr << fmt::format("teleassist-classifier: attached to {} (epoch {})\n", stream.name,
                               epoch);
      // The RT side extracts no features before its first thresholds (transient-local topic).
      if (auto update = service->threshold_update(ipc::monotonic_now_ns())) {
        threshold_writer.write(*update);
        ++updates_published;
      }
    }
    bool busy = false;
    ipc::FeatureEventRecord event;
    for (int i = 0; i < 256 && reader->pop_event(event); ++i) {
      busy = true;
      const auto popped = Clock::now();
      if (reader->epoch() != epoch) {  // the RT process restarted: its symbols start afresh
        epoch = reader->epoch();
        service->writer_restarted(epoch);
      }
      if (auto label = service->on_event(event, ipc::monotonic_now_ns())) {
        label_writer.write(*label);
        ++labels_published;
        latency.add(std::chrono::duration<double, std::micro>(Clock::now() - popped).count());
      }
    }
    ipc::SignalSampleRecord sample;
    for (int i = 0; i < 4096 && reader->pop_sample(sample); ++i) {
      busy = true;
      if (auto update = service->on_sample(sample, ipc::monotonic_now_ns())) {
        threshold_writer.write(*update);
        ++updates_published;
      }
    }
    if (!busy) {
      const auto state = reader->writer_state(ipc::monotonic_now_ns(), 1'000'000'000);
      writer_state = std::string(ipc::to_string(state));
      if (reader->segment_replaced()) {
        // A writer with another geometry recreated the segment: reopen it.
        skipped_closed += reader->events_missed();
        reader.reset();
        continue;
      }
      // absent/dead/stale: nothing to do but wait; a new writer bumps the epoch and the next
      // pop follows it.
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    if (terminal && Clock::now() >= next_status) {
      next_status += std::chrono::seconds(1);
      const auto& s = service->stats();
      std::cerr << fmt::format(
          "\rteleassist-classifier: events {} labels {} gaps {} thresholds {} writer {}   ",
          s.events, labels_published, s.events_missed, updates_published, writer_state);
    }
  }
  if (terminal) std::cerr << '\n';

  const auto& s = service->stats();
  const std::uint64_t skipped = skipped_closed + (reader ? reader->events_missed() : 0);
  std::cerr << fmt::format(
      "teleassist-classifier: {} events, {} labels, {} missed (gaps), {} skipped at attach or "
      "restart, {} threshold updates\n",
      s.events, labels_published, s.events_missed, skipped, updates_published);
  if (!opt.stats_json.empty()) {
    std::ofstream out(opt.stats_json);
    out << fmt::format(
        "{{\n  \"classifier_instance\": {},\n  \"events_received\": {},\n"
        "  \"events_missed\": {},\n  \"events_skipped\": {},\n  \"events_unclassified\": {},\n"
        "  \"writer_restarts\": {},\n  \"labels_published\": {},\n  \"samples_received\": {},\n"
        "  \"threshold_updates\": {},\n"
        "  \"classify_us\": {{\"p50\": {:.3f}, \"p99\": {:.3f}, \"max\": {:.3f}}},\n"
        "  \"event_stream_transport\": \"{}\",\n  \"samples_missed\": {}\n}}\n",
        instance, s.events, s.events_missed, skipped, s.unclassified, s.writer_restarts,
        labels_published, s.samples, updates_published, latency.quantile(0.5),
        latency.quantile(0.99), latency.max(),
        teleassist::config::to_string(cfg.ipc.event_stream.transport),
        remote ? remote->samples_missed() : 0);
    if (!out) {
      throw std::runtime_error("cannot write " + opt.stats_json);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "teleassist-classifier: the task classifier process. Reads the RT process's feature "
      "events, publishes a TaskLabel per event and adapted feature thresholds over DDS."};
  Options opt;
  app.add_option("--config", opt.config, "configuration file (YAML)")->required();
  app.add_option("--models", opt.models, "model file (teleassist-models/1)")->required();
  app.add_option("--duration", opt.duration_s, "stop after S seconds (default: until a signal)")
      ->check(CLI::PositiveNumber);
  app.add_option("--stats-json", opt.stats_json, "write run statistics (JSON) here at exit");
  return teleassist::config::run_program("teleassist-classifier", app, argc, argv,
                                         [&] { return run(opt); });
}
