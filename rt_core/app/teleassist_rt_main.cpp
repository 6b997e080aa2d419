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
#include "teleassist/ipc/event_stream.hpp"
#include "teleassist/ipc/from_config.hpp"
#include "teleassist/ipc/label_gate.hpp"
#include "teleassist/ipc/mailbox.hpp"
#include "teleassist/ipc/spsc_ring.hpp"
#include "teleassist/rt_core/control_cycle.hpp"
#include "teleassist/rt_core/cycle_io.hpp"
#include "teleassist/rt_core/cycle_statistics.hpp"
#include "teleassist/rt_core/rt_runtime.hpp"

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

constexpr std::size_t kRouterCapacity = 32;
constexpr int kSafeStopCycles = 20;  // quick stop, then disable, at the cycle period
constexpr std::uint64_t kTelemetryCapacity = 8192;

std::size_t device_index(cfg::DeviceRole role) noexcept {
  return role == cfg::DeviceRole::master ? rt::kMasterDevice : rt::kSlaveDevice;
}

drv::Cia402Request request_for(rt::DriveCommand c) noexcept {
  switch (c) {
    case rt::DriveCommand::enable:
      return drv::Cia402Request::enable;
    case rt::DriveCommand::fault_reset:
      return drv::Cia402Request::fault_reset;
    case rt::DriveCommand::quick_stop:
      break;
  }
  return drv::Cia402Request::quick_stop;
}

// ipc::AssistanceId has no static-friction law: it is reported as none on the stream.
std::uint8_t assistance_id(cfg::AssistanceLaw law) noexcept {
  const auto v = static_cast<int>(law);
  return v < static_cast<int>(ipc::kAssistanceCount) ? static_cast<std::uint8_t>(v) : 0;
}

// Everything the RT cycle touches; built (and allocated) before the loop starts.
struct RtApp {
  struct Bus {
    std::unique_ptr<drv::CanPort> port;
    std::unique_ptr<drv::CanNodeRouter<kRouterCapacity>> router;
    drv::SyncProducer sync;
  };
  struct Drive {
    std::unique_ptr<drv::Cia402Drive> node;
    std::size_t device = 0;
    std::size_t joint = 0;
    drv::Cia402Request last_request = drv::Cia402Request::disable;
    bool reached_operation = false;
  };
  struct Jr3 {
    std::unique_ptr<drv::Jr3Sensor> node;
    std::size_t device = 0;
    std::uint64_t last_pairs = 0;
  };

  RtApp(const cfg::Configuration& c, std::optional<ipc::EventStreamWriter> stream)
      : config(c),
        cycle(c),
        gate(ipc::label_gate_options(c.ipc.labels)),
        events(std::move(stream)),
        telemetry(kTelemetryCapacity),
        telemetry_writer(telemetry.writer()) {
    const double period_s = c.scenario.sample_period_s();
    std::vector<bool> has_drives(c.can.buses.size(), false);
    for (const auto& b : c.can.buses) {
      auto bus = std::make_unique<Bus>();
      bus->port = drv::open_can_port(b, drv::monotonic_can_clock());
      bus->router = std::make_unique<drv::CanNodeRouter<kRouterCapacity>>(*bus->port);
      buses.push_back(std::move(bus));
    }
    auto bus_of = [&](const std::string& name) -> std::size_t {
      for (std::size_t i = 0; i < c.can.buses.size(); ++i) {
        if (c.can.buses[i].name == name) return i;
      }
      throw std::invalid_argument("no bus " + name);  // the loader checks references
    };
    // Drives first, then the JR3s, then one SYNC per bus with drives: RPDOs before the SYNC.
    for (const auto& d : c.can.drives) {
      Drive slot;
      slot.node = std::make_unique<drv::Cia402Drive>(d, period_s);
      slot.device = device_index(d.device);
      slot.joint = static_cast<std::size_t>(d.joint);
      const std::size_t b = bus_of(d.bus);
      has_drives[b] = true;
      if (!buses[b]->router->attach(*slot.node)) bad("can.drives: too many nodes on bus " + d.bus);
      drives.push_back(std::move(slot));
    }
    for (const auto& j : c.can.jr3) {
      Jr3 slot;
      slot.node = std::make_unique<drv::Jr3Sensor>(j);
      slot.device = device_index(j.device);
      if (!buses[bus_of(j.bus)]->router->attach(*slot.node)) {
        bad("can.jr3: too many nodes on bus " + j.bus);
      }
      jr3.push_back(std::move(slot));
    }
    for (std::size_t b = 0; b < buses.size(); ++b) {
      if (has_drives[b]) (void)buses[b]->router->attach(buses[b]->sync);
    }
    if (buses.size() > rt::kMaxCycleBuses) bad("can.buses: more buses than the cycle supports");
  }

