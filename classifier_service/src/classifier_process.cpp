#include "teleassist/classifier_service/classifier_process.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sched.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <stdexcept>

#include "teleassist/classifier_service/classifier_service.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/classifier_service/service_loop.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/ipc/dds.hpp"
#include "teleassist/ipc/dds_event_stream.hpp"
#include "teleassist/ipc/from_config.hpp"

namespace teleassist::classifier {
namespace {

using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int /*signal*/) {
  g_stop.store(true, std::memory_order_relaxed);
}

// The RT process's DDS mirror of its event stream (docs/ipc.md "Remote classifier").
class DdsEventSource final : public EventSource {
 public:
  explicit DdsEventSource(const ipc::dds::Participant& participant) : reader_(participant) {}
  // No segment to attach to: ready at once (the thresholds go out now, transient-local, so an
  // RT process that starts later gets them at once; its feature extraction waits for them).
  bool attach() override { return attached_ = true; }
  [[nodiscard]] bool attached() const override { return attached_; }
  bool pop_event(ipc::FeatureEventRecord& out) override { return reader_.pop_event(out); }
  bool pop_sample(ipc::SignalSampleRecord& out) override { return reader_.pop_sample(out); }
  [[nodiscard]] std::uint64_t epoch() const override { return reader_.epoch(); }
  std::string_view idle() override {
    reader_.wait(std::chrono::milliseconds(100));
    return reader_.matched_writers() > 0 ? "alive" : "absent";
  }
  [[nodiscard]] std::string name() const override {
    return std::string(ipc::dds::kFeatureEventsTopic) + " (DDS)";
  }
  [[nodiscard]] std::uint64_t events_skipped() const override { return 0; }
  [[nodiscard]] std::uint64_t samples_missed() const override { return reader_.samples_missed(); }

 private:
  ipc::dds::RemoteEventStreamReader reader_;
  bool attached_ = false;
};

class DdsOutput final : public ServiceOutput {
 public:
  explicit DdsOutput(const ipc::dds::Participant& participant)
      : labels_(participant), thresholds_(participant) {}
  void publish(const ipc::TaskLabel& label) override { labels_.write(label); }
  void publish(const ipc::ThresholdUpdate& update) override { thresholds_.write(update); }

 private:
  ipc::dds::Writer<ipc::TaskLabel> labels_;
  ipc::dds::Writer<ipc::ThresholdUpdate> thresholds_;
};

// DESIGN §7: below the RT loop. SCHED_FIFO at the configured priority (SCHED_OTHER for 0);
// not being permitted (no CAP_SYS_NICE / rtprio limit) is a warning: the classifier still
// works, only with worse latency.
void apply_scheduling(const config::ClassifierProcessParameters& p) {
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

std::string latency_json(const LatencyHistogram& h) {
  return fmt::format("{{\"p50\": {:.3f}, \"p99\": {:.3f}, \"max\": {:.3f}}}", h.quantile(0.5),
                     h.quantile(0.99), h.max());
}

void write_stats_json(const std::string& file, std::uint64_t instance,
                      const ClassifierServiceStats& s, const ServiceLoopResult& r,
                      const EventSource& source, config::EventStreamTransport transport) {
  std::ofstream out(file);
  out << fmt::format(
      "{{\n  \"classifier_instance\": {},\n  \"events_received\": {},\n"
      "  \"events_missed\": {},\n  \"events_skipped\": {},\n  \"events_unclassified\": {},\n"
      "  \"writer_restarts\": {},\n  \"labels_published\": {},\n  \"samples_received\": {},\n"
      "  \"threshold_updates\": {},\n"
      "  \"classify_us\": {},\n  \"score_us\": {},\n  \"publish_us\": {},\n"
      "  \"event_age_at_pop_us\": {},\n"
      "  \"event_stream_transport\": \"{}\",\n  \"samples_missed\": {}\n}}\n",
      instance, s.events, s.events_missed, source.events_skipped(), s.unclassified,
      s.writer_restarts, r.labels_published, s.samples, r.updates_published,
      latency_json(r.classify_us), latency_json(r.score_us), latency_json(r.publish_us),
      latency_json(r.event_age_at_pop_us), config::to_string(transport), source.samples_missed());
  if (!out) throw std::runtime_error("cannot write " + file);
}

}  // namespace

int run_classifier_process(const ClassifierProcessOptions& opt) {
  // First, so that SIGINT/SIGTERM during the start-up (loading a large model file on a busy
  // machine) ends the run cleanly too: the loop then stops at once and the statistics are
  // written.
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  ::sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
  const auto cfg = config::load_configuration(opt.config_file);
  const ModelSet models = read_model_file(opt.models_file);
  if (const auto problem = check_alphabet(cfg.recognition.features, models); !problem.empty()) {
    throw std::invalid_argument(
        fmt::format("{}: {} (config {})", opt.models_file, problem, opt.config_file));
  }
  const std::uint64_t instance = make_classifier_instance();
  std::optional<ClassifierService> service;
  try {
    service.emplace(models.classifiers, service_options(cfg, models, instance));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format(
        "{}: {} (recognition.classifier.mode: {})", opt.models_file, e.what(),
        cfg.recognition.classifier.mode == ClassifierMode::pooled ? "pooled" : "per_assistance"));
  }

  apply_scheduling(cfg.ipc.classifier);

  const auto profile =
      cfg.ipc.dds.profile.empty() ? ipc::dds::default_profile() : cfg.ipc.dds.profile;
  ipc::dds::Domain domain(static_cast<std::uint32_t>(cfg.ipc.dds.domain_id), profile);
  ipc::dds::Participant participant(domain);
  DdsOutput output(participant);

  // transport dds (remote classifier, docs/ipc.md): the events come over DDS, not the segment.
  std::optional<ShmEventSource> shm;
  std::optional<DdsEventSource> dds;
  EventSource* source = nullptr;
  if (cfg.ipc.event_stream.transport == config::EventStreamTransport::dds) {
    source = &dds.emplace(participant);
  } else {
    source = &shm.emplace(ipc::event_stream_options(cfg.ipc.event_stream));
  }

  ServiceLoopOptions loop;
  loop.stop = &g_stop;
  if (opt.duration_s > 0.0) {
    loop.deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(opt.duration_s));
  }
  loop.log = &std::cerr;
  loop.status_line = ::isatty(STDERR_FILENO) == 1;
  std::cerr << fmt::format("teleassist-classifier: instance {:016x}, waiting for {}\n", instance,
                           source->name());
  const ServiceLoopResult result = run_service_loop(*service, *source, output, loop);

  const auto& s = service->stats();
  std::cerr << fmt::format(
      "teleassist-classifier: {} events, {} labels, {} missed (gaps), {} skipped at attach or "
      "restart, {} threshold updates\n",
      s.events, result.labels_published, s.events_missed, source->events_skipped(),
      result.updates_published);
  if (!opt.stats_json.empty()) {
    write_stats_json(opt.stats_json, instance, s, result, *source, cfg.ipc.event_stream.transport);
  }
  return 0;
}

}  // namespace teleassist::classifier
