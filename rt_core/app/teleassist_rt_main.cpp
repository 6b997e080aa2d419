// teleassist-rt — the hard-real-time controller process (DESIGN §1, §4, §6; docs/cli.md,
// docs/cycle.md "Process wiring"). Non-RT set-up: configuration, CAN ports and drivers, the
// control cycle, the event stream, DDS subscriptions into lock-free mailboxes, the RT process
// set-up. Then the RT thread runs RtApp::operator() once per period until --duration elapses or
// SIGINT/SIGTERM; afterwards the drives are quick-stopped and disabled for a few cycles.
// Exit codes: 0 success, 2 bad input (arguments, configuration), 1 any other failure (an RT
// set-up step under --rt-policy enforce, a bus that cannot be opened, DDS, drives or JR3s
// missing after safety.startup_timeout_s).

#include <fmt/format.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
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
#include "teleassist/rt_core/system_checks.hpp"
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
  [[nodiscard]] std::uint64_t records() const noexcept {
    return records_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] const ipc::ThreadFaults& faults() const noexcept { return faults_; }

 private:
  void drain() {
    rt::TelemetryRecord r;
    while (reader_.pop(r)) {
      if (records_.fetch_add(1, std::memory_order_relaxed) == 0) start_ns_ = r.time_ns;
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
  std::atomic<std::uint64_t> records_{0};  // read by the statistics writer while running
  std::int64_t start_ns_ = 0;
  ipc::ThreadFaults faults_{"recorder"};
  std::atomic<bool> done_{false};
  std::thread thread_;
};

// Non-RT (the main thread, every 10 ms): logs to stderr (the journal under systemd) every
// latched stop with its first cause, every change of the causes seen since, and every recovery
// decision with its blocking causes, from the controller's counters (docs/safety.md "Latching
// and the stop record"). Two decisions within one poll are logged as the later one.
class StopLog {
 public:
  void poll(const rt::ControllerCounters& k) {
    constexpr auto relaxed = std::memory_order_relaxed;
    const std::uint32_t first = k.first_cause.load(relaxed);
    const std::uint64_t stop_cycle = k.stop_cycle.load(relaxed);
    const rt::SafetyCauseMask seen = k.stop_causes_seen.load(relaxed);
    if (first != 0 && (stop_cycle != stop_cycle_ || first != first_)) {
      std::cerr << fmt::format(
          "teleassist-rt: safe stop latched at cycle {}: first cause {} (index {}), causes at the "
          "latch {}\n",
          stop_cycle, rt::to_string(static_cast<rt::SafetyCause>(first)),
          k.stop_cause_index.load(relaxed),
          rt::describe_causes(k.stop_causes_at_latch.load(relaxed)));
      stop_cycle_ = stop_cycle;
      first_ = first;
      seen_ = k.stop_causes_at_latch.load(relaxed);
    }
    if (first != 0 && (seen | seen_) != seen_) {
      std::cerr << fmt::format("teleassist-rt: causes seen since the stop at cycle {}: {}\n",
                               stop_cycle_, rt::describe_causes(seen));
      seen_ |= seen;
    }
    const auto result = static_cast<rt::RecoveryResult>(k.recovery_result.load(relaxed));
    const std::uint64_t recovery_cycle = k.recovery_cycle.load(relaxed);
    if (result != rt::RecoveryResult::none &&
        (recovery_cycle != recovery_cycle_ || result != recovery_)) {
      const rt::SafetyCauseMask blocking = k.recovery_blocking_causes.load(relaxed);
      std::cerr << fmt::format("teleassist-rt: recovery request at cycle {}: {}{}\n",
                               recovery_cycle, rt::to_string(result),
                               result == rt::RecoveryResult::refused
                                   ? " (still present: " + rt::describe_causes(blocking) + ")"
                                   : std::string());
      recovery_cycle_ = recovery_cycle;
      recovery_ = result;
    }
  }

 private:
  std::uint32_t first_ = 0;
  std::uint64_t stop_cycle_ = 0;
  rt::SafetyCauseMask seen_ = 0;
  rt::RecoveryResult recovery_ = rt::RecoveryResult::none;
  std::uint64_t recovery_cycle_ = 0;
};

// systemd's notification protocol (sd_notify(3)), spoken directly: one datagram per message
// to the AF_UNIX socket in $NOTIFY_SOCKET ('@' = abstract namespace). No-op without it.
// Non-RT (main thread).
class SystemdNotifier {
 public:
  SystemdNotifier() {
    const char* path = std::getenv("NOTIFY_SOCKET");  // NOLINT(concurrency-mt-unsafe)
    if (path == nullptr || path[0] == '\0' || std::strlen(path) >= sizeof(address_.sun_path)) {
      return;
    }
    address_.sun_family = AF_UNIX;
    std::strncpy(address_.sun_path, path, sizeof(address_.sun_path) - 1);
    length_ = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + std::strlen(path));
    if (address_.sun_path[0] == '@') address_.sun_path[0] = '\0';
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    // WatchdogSec= of the unit, as WATCHDOG_USEC (for this process only: WATCHDOG_PID).
    const char* usec = std::getenv("WATCHDOG_USEC");  // NOLINT(concurrency-mt-unsafe)
    const char* pid = std::getenv("WATCHDOG_PID");    // NOLINT(concurrency-mt-unsafe)
    if (usec != nullptr && (pid == nullptr || std::atoll(pid) == ::getpid())) {
      watchdog_ = std::chrono::microseconds(std::atoll(usec));
    }
  }
  SystemdNotifier(const SystemdNotifier&) = delete;
  SystemdNotifier& operator=(const SystemdNotifier&) = delete;
  SystemdNotifier(SystemdNotifier&&) = delete;
  SystemdNotifier& operator=(SystemdNotifier&&) = delete;
  ~SystemdNotifier() {
    if (fd_ >= 0) ::close(fd_);
  }
  void notify(std::string_view message) const {
    if (fd_ < 0) return;
    (void)::sendto(fd_, message.data(), message.size(), MSG_NOSIGNAL,
                   reinterpret_cast<const sockaddr*>(&address_), length_);
  }
  // The watchdog interval (WatchdogSec=), zero when systemd does not watch this process.
  [[nodiscard]] std::chrono::microseconds watchdog() const noexcept { return watchdog_; }

 private:
  int fd_ = -1;
  sockaddr_un address_{};
  socklen_t length_ = 0;
  std::chrono::microseconds watchdog_{0};
};