  // RT thread: one period (DESIGN §4 order; docs/cycle.md "Process wiring").
  void operator()(const rt::CycleTiming& t) noexcept {
    const std::int64_t now = t.wake_ns;
    for (auto& b : buses) b->router->receive_all(now);
    fill_inputs(now, t.overrun_limit_reached);

    // Start-up: hold until every drive follows targets and every JR3 delivers wrenches; until
    // then operational drives are enabled at their measured position (a hold, not a motion).
    if (!started) {
      bool ready = true;
      for (auto& d : drives) {
        const auto& s = d.node->status();
        if (s.phase == drv::DrivePhase::operational && !s.fault) {
          command(d, drv::Cia402Request::enable);
        }
        if (s.live) (void)d.node->set_target(d.node->joint_state().position);
        ready = ready && s.live && d.node->joint_state().valid;
      }
      for (const auto& j : jr3) ready = ready && j.node->wrench_valid();
      if (ready && cycle.reset(in)) started = true;
    }
    if (started) {
      cycle.step(in, out);
      const drv::Cia402Request req = request_for(out.drive_command);
      for (auto& d : drives) {
        command(d, req);
        const auto& dev = out.devices[d.device];
        if (d.joint < static_cast<std::size_t>(dev.joints)) {
          (void)d.node->set_target(dev.joint_targets[d.joint]);
        }
      }
      publish(now);
      if (out.safety_state != rt::SafetyState::running) {
        stopped_cycles.fetch_add(1, std::memory_order_relaxed);
        first_cause.store(static_cast<std::uint32_t>(out.first_cause), std::memory_order_relaxed);
      }
    }
    for (auto& d : drives) {
      if (d.node->status().state == drv::cia402::State::operation_enabled) {
        d.reached_operation = true;
      }
    }
    for (auto& b : buses) b->router->transmit_all(now);
    if (events) events->heartbeat(now);
    cycles_run.store(t.cycle + 1, std::memory_order_relaxed);
  }

  void command(Drive& d, drv::Cia402Request r) noexcept {
    // Only on change: a repeated fault_reset would restart its rising edge every cycle.
    if (d.last_request == r) return;
    d.last_request = r;
    d.node->command(r);
  }

  void fill_inputs(std::int64_t now, bool overrun_limit) noexcept {
    in.time_ns = now;
    in.overrun_limit_reached = overrun_limit;
    for (std::size_t b = 0; b < buses.size(); ++b) {
      in.bus_off[b] = buses[b]->port->state() == drv::CanBusState::bus_off;
    }
    for (const auto& d : drives) {
      const auto js = d.node->joint_state();
      const auto& s = d.node->status();
      auto& di = in.devices[d.device].drives[d.joint];
      di.position = js.position;
      di.velocity = js.velocity;
      di.fresh = js.valid && js.cycles_since_update == 0;
      di.fault = s.fault || s.configuration_failed || s.phase == drv::DrivePhase::failed;
      di.emcy_active = s.emcy;
      di.heartbeat_lost = s.heartbeat_lost || s.not_operational || s.rebooted;
    }
    for (auto& j : jr3) {
      const auto& s = j.node->status();
      auto& dev = in.devices[j.device];
      for (std::size_t k = 0; k < 3; ++k) {
        dev.wrench[k] = s.wrench.force_n[k];
        dev.wrench[k + 3] = s.wrench.moment_nm[k];
      }
      dev.wrench_fresh = s.wrench_valid && s.counters.pairs != j.last_pairs;
      j.last_pairs = s.counters.pairs;
      dev.wrench_cycles_since_fresh =
          s.wrench_valid ? s.cycles_since_pair : s.cycles_since_pair + 1;
    }
    read_label(now);
    read_thresholds();
    read_operator();
  }

