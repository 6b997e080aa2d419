// teleassist-rt — the hard-real-time controller process (DESIGN §1, §4, §6; docs/cli.md,
// docs/cycle.md "Process wiring"). Non-RT set-up: configuration, CAN ports and drivers, the
// control cycle, the event stream, DDS subscriptions into lock-free mailboxes, the RT process
// set-up. Then the RT thread runs RtApp::operator() once per period until --duration elapses or
// SIGINT/SIGTERM; afterwards the drives are quick-stopped and disabled for a few cycles.
// Exit codes: 0 success, 2 bad input (arguments, configuration), 1 any other failure (an RT
// set-up step under --rt-policy enforce, a bus that cannot be opened, DDS).

#include <fmt/format.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "teleassist/config/error.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/config/parameters.hpp"
#include "teleassist/config/program_main.hpp"
#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/can_port_factory.hpp"
#include "teleassist/drivers/cia402_drive.hpp"
#include "teleassist/drivers/jr3_sensor.hpp"
#include "teleassist/ipc/dds.hpp"
#include "teleassist/ipc/dds_event_stream.hpp"
#include "teleassist/ipc/event_stream.hpp"
#include "teleassist/ipc/from_config.hpp"
#include "teleassist/ipc/label_gate.hpp"
#include "teleassist/ipc/mailbox.hpp"
#include "teleassist/ipc/recording.hpp"
#include "teleassist/ipc/spsc_ring.hpp"
#include "teleassist/ipc/thread_faults.hpp"
#include "teleassist/rt_core/control_cycle.hpp"
#include "teleassist/rt_core/controller.hpp"
#include "teleassist/rt_core/cycle_io.hpp"
#include "teleassist/rt_core/cycle_statistics.hpp"
#include "teleassist/rt_core/rt_runtime.hpp"
#include "teleassist/rt_core/status_publisher.hpp"
#include "teleassist/rt_core/telemetry_row.hpp"

namespace {

namespace fs = std::filesystem;
namespace cfg = teleassist::config;
namespace drv = teleassist::drivers;
namespace ipc = teleassist::ipc;
namespace rt = teleassist::rt_core;

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int /*signal*/) {
  g_stop.store(true, std::memory_order_relaxed);
}

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument(what);
}

constexpr int kSafeStopCycles = 20;  // quick stop, then disable, at the cycle period
constexpr std::size_t kTelemetryCapacity = 8192;

// The shared-memory event stream as the controller's event sink.
class StreamSink final : public rt::EventSink {
 public:
  explicit StreamSink(ipc::EventStreamWriter& w) : w_(w) {}
  bool push_event(const ipc::FeatureEventRecord& e) noexcept override { return w_.push_event(e); }
  bool push_sample(const ipc::SignalSampleRecord& s) noexcept override { return w_.push_sample(s); }
  void heartbeat(std::int64_t now_ns) noexcept override { w_.heartbeat(now_ns); }
  [[nodiscard]] std::uint64_t epoch() const noexcept override { return w_.epoch(); }

 private:
  ipc::EventStreamWriter& w_;
};

// ipc.event_stream.transport: dds (remote classifier, docs/ipc.md): the RT thread only pushes
// into the forwarder's in-process rings; its non-RT thread publishes on DDS. Liveness is DDS's
// (matched writers), so there is no heartbeat to write.
class ForwarderSink final : public rt::EventSink {
 public:
  explicit ForwarderSink(ipc::dds::EventForwarder& f) : f_(f) {}
  bool push_event(const ipc::FeatureEventRecord& e) noexcept override { return f_.push_event(e); }
  bool push_sample(const ipc::SignalSampleRecord& s) noexcept override { return f_.push_sample(s); }
  [[nodiscard]] std::uint64_t epoch() const noexcept override { return f_.epoch(); }

 private:
  ipc::dds::EventForwarder& f_;
};

// The RT thread's callable for RtLoop.
struct RtApp {
  rt::Controller& controller;
  void operator()(const rt::CycleTiming& t) noexcept {
    controller.step(t.wake_ns, t.overrun_limit_reached);
  }
};