// Pets systemd's watchdog only while the RT loop advances: at half the interval, and only if
// the cycle counter moved since the previous pet. A hung RT thread (or a hung process) thus
// lets WatchdogSec= run out, and systemd kills the process; the drives' heartbeat consumers
// (0x1016) then see the controller's heartbeat stop (docs/deploy.md, docs/can.md).
class LoopWatchdog {
 public:
  explicit LoopWatchdog(const SystemdNotifier& notifier) : notifier_(notifier) {}
  void poll(std::uint64_t cycles) {
    if (notifier_.watchdog().count() <= 0) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < notifier_.watchdog() / 2) return;
    if (cycles == last_cycles_) return;  // not advancing: no pet
    notifier_.notify("WATCHDOG=1");
    last_ = now;
    last_cycles_ = cycles;
  }

 private:
  const SystemdNotifier& notifier_;
  std::chrono::steady_clock::time_point last_{};
  std::uint64_t last_cycles_ = 0;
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
  if (policy == rt::RtPolicy::enforce) {
    // The kernel checks of `teleassist preflight` (docs/deploy.md): a loop that would run with
    // worse timing than commissioned is a refused start, before any bus or DDS entity exists.
    const auto kernel = rt::check_kernel(config.runtime);
    if (rt::any_failed(kernel)) {
      std::cerr << "teleassist-rt: the kernel is not ready for the RT loop (--rt-policy "
                   "enforce):\n"
                << rt::describe_checks(kernel);
      return 1;
    }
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
  // reaching this process (event ring → classifier → DDS), on the DDS thread; labels that answer
  // a feature event only (ipc::event_to_label_ns). The cycle applies it at its next period
  // (event_to_label_applied_us, measured by the Controller). The DDS part of it: from the
  // classifier's write (publish_timestamp_ns, stamped just before dds_write) to the arrival.
  rt::LiveHistogram label_arrival;
  rt::LiveHistogram label_transit;
  ipc::dds::Subscription<ipc::TaskLabel> labels(
      participant,
      [&inbox, &label_arrival, &label_transit](const ipc::TaskLabel& l) {
        inbox.label.write(l);
        const std::int64_t now = drv::monotonic_now_ns();
        if (const auto age_ns = ipc::event_to_label_ns(l, now)) {
          label_arrival.add(static_cast<std::uint64_t>(*age_ns));
          if (l.publish_timestamp_ns > 0 && l.publish_timestamp_ns <= now) {
            label_transit.add(static_cast<std::uint64_t>(now - l.publish_timestamp_ns));
          }
        }
      },
      // On Cyclone's receive thread: one thread wake-up less between the label's arrival and
      // the mailbox (docs/timing.md "Where an event's time goes"); the sink never blocks.
      ipc::dds::Delivery::receive_thread);
  ipc::dds::Subscription<ipc::ThresholdUpdate> thresholds(
      participant, [&inbox](const ipc::ThresholdUpdate& u) { inbox.thresholds.write(u); });
  // Only the configured console's samples (docs/safety.md "Operator input lease").
  ipc::dds::Subscription<ipc::OperatorInput> operator_input(
      participant, [&inbox](const ipc::OperatorInput& o) { inbox.operator_input.write(o); },
      ipc::dds::WriterFilter{config.safety.console_writer,
                             [&controller] { controller.note_operator_input_rejected(); }});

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
    for (const auto& step : report.steps) {
      const std::string_view fix = rt::setup_step_fix(step.step);
      if (!step.ok && !fix.empty()) std::cerr << "  fix for " << step.step << ": " << fix << '\n';
    }
    return 1;
  }
  if (!report.all_ok()) std::cerr << "teleassist-rt: warning: " << report.failures() << '\n';
  std::uint64_t status_published = 0;
  std::uint64_t status_errors = 0;
  bool startup_failed = false;
  const auto& k = controller.counters();
  // The statistics JSON (docs/realtime.md): every second while the loop runs (so a crash leaves
  // a recent one, with this run's pid) and once more at the end. Non-RT (main thread).
  // While running, values only the stepping thread may read (the label gate's reasons) are null.
  auto write_stats = [&](bool final) {
    const rt::StatisticsSnapshot snap = statistics.snapshot();
    const std::uint64_t stream_faults = stream ? stream->segment_faults() : 0;
    rt::HistogramSnapshot e2l;
    label_arrival.copy_to(e2l);
    rt::HistogramSnapshot transit;
    label_transit.copy_to(transit);
    rt::HistogramSnapshot e2l_applied;
    controller.event_to_label().copy_to(e2l_applied);
    std::string json = rt::statistics_json(snap);
    const auto close = json.rfind('}');
    std::string extra = fmt::format(
        ",\n  \"pid\": {},\n  \"final\": {},\n  \"labels_received\": {},\n  \"labels_accepted\": "
        "{},\n"
        "  \"labels_rejected\": {},\n"
        "  \"events_sent\": {},\n  \"events_dropped\": {},\n  \"samples_dropped\": {},\n"
        "  \"event_to_label_us\": {},\n  \"event_to_label_applied_us\": {},\n"
        "  \"label_write_to_arrival_us\": {},\n  \"faults\": {},\n  "
        "\"safe_stop_cycles\": {},\n"
        "  \"safe_stop_cause\": \"{}\",\n  \"stop_causes_seen\": \"{}\",\n"
        "  \"recovery_result\": \"{}\",\n  \"recovery_blocking_causes\": \"{}\",\n"
        "  \"drives\": {},\n  \"drives_enabled\": {},\n"
        "  \"cycle_started\": {},\n  \"telemetry_records\": {},\n  \"telemetry_dropped\": {},\n"
        "  \"status_published\": {},\n  \"labels_rejected_by_reason\": {},\n"
        "  \"event_stream_transport\": \"{}\",\n  \"event_stream_epoch\": {},\n"
        "  \"events_published\": {},\n  \"samples_published\": {},\n"
        "  \"publish_errors\": {},\n  \"status_publish_errors\": {},\n"
        "  \"recorder_errors\": {},\n  \"subscription_errors\": {},\n"
        "  \"operator_input_rejected\": {},\n  \"event_stream_faults\": {}\n",
        ::getpid(), final ? "true" : "false", labels.received(), k.labels_accepted.load(),
        k.labels_rejected.load(), k.events_sent.load(), k.events_dropped.load(),
        k.samples_dropped.load(), latency_json(e2l), latency_json(e2l_applied),
        latency_json(transit), k.faults.load(), k.stopped_cycles.load(),
        rt::to_string(static_cast<rt::SafetyCause>(k.first_cause.load())),
        rt::describe_causes(k.stop_causes_seen.load()),
        rt::to_string(static_cast<rt::RecoveryResult>(k.recovery_result.load())),
        rt::describe_causes(k.recovery_blocking_causes.load()), controller.drive_count(),
        controller.drives_enabled(), controller.started() ? "true" : "false", recorder.records(),
        k.telemetry_dropped.load(), status_published,
        final ? rejected_by_reason(controller.label_gate()) : "null",
        cfg::to_string(config.ipc.event_stream.transport),
        forwarder ? forwarder->epoch() : stream->epoch(),
        forwarder ? forwarder->counters().events_published.load() : 0,
        forwarder ? forwarder->counters().samples_published.load() : 0,
        forwarder ? forwarder->counters().publish_errors.load() : 0, status_errors,
        recorder.faults().count(),
        labels.faults().count() + thresholds.faults().count() + operator_input.faults().count(),
        k.operator_input_rejected.load(), stream_faults);
    // Append before the closing brace (the runtime's keys stay first and unchanged).
    auto body_end = json.find_last_not_of(" \n", close - 1);
    json = json.substr(0, body_end + 1) + extra + "}\n";
    const fs::path path(a.stats_json);
    const fs::path tmp = path.string() + ".tmp";
    {
      std::ofstream f(tmp, std::ios::trunc);
      if (!f) throw std::runtime_error("--stats-json: cannot write " + tmp.string());
      f << json;
      if (!f.flush()) throw std::runtime_error("--stats-json: write failed on " + tmp.string());
    }
    fs::rename(tmp, path);
  };
  {
    ipc::dds::Writer<ipc::RtStatus> status_writer(participant);
    rt::StatusPublisher status([&status_writer](const ipc::RtStatus& m) { status_writer.write(m); },
                               controller, statistics, config.ipc.dds.status_rate_hz);
    StopLog stop_log;
    SystemdNotifier systemd;
    LoopWatchdog watchdog(systemd);
    systemd.notify("READY=1");
    auto next_stats = std::chrono::steady_clock::now();
    const auto startup_deadline =
        next_stats +
        std::chrono::nanoseconds(static_cast<std::int64_t>(config.safety.startup_timeout_s * 1e9));
    bool stats_error_reported = false;
    while (loop.running()) {
      if (g_stop.load(std::memory_order_relaxed)) loop.request_stop();
      stop_log.poll(k);
      watchdog.poll(k.cycles.load(std::memory_order_relaxed));
      if (!startup_failed && !controller.started() &&
          std::chrono::steady_clock::now() > startup_deadline) {
        // Drives or JR3s absent: never wait for ever (docs/safety.md "Start-up timeout").
        std::string missing;
        for (const auto& node : controller.missing_nodes()) {
          missing += (missing.empty() ? "" : ", ") + node;
        }
        std::cerr << fmt::format(
            "teleassist-rt: start-up timeout: after {} s (safety.startup_timeout_s) the start-up "
            "hold still waits for {}; check their power, wiring, node IDs and the bus bit rate "
            "(docs/can.md)\n",
            config.safety.startup_timeout_s, missing.empty() ? "the nodes" : missing);
        startup_failed = true;
        loop.request_stop();
      }
      if (!a.stats_json.empty() && std::chrono::steady_clock::now() >= next_stats) {
        next_stats += std::chrono::seconds(1);
        status_published = status.published();
        status_errors = status.faults().count();
        try {
          write_stats(false);
        } catch (const std::exception& e) {
          // Reported once; the run goes on (the final write reports a persisting error).
          if (!stats_error_reported) std::cerr << "teleassist-rt: " << e.what() << '\n';
          stats_error_reported = true;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    systemd.notify("STOPPING=1");
    loop.wait();
    stop_log.poll(k);
    status_published = status.published();
    status_errors = status.faults().count();
  }
  safe_stop(controller, options.period_ns);
  if (startup_failed) {
    for (const auto& why : controller.drive_failures()) {
      std::cerr << "teleassist-rt: " << why << '\n';
    }
  }
  recorder.stop();
  if (forwarder) forwarder->stop();  // publishes what the rings still hold

  const std::uint64_t stream_faults = stream ? stream->segment_faults() : 0;
  if (stream_faults > 0) {
    std::cerr << fmt::format(
        "teleassist-rt: the event stream segment {} was truncated by another process ({} SIGBUS "
        "absorbed); the classifier lost the stream for this run\n",
        stream->name(), stream_faults);
  }
  if (!a.stats_json.empty()) write_stats(true);
  const rt::StatisticsSnapshot snap = statistics.snapshot();
  std::printf("teleassist-rt: %llu cycles, %llu overruns, %d/%zu drives enabled\n",
              static_cast<unsigned long long>(snap.cycles),
              static_cast<unsigned long long>(snap.overruns), controller.drives_enabled(),
              controller.drive_count());
  return startup_failed ? 1 : 0;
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
  cli.add_option("--stats-json", a.stats_json,
                 "write the cycle statistics to FILE every second and at exit");
  cli.add_option("--record", a.record,
                 "write every cycle's telemetry as a recording CSV (docs/recording.md) to FILE");
  return cfg::run_program("teleassist-rt", cli, argc, argv, [&] { return run(a); });
}