  void read_label(std::int64_t now) noexcept {
    ipc::TaskLabel label;
    if (inbox.label.read(label) == ipc::MailboxRead::fresh) {
      if (gate.offer(label, now) == ipc::LabelVerdict::accepted) {
        labels_accepted.fetch_add(1, std::memory_order_relaxed);
        last_rejected = false;
      } else {
        labels_rejected.fetch_add(1, std::memory_order_relaxed);
        last_rejected = true;
      }
    }
    const ipc::TaskLabel* valid = gate.valid_label(now);
    if (valid != nullptr) {
      in.label.first = static_cast<teleassist::classifier::Task>(valid->ranking[0]);
      in.label.second = static_cast<teleassist::classifier::Task>(valid->ranking[1]);
      in.label.status = rt::LabelStatus::fresh;
      current_label = valid->ranking[0];
    } else {
      in.label.status = last_rejected ? rt::LabelStatus::invalid : rt::LabelStatus::stale;
      current_label = ipc::kNoLabel;
    }
  }

  void read_thresholds() noexcept {
    ipc::ThresholdUpdate u;
    in.thresholds.pending = false;
    if (inbox.thresholds.read(u, thresholds_seen) != ipc::MailboxRead::fresh) return;
    in.thresholds.pending = true;
    in.thresholds.signals = u.signal_count;
    in.thresholds.thresholds = u.thresholds_per_signal;
    in.thresholds.has_hysteresis = false;
    for (std::size_t s = 0; s < rt::kMaxCycleSignals && s < ipc::kMaxSignals; ++s) {
      for (std::size_t g = 0; g < rt::kMaxCycleThresholds && g < ipc::kMaxThresholdsPerSignal;
           ++g) {
        in.thresholds.values[s][g] = u.thresholds[s][g];
      }
    }
  }

  void read_operator() noexcept {
    ipc::OperatorInput op;
    const auto r = inbox.operator_input.read(op, operator_seen);
    if (r == ipc::MailboxRead::fresh || r == ipc::MailboxRead::same) {
      in.operator_input.deadman_held = op.deadman_pressed != 0;
      in.operator_input.estop_active = op.estop_pressed != 0;
      in.operator_input.grasp = op.gripper_closed != 0;
      in.operator_input.ground_truth_task = op.ground_truth_task;
      if (op.recovery_requests != recovery_seen) {
        recovery_seen = op.recovery_requests;
        cycle.request_recovery();
      }
    } else if (r == ipc::MailboxRead::empty) {
      // No operator station yet: the deadman counts as held only where the config allows it.
      in.operator_input.deadman_held = !config.safety.require_deadman;
      in.operator_input.estop_active = false;
      in.operator_input.grasp = false;
    }
  }