// Non-RT, after the loop ended (the RT thread is gone): quick stop, then disable, keeping the
// buses cycling so the RPDOs and controlwords go out.
void safe_stop(rt::Controller& c, std::int64_t period_ns) noexcept {
  timespec next{};
  ::clock_gettime(CLOCK_MONOTONIC, &next);
  for (int i = 0; i < kSafeStopCycles; ++i) {
    c.safe_stop_step(drv::monotonic_now_ns(), i >= kSafeStopCycles / 2);
    const std::int64_t ns = static_cast<std::int64_t>(next.tv_nsec) + period_ns;
    next.tv_sec += static_cast<time_t>(ns / 1'000'000'000);
    next.tv_nsec = static_cast<long>(ns % 1'000'000'000);
    ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
}

// Recorder (DESIGN §8): drains the telemetry ring every 20 ms on a non-RT thread and, with
// --record, writes one recording row per record. The ring holds 8 s of cycles, so in normal
// operation no record is lost; a full ring is counted (telemetry_dropped) by the RT side.
class Recorder {
 public:
  Recorder(ipc::SpscRing<rt::TelemetryRecord>& ring, const std::string& file)
      : reader_(ring.reader()) {
    if (!file.empty()) {
      tmp_ = file + ".part";
      path_ = file;
      out_.open(tmp_, std::ios::trunc);
      if (!out_) bad(fmt::format("--record: cannot write '{}'", tmp_));
      writer_.emplace(out_);
    }
    thread_ = std::thread([this] { run(); });
  }
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;
  Recorder(Recorder&&) = delete;
  Recorder& operator=(Recorder&&) = delete;
  ~Recorder() {
    try {
      stop();
    } catch (const std::exception& e) {  // an earlier exception is unwinding run()
      std::cerr << "teleassist-rt: " << e.what() << '\n';
    }
  }

  // Drains what is left, flushes and renames the file into place.
  void stop() {
    if (!thread_.joinable()) return;
    done_.store(true, std::memory_order_release);
    thread_.join();
    if (writer_) {
      out_.flush();
      out_.close();
      if (faults_.count() > 0) {
        throw std::runtime_error("--record: writing '" + tmp_ + "' failed (" +
                                 faults_.first_message() + "); the recording is incomplete");
      }
      if (!out_) throw std::runtime_error("--record: write failed on '" + tmp_ + "'");
      fs::rename(tmp_, path_);
    }
  }
  [[nodiscard]] std::uint64_t records() const noexcept { return records_; }
  [[nodiscard]] const ipc::ThreadFaults& faults() const noexcept { return faults_; }

 private:
  void drain() {
    rt::TelemetryRecord r;
    while (reader_.pop(r)) {
      if (records_++ == 0) start_ns_ = r.time_ns;
      // Degraded after a write failure: the ring is still drained (and counted), the file is
      // left as .part and stop() reports it.
      if (writer_ && faults_.count() == 0) {
        (void)faults_.run([&] { writer_->write(rt::to_recording_row(r, start_ns_)); });
      }
    }
  }
  void run() noexcept {
    while (!done_.load(std::memory_order_acquire)) {
      drain();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    drain();
  }

  ipc::SpscRingReader<rt::TelemetryRecord> reader_;
  std::string path_;
  std::string tmp_;
  std::ofstream out_;
  std::optional<ipc::RecordingWriter> writer_;
  std::uint64_t records_ = 0;
  std::int64_t start_ns_ = 0;
  ipc::ThreadFaults faults_{"recorder"};
  std::atomic<bool> done_{false};
  std::thread thread_;
};

struct Args {
  std::string config;
  std::string rt_policy;
  double duration_s = 0.0;
  std::string stats_json;
  std::string record;
};

// "{"p50": …, "p99": …, "max": …}" in µs of a latency histogram; nulls when it is empty.
std::string latency_json(const rt::HistogramSnapshot& h) {
  if (h.count == 0) return R"({"count": 0, "p50": null, "p99": null, "max": null})";
  auto us = [](std::uint64_t ns) { return static_cast<double>(ns) * 1e-3; };
  return fmt::format(R"({{"count": {}, "p50": {:.3f}, "p99": {:.3f}, "max": {:.3f}, "bins": {}}})",
                     h.count, us(h.percentile_ns(0.50)), us(h.percentile_ns(0.99)), us(h.max_ns),
                     rt::histogram_bins_json(h));
}

// {"stale": n, …} over every rejection reason of the label gate (read after the loop ended).
std::string rejected_by_reason(const ipc::LabelGate& gate) {
  std::string text = "{";
  for (std::size_t v = 1; v < ipc::kLabelVerdictCount; ++v) {
    const auto reason = static_cast<ipc::LabelVerdict>(v);
    text += fmt::format("{}\"{}\": {}", v == 1 ? "" : ", ", ipc::to_string(reason),
                        gate.rejected(reason));
  }
  return text + "}";
}

int run(const Args& a) {
  if (!(a.duration_s >= 0.0)) {
    bad(fmt::format("--duration: expected seconds ≥ 0 (0 = until SIGINT/SIGTERM), got {}",
                    a.duration_s));
  }
  auto config = cfg::load_configuration(a.config);
  rt::RtPolicy policy = config.runtime.policy;
  if (a.rt_policy == "enforce") {
    policy = rt::RtPolicy::enforce;
  } else if (a.rt_policy == "warn") {
    policy = rt::RtPolicy::warn;
  } else if (!a.rt_policy.empty()) {
    bad(fmt::format("--rt-policy: expected enforce or warn, got '{}'", a.rt_policy));
  }
  if (config.can.buses.empty()) {
    bad(fmt::format("{}: can.buses: expected at least one bus, got none", a.config));
  }

  if (!a.record.empty() && !std::ofstream(a.record + ".part", std::ios::trunc)) {
    // Checked before any bus or segment is opened: a typo costs nothing.
    bad(
        fmt::format("--record: cannot write '{}.part' (the recording is written there and "
                    "renamed at exit)",
                    a.record));
  }

  // Non-RT set-up. Thresholds: recognition.features of the config; the model file's are not
  // read here (rt_core does not link the model reader) — the classifier publishes them as a
  // ThresholdUpdate at its start, applied between samples (docs/cycle.md).
  const auto profile =
      config.ipc.dds.profile.empty() ? ipc::dds::default_profile() : config.ipc.dds.profile;
  ipc::dds::Domain domain(static_cast<std::uint32_t>(config.ipc.dds.domain_id), profile);
  ipc::dds::Participant participant(domain);
  // The event stream: the shm segment, or (transport dds) the rings of the DDS forwarder.
  const bool remote_stream = config.ipc.event_stream.transport == cfg::EventStreamTransport::dds;
  std::optional<ipc::EventStreamWriter> stream;
  std::optional<ipc::dds::EventForwarder> forwarder;
  std::optional<StreamSink> stream_sink;
  std::optional<ForwarderSink> forwarder_sink;
  rt::EventSink* sink = nullptr;
  if (remote_stream) {
    forwarder.emplace(participant, ipc::dds::event_forwarder_options(config.ipc.event_stream));
    sink = &forwarder_sink.emplace(*forwarder);
  } else {
    stream.emplace(
        ipc::EventStreamWriter::create(ipc::event_stream_options(config.ipc.event_stream)));
    sink = &stream_sink.emplace(*stream);
  }
  rt::Controller controller(config, drv::monotonic_can_clock(), sink, kTelemetryCapacity);
  Recorder recorder(controller.telemetry(), a.record);
  auto& inbox = controller.inbox();
  // DDS threads write the mailboxes; the RT thread reads them (wait-free / seqlock, no locks).
  // Event-to-label latency on arrival: from the event's sample time to the label answering it
  // reaching this process (event ring → classifier → DDS), on the DDS thread. The cycle applies
  // it at its next period (event_to_label_applied_us, measured by the Controller).
  rt::LiveHistogram label_arrival;
  ipc::dds::Subscription<ipc::TaskLabel> labels(
      participant, [&inbox, &label_arrival](const ipc::TaskLabel& l) {
        inbox.label.write(l);
        const std::int64_t age = drv::monotonic_now_ns() - l.source_event_timestamp_ns;
        if (l.source_event_timestamp_ns > 0 && age >= 0) {
          label_arrival.add(static_cast<std::uint64_t>(age));
        }
      });
  ipc::dds::Subscription<ipc::ThresholdUpdate> thresholds(
      participant, [&inbox](const ipc::ThresholdUpdate& u) { inbox.thresholds.write(u); });
  ipc::dds::Subscription<ipc::OperatorInput> operator_input(
      participant, [&inbox](const ipc::OperatorInput& o) { inbox.operator_input.write(o); });

  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);

  rt::RtLoopOptions options;
  options.period_ns = static_cast<std::int64_t>(1e9 / config.scenario.sample_rate_hz);
  options.duration_s = a.duration_s;
  options.max_consecutive_overruns =
      static_cast<std::uint32_t>(config.safety.max_consecutive_overruns);
  options.runtime = config.runtime;
  options.policy = policy;
  rt::CycleStatistics statistics(options.period_ns);
  rt::RtProcess process(config.runtime, policy);
  rt::RtLoop loop(options, statistics);
  RtApp app{controller};
  if (forwarder) forwarder->start();
  const rt::RtSetupReport report = loop.start(app, &process);
  if (report.refused()) {
    std::cerr << "teleassist-rt: RT set-up failed (--rt-policy enforce): " << report.failures()
              << '\n';
    return 1;
  }
  if (!report.all_ok()) std::cerr << "teleassist-rt: warning: " << report.failures() << '\n';
  std::uint64_t status_published = 0;
  std::uint64_t status_errors = 0;
  {
    ipc::dds::Writer<ipc::RtStatus> status_writer(participant);
    rt::StatusPublisher status([&status_writer](const ipc::RtStatus& m) { status_writer.write(m); },
                               controller, statistics, config.ipc.dds.status_rate_hz);
    while (loop.running()) {
      if (g_stop.load(std::memory_order_relaxed)) loop.request_stop();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    loop.wait();
    status_published = status.published();
    status_errors = status.faults().count();
  }
  safe_stop(controller, options.period_ns);
  recorder.stop();
  if (forwarder) forwarder->stop();  // publishes what the rings still hold

  const std::uint64_t stream_faults = stream ? stream->segment_faults() : 0;
  if (stream_faults > 0) {
    std::cerr << fmt::format(
        "teleassist-rt: the event stream segment {} was truncated by another process ({} SIGBUS "
        "absorbed); the classifier lost the stream for this run\n",
        stream->name(), stream_faults);
  }
  const rt::StatisticsSnapshot snap = statistics.snapshot();
  const auto& k = controller.counters();
  rt::HistogramSnapshot e2l;
  label_arrival.copy_to(e2l);
  rt::HistogramSnapshot e2l_applied;
  controller.event_to_label().copy_to(e2l_applied);
  if (!a.stats_json.empty()) {
    std::string json = rt::statistics_json(snap);
    const auto close = json.rfind('}');
    std::string extra = fmt::format(
        ",\n  \"labels_received\": {},\n  \"labels_accepted\": {},\n  \"labels_rejected\": {},\n"
        "  \"events_sent\": {},\n  \"events_dropped\": {},\n  \"samples_dropped\": {},\n"
        "  \"event_to_label_us\": {},\n  \"event_to_label_applied_us\": {},\n  \"faults\": {},\n  "
        "\"safe_stop_cycles\": {},\n"
        "  \"safe_stop_cause\": \"{}\",\n  \"drives\": {},\n  \"drives_enabled\": {},\n"
        "  \"cycle_started\": {},\n  \"telemetry_records\": {},\n  \"telemetry_dropped\": {},\n"
        "  \"status_published\": {},\n  \"labels_rejected_by_reason\": {},\n"
        "  \"event_stream_transport\": \"{}\",\n  \"event_stream_epoch\": {},\n"
        "  \"events_published\": {},\n  \"samples_published\": {},\n"
        "  \"publish_errors\": {},\n  \"status_publish_errors\": {},\n"
        "  \"recorder_errors\": {},\n  \"subscription_errors\": {},\n"
        "  \"event_stream_faults\": {}\n",
        labels.received(), k.labels_accepted.load(), k.labels_rejected.load(), k.events_sent.load(),
        k.events_dropped.load(), k.samples_dropped.load(), latency_json(e2l),
        latency_json(e2l_applied), k.faults.load(), k.stopped_cycles.load(),
        rt::to_string(static_cast<rt::SafetyCause>(k.first_cause.load())), controller.drive_count(),
        controller.drives_enabled(), controller.started() ? "true" : "false", recorder.records(),
        k.telemetry_dropped.load(), status_published, rejected_by_reason(controller.label_gate()),
        cfg::to_string(config.ipc.event_stream.transport),
        forwarder ? forwarder->epoch() : stream->epoch(),
        forwarder ? forwarder->counters().events_published.load() : 0,
        forwarder ? forwarder->counters().samples_published.load() : 0,
        forwarder ? forwarder->counters().publish_errors.load() : 0, status_errors,
        recorder.faults().count(),
        labels.faults().count() + thresholds.faults().count() + operator_input.faults().count(),
        stream_faults);
    // Append before the closing brace (the runtime's keys stay first and unchanged).
    auto body_end = json.find_last_not_of(" \n", close - 1);
    json = json.substr(0, body_end + 1) + extra + "}\n";
    const fs::path path(a.stats_json);
    const fs::path tmp = path.string() + ".tmp";
    {
      std::ofstream f(tmp, std::ios::trunc);
      if (!f) throw std::runtime_error("--stats-json: cannot write " + tmp.string());
      f << json;
    }
    fs::rename(tmp, path);
  }
  std::printf("teleassist-rt: %llu cycles, %llu overruns, %d/%zu drives enabled\n",
              static_cast<unsigned long long>(snap.cycles),
              static_cast<unsigned long long>(snap.overruns), controller.drives_enabled(),
              controller.drive_count());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{
      "teleassist-rt: the real-time controller (1 kHz control cycle on the configured CAN\n"
      "buses, event stream to the classifier, labels and thresholds over DDS). See docs/cli.md."};
  Args a;
  cli.add_option("--config", a.config, "configuration file (YAML)")->required();
  cli.add_option("--rt-policy", a.rt_policy,
                 "enforce: refuse to run when an RT set-up step fails; warn: run anyway "
                 "(default: runtime.policy of the configuration)");
  cli.add_option("--duration", a.duration_s, "seconds to run; 0 = until SIGINT/SIGTERM")
      ->default_val(0.0);
  cli.add_option("--stats-json", a.stats_json, "write the cycle statistics to FILE at exit");
  cli.add_option("--record", a.record,
                 "write every cycle's telemetry as a recording CSV (docs/recording.md) to FILE");
  return cfg::run_program("teleassist-rt", cli, argc, argv, [&] { return run(a); });
}