  void publish(std::int64_t now) noexcept {
    if (out.safety_causes != 0) faults_seen.fetch_add(1, std::memory_order_relaxed);
    const std::uint8_t assist = assistance_id(out.assistance);
    if (events) {
      for (std::uint32_t e = 0; e < out.event_count; ++e) {
        ipc::FeatureEventRecord r;
        r.sequence = event_sequence++;
        r.timestamp_ns = out.events[e].timestamp_ns;
        r.symbol = out.events[e].symbol;
        r.active_assistance = assist;
        r.signal_count = static_cast<std::uint8_t>(out.signal_count);
        for (std::size_t s = 0; s < ipc::kMaxSignals && s < rt::kMaxCycleSignals; ++s) {
          r.signal_values[s] = out.signal_sample[s];
        }
        if (events->push_event(r)) {
          events_sent.fetch_add(1, std::memory_order_relaxed);
        } else {
          events_dropped.fetch_add(1, std::memory_order_relaxed);
        }
      }
      if (out.signal_count > 0) {
        ipc::SignalSampleRecord r;
        r.sequence = sample_sequence++;
        r.timestamp_ns = now;
        for (std::size_t s = 0; s < ipc::kMaxSignals && s < rt::kMaxCycleSignals; ++s) {
          r.signal_values[s] = out.signal_sample[s];
        }
        r.signal_count = static_cast<std::uint8_t>(out.signal_count);
        r.active_assistance = assist;
        r.current_label = current_label;
        (void)events->push_sample(r);
      }
    }
    out.telemetry.cycle = out.cycle;
    out.telemetry.time_ns = now;
    if (!telemetry_writer.push(out.telemetry)) {
      telemetry_dropped.fetch_add(1, std::memory_order_relaxed);
    }
  }

  // Non-RT, after the loop ended (the RT thread is gone): quick stop, then disable, keeping the
  // buses cycling so the RPDOs and controlwords go out.
  void safe_stop(std::int64_t period_ns) noexcept {
    timespec next{};
    ::clock_gettime(CLOCK_MONOTONIC, &next);
    for (int i = 0; i < kSafeStopCycles; ++i) {
      const std::int64_t now = drv::monotonic_now_ns();
      for (auto& b : buses) b->router->receive_all(now);
      const auto req =
          i < kSafeStopCycles / 2 ? drv::Cia402Request::quick_stop : drv::Cia402Request::disable;
      for (auto& d : drives) {
        command(d, req);
        if (d.node->status().live) (void)d.node->set_target(d.node->joint_state().position);
      }
      for (auto& b : buses) b->router->transmit_all(now);
      const std::int64_t ns = static_cast<std::int64_t>(next.tv_nsec) + period_ns;
      next.tv_sec += static_cast<time_t>(ns / 1'000'000'000);
      next.tv_nsec = static_cast<long>(ns % 1'000'000'000);
      ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    }
  }

  [[nodiscard]] int drives_enabled() const noexcept {
    int n = 0;
    for (const auto& d : drives) n += d.reached_operation ? 1 : 0;
    return n;
  }

  const cfg::Configuration& config;
  std::vector<std::unique_ptr<Bus>> buses;
  std::vector<Drive> drives;
  std::vector<Jr3> jr3;
  rt::ControlCycle cycle;
  rt::CycleInputs in{};
  rt::CycleOutputs out{};
  bool started = false;
  ipc::RtInbox inbox;
  ipc::LabelGate gate;
  bool last_rejected = false;
  std::uint8_t current_label = ipc::kNoLabel;
  std::uint64_t thresholds_seen = 0;
  std::uint64_t operator_seen = 0;
  std::uint64_t recovery_seen = 0;
  std::optional<ipc::EventStreamWriter> events;
  std::uint64_t event_sequence = 0;
  std::uint64_t sample_sequence = 0;
  ipc::SpscRing<rt::TelemetryRecord> telemetry;
  ipc::SpscRingWriter<rt::TelemetryRecord> telemetry_writer;
  // Written by the RT thread, read by the others.
  std::atomic<std::uint64_t> cycles_run{0};
  std::atomic<std::uint64_t> labels_accepted{0};
  std::atomic<std::uint64_t> labels_rejected{0};
  std::atomic<std::uint64_t> events_sent{0};
  std::atomic<std::uint64_t> events_dropped{0};
  std::atomic<std::uint64_t> telemetry_dropped{0};
  std::atomic<std::uint64_t> faults_seen{0};  // cycles with a safety cause present
  std::atomic<std::uint64_t> stopped_cycles{0};
  std::atomic<std::uint32_t> first_cause{0};  // SafetyCause of the latest latched stop
};

struct Args {
  std::string config;
  std::string rt_policy;
  double duration_s = 0.0;
  std::string stats_json;
};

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

  // Non-RT set-up. Thresholds: recognition.features of the config; the model file's are not
  // read here (rt_core does not link the model reader) — the classifier publishes them as a
  // ThresholdUpdate at its start, applied between samples (docs/cycle.md).
  auto stream = ipc::EventStreamWriter::create(ipc::event_stream_options(config.ipc.event_stream));
  auto app = std::make_unique<RtApp>(config, std::move(stream));

  const auto profile =
      config.ipc.dds.profile.empty() ? ipc::dds::default_profile() : config.ipc.dds.profile;
  ipc::dds::Domain domain(static_cast<std::uint32_t>(config.ipc.dds.domain_id), profile);
  ipc::dds::Participant participant(domain);
  RtApp* self = app.get();
  // DDS threads write the mailboxes; the RT thread reads them (wait-free / seqlock, no locks).
  ipc::dds::Subscription<ipc::TaskLabel> labels(
      participant, [self](const ipc::TaskLabel& l) { self->inbox.label.write(l); });
  ipc::dds::Subscription<ipc::ThresholdUpdate> thresholds(
      participant, [self](const ipc::ThresholdUpdate& u) { self->inbox.thresholds.write(u); });
  ipc::dds::Subscription<ipc::OperatorInput> operator_input(
      participant, [self](const ipc::OperatorInput& o) { self->inbox.operator_input.write(o); });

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
  const rt::RtSetupReport report = loop.start(*app, &process);
  if (report.refused()) {
    std::cerr << "teleassist-rt: RT set-up failed (--rt-policy enforce): " << report.failures()
              << '\n';
    return 1;
  }
  if (!report.all_ok()) std::cerr << "teleassist-rt: warning: " << report.failures() << '\n';

  // Recorder: drains the telemetry ring (counts the records; DESIGN §8 recordings are the
  // hil/record tools' job) so the RT side never sees it full.
  std::atomic<bool> done{false};
  std::uint64_t telemetry_records = 0;
  std::thread recorder([&] {
    auto reader = app->telemetry.reader();
    rt::TelemetryRecord r;
    while (!done.load(std::memory_order_acquire)) {
      while (reader.pop(r)) ++telemetry_records;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    while (reader.pop(r)) ++telemetry_records;
  });

  while (loop.running()) {
    if (g_stop.load(std::memory_order_relaxed)) loop.request_stop();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  loop.wait();
  done.store(true, std::memory_order_release);
  recorder.join();
  app->safe_stop(options.period_ns);

  const rt::StatisticsSnapshot snap = statistics.snapshot();
  if (!a.stats_json.empty()) {
    std::string json = rt::statistics_json(snap);
    const auto close = json.rfind('}');
    std::string extra = fmt::format(
        ",\n  \"labels_received\": {},\n  \"labels_rejected\": {},\n  \"events_sent\": {},\n"
        "  \"events_dropped\": {},\n  \"faults\": {},\n  \"safe_stop_cycles\": {},\n"
        "  \"safe_stop_cause\": \"{}\",\n  \"drives\": {},\n  \"drives_enabled\": {},\n  "
        "\"cycle_started\": {},\n"
        "  \"telemetry_records\": {},\n  \"telemetry_dropped\": {}\n",
        labels.received(), app->labels_rejected.load(), app->events_sent.load(),
        app->events_dropped.load(), app->faults_seen.load(), app->stopped_cycles.load(),
        rt::to_string(static_cast<rt::SafetyCause>(app->first_cause.load())), app->drives.size(),
        app->drives_enabled(), app->started ? "true" : "false", telemetry_records,
        app->telemetry_dropped.load());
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
              static_cast<unsigned long long>(snap.overruns), app->drives_enabled(),
              app->drives.size());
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
  return cfg::run_program("teleassist-rt", cli, argc, argv, [&] { return run(a); });
}
