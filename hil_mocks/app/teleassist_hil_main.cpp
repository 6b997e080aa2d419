// teleassist-hil — the simulated JR3 sensors and CiA 402 drives of a configuration on its
// shared-memory CAN buses, at 1 kHz in real time (DESIGN §8, §10; docs/hil.md). With a
// `simulation` section the sensors read the full plant (environment, operator, ground truth)
// and the operator's deadman/gripper/ground truth are published over DDS.
// Exit codes: 0 success (duration elapsed, SIGINT or SIGTERM), 2 bad input (arguments,
// configuration, candump directory), 1 any other failure (e.g. a bus that cannot be opened).

#include <fmt/format.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "teleassist/config/error.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/config/program_main.hpp"
#include "teleassist/drivers/can_port_factory.hpp"
#include "teleassist/drivers/candump.hpp"
#include "teleassist/drivers/shm_can_port.hpp"
#include "teleassist/hil_mocks/hil_fault.hpp"
#include "teleassist/hil_mocks/hil_node_host.hpp"
#include "teleassist/hil_mocks/plant.hpp"
#include "teleassist/hil_mocks/simulated_bus_guard.hpp"
#include "teleassist/ipc/dds.hpp"
#include "teleassist/ipc/mailbox.hpp"

namespace {

namespace fs = std::filesystem;
using teleassist::hil_mocks::HilFault;
using teleassist::hil_mocks::HilFaultKind;
using teleassist::hil_mocks::HilNodeHost;

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int /*signal*/) {
  g_stop.store(true, std::memory_order_relaxed);
}

constexpr std::int64_t kPeriodNs = 1'000'000;  // 1 kHz, the controller's cycle

struct Args {
  std::string config;
  double duration_s = 0.0;
  std::uint64_t seed = 1;
  std::string candump_dir;
  std::vector<std::string> inject;
  double push_amplitude_n = 10.0;
  double push_frequency_hz = 0.2;
  double push_delay_s = 0.0;
  bool push_given = false;  // --push-amplitude/-frequency/-delay on the command line
  std::string plant;        // scripted | scenario; empty = scenario when the config has one
  std::string operator_profile;
  bool until_finished = false;
  bool loop = false;
  bool verbose = false;
  bool keep_shm = false;
  bool allow_real_can = false;
};

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument(what);
}

void add_ns(timespec& t, std::int64_t ns) {
  const std::int64_t total = static_cast<std::int64_t>(t.tv_nsec) + ns;
  t.tv_sec += static_cast<time_t>(total / 1'000'000'000);
  t.tv_nsec = static_cast<long>(total % 1'000'000'000);
}

std::int64_t to_ns(const timespec& t) {
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

// The shm segments of the configuration: removed at exit when no other process is attached
// (docs/hil.md: the last endpoint out removes the name; a controller still attached keeps it).
std::vector<std::string> shm_names(const teleassist::config::Configuration& c) {
  std::vector<std::string> names;
  for (const auto& b : c.can.buses) {
    const auto uri = teleassist::drivers::parse_can_uri(b.uri, b.name);
    if (uri.scheme == teleassist::drivers::CanUriScheme::shm) names.emplace_back(uri.name);
  }
  return names;
}

bool other_endpoints_alive(const HilNodeHost& host) {
  const int self = static_cast<int>(::getpid());
  for (std::size_t b = 0; b < host.bus_count(); ++b) {
    const auto* shm = dynamic_cast<const teleassist::drivers::ShmCanPort*>(&host.port(b));
    if (shm == nullptr) continue;
    for (const auto& e : shm->endpoints()) {
      if (e.alive && e.pid != self) return true;
    }
  }
  return false;
}

int run(const Args& a) {
  if (!(a.duration_s >= 0.0)) {
    bad(fmt::format("--duration: expected seconds ≥ 0 (0 = until SIGINT/SIGTERM), got {}",
                    a.duration_s));
  }
  std::vector<HilFault> faults;
  for (const auto& text : a.inject) {
    std::string expected;
    auto f = teleassist::hil_mocks::parse_hil_fault(text, expected);
    if (!f) bad("--inject: " + expected);
    faults.push_back(*f);
  }
  const auto config = teleassist::config::load_configuration(a.config);
  if (config.can.buses.empty()) {
    bad(fmt::format("{}: can.buses: expected at least one bus to host nodes on, got none",
                    a.config));
  }
  // Never simulated nodes on a robot's real bus (docs/hil.md "Real hardware is refused").
  if (!a.allow_real_can) {
    const auto problems = teleassist::hil_mocks::real_can_buses(config);
    if (!problems.empty()) {
      std::string text;
      for (const auto& p : problems) text += "\n  " + p;
      bad(fmt::format(
          "{}: refusing to host simulated nodes on interfaces that are not virtual CAN:{}",
          a.config, text));
    }
  }
  for (const auto& f : faults) {
    if (f.bus.empty()) continue;
    bool known = false;
    for (const auto& b : config.can.buses) known = known || b.name == f.bus;
    if (!known) bad(fmt::format("--inject: expected a bus of {}, got '{}'", a.config, f.bus));
  }
  const bool record = !a.candump_dir.empty();
  if (record) {
    std::error_code ec;
    fs::create_directories(a.candump_dir, ec);
    if (ec || !fs::is_directory(a.candump_dir)) {
      bad(fmt::format("--candump: expected a writable directory, got '{}' ({})", a.candump_dir,
                      ec ? ec.message() : "not a directory"));
    }
  }

  // The plant: the scenario's when the file has a simulation section (unless --push-* asks for
  // the scripted profile), else the scripted ForceProfile.
  std::string plant_kind = a.plant;
  if (plant_kind.empty()) {
    plant_kind = config.simulation.present && !a.push_given ? "scenario" : "scripted";
  }
  if (plant_kind != "scripted" && plant_kind != "scenario") {
    bad(fmt::format("--plant: expected scripted or scenario, got '{}'", plant_kind));
  }
  if (plant_kind == "scenario" && !config.simulation.present) {
    bad(fmt::format("--plant scenario: {} has no simulation section (docs/hil.md)", a.config));
  }
  if (plant_kind != "scenario" && (!a.operator_profile.empty() || a.until_finished || a.loop)) {
    bad("--operator, --until-finished and --loop need the scenario plant (--plant scenario)");
  }
  if (a.loop && a.until_finished) bad("--loop and --until-finished exclude each other");
  for (const auto& f : faults) {
    if (f.kind != HilFaultKind::recover) continue;
    // The recovery request travels in the operator's OperatorInput, which only the scenario
    // plant publishes; it names no bus.
    if (plant_kind != "scenario") bad("--inject recover@T: needs the scenario plant");
    if (!f.bus.empty()) bad(fmt::format("--inject recover:{}: expected no bus", f.bus));
  }
  std::unique_ptr<teleassist::hil_mocks::Plant> plant;
  const std::string profile_name =
      a.operator_profile.empty() ? config.simulation.operator_model.profile : a.operator_profile;
  if (plant_kind == "scenario") {
    plant = std::make_unique<teleassist::hil_mocks::Plant>(config, a.seed, profile_name);
  }

  teleassist::hil_mocks::HilNodeHostOptions options;
  options.plant = plant.get();
  options.profile.seed = a.seed;
  options.profile.push_amplitude_n = a.push_amplitude_n;
  options.profile.push_frequency_hz = a.push_frequency_hz;
  options.profile.push_delay_s = a.push_delay_s;
  options.record_candump = record;
  options.budget_period_ns = kPeriodNs;

  // Open the log files before the buses, so an unwritable directory is bad input (exit 2).
  std::vector<std::unique_ptr<std::ofstream>> files;
  if (record) {
    for (const auto& b : config.can.buses) {
      const fs::path file = fs::path(a.candump_dir) / (b.name + ".log");
      auto out = std::make_unique<std::ofstream>(file, std::ios::trunc);
      if (!*out) bad(fmt::format("--candump: cannot write '{}'", file.string()));
      files.push_back(std::move(out));
    }
  }

  HilNodeHost host(config, teleassist::drivers::monotonic_can_clock(), options);
  std::vector<teleassist::drivers::CandumpWriter> writers;
  // Wall-clock stamps, like candump's, so captures line up with other logs of the run.
  const std::int64_t offset = teleassist::drivers::realtime_offset_ns();
  writers.reserve(files.size());
  for (auto& f : files) writers.emplace_back(*f, offset);

  std::atomic<bool> done{false};
  std::thread flusher;
  if (record) {
    // The non-RT side of the CandumpRecorders: every 50 ms, so a ring of 65536 frames never
    // fills at a few frames per bus and millisecond.
    flusher = std::thread([&] {
      while (!done.load(std::memory_order_acquire)) {
        for (std::size_t b = 0; b < host.bus_count(); ++b) host.flush_candump(b, writers[b]);
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      for (std::size_t b = 0; b < host.bus_count(); ++b) host.flush_candump(b, writers[b]);
      for (auto& f : files) f->flush();
    });
  }

  // The operator's panel over DDS (deadman, gripper, ground truth): the tick writes the latest
  // value into a seqlock mailbox, this non-RT thread publishes it on change and at a fifth of
  // safety.operator_input_lease_s (20 ms for 100 ms), so the controller's lease never lapses
  // while the simulator runs (docs/safety.md "Operator input lease"). The writer identifies as
  // teleassist-hil: a controller whose safety.console_writer is a console rejects it.
  teleassist::ipc::SeqlockMailbox<teleassist::ipc::OperatorInput> operator_mailbox;
  // `--inject recover@T`: the operator's recovery requests so far (docs/safety.md "How a
  // recovery request is authenticated": only an increase of this counter is a request).
  std::atomic<std::uint64_t> recovery_requests{0};
  std::thread publisher;
  std::unique_ptr<teleassist::ipc::dds::Domain> domain;
  std::unique_ptr<teleassist::ipc::dds::Participant> participant;
  std::unique_ptr<teleassist::ipc::dds::Writer<teleassist::ipc::OperatorInput>> operator_writer;
  if (plant) {
    namespace dds = teleassist::ipc::dds;
    const auto profile =
        config.ipc.dds.profile.empty() ? dds::default_profile() : config.ipc.dds.profile;
    domain = std::make_unique<dds::Domain>(static_cast<std::uint32_t>(config.ipc.dds.domain_id),
                                           profile);
    participant = std::make_unique<dds::Participant>(*domain);
    operator_writer = std::make_unique<dds::Writer<teleassist::ipc::OperatorInput>>(
        *participant, dds::kHilWriterIdentity);
    const auto refresh = std::chrono::nanoseconds(
        static_cast<std::int64_t>(config.safety.operator_input_lease_s * 1e9 / 5.0));
    publisher = std::thread([&, refresh] {
      std::uint64_t seen = 0;
      std::uint64_t published_sequence = 0;
      std::uint64_t published_recovery = 0;
      bool any = false;
      auto last = std::chrono::steady_clock::now();
      while (!done.load(std::memory_order_acquire)) {
        teleassist::ipc::OperatorInput value;
        // `busy` (every copy overlapped the tick's write) leaves `value` default-constructed:
        // deadman released, no ground truth. Publishing that stopped the controller (seen in the
        // PREEMPT_RT VM, where the tick preempts this thread); only a complete copy goes out.
        const auto r = operator_mailbox.read(value, seen);
        if (r == teleassist::ipc::MailboxRead::fresh || r == teleassist::ipc::MailboxRead::same) {
          const auto now = std::chrono::steady_clock::now();
          value.recovery_requests = recovery_requests.load(std::memory_order_relaxed);
          if (!any || value.sequence != published_sequence ||
              value.recovery_requests != published_recovery || now - last >= refresh) {
            try {
              operator_writer->write(value);
            } catch (const std::exception& e) {
              std::fprintf(stderr, "teleassist-hil: operator input not published: %s\n", e.what());
            }
            any = true;
            published_sequence = value.sequence;
            published_recovery = value.recovery_requests;
            last = now;
          }
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    });
  }

  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);

  const bool verbose = a.verbose || ::isatty(STDOUT_FILENO) == 1;
  timespec next{};
  ::clock_gettime(CLOCK_MONOTONIC, &next);
  const std::int64_t start_ns = to_ns(next);
  const std::int64_t end_ns =
      a.duration_s > 0.0 ? start_ns + static_cast<std::int64_t>(a.duration_s * 1e9) : -1;
  std::int64_t next_status_ns = start_ns + 1'000'000'000;
  std::vector<bool> applied(faults.size(), false);
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;
  std::uint64_t loops = 0;
  bool drives_enabled = false;
  while (!g_stop.load(std::memory_order_relaxed)) {
    const std::int64_t now = teleassist::drivers::monotonic_now_ns();
    if (end_ns >= 0 && now >= end_ns) break;
    for (std::size_t i = 0; i < faults.size(); ++i) {
      if (!applied[i] && now - start_ns >= static_cast<std::int64_t>(faults[i].at_s * 1e9)) {
        applied[i] = true;
        if (faults[i].kind == HilFaultKind::recover) {
          recovery_requests.fetch_add(1, std::memory_order_relaxed);
        } else {
          teleassist::hil_mocks::apply_hil_fault(host, faults[i]);
        }
      }
    }
    host.step(now);
    ++cycles;
    if (plant) {
      operator_mailbox.write(host.plant_outputs().operator_input);
      if (a.until_finished && plant->finished()) break;
      // --loop: when the drives leave operation enabled (a safe stop) or are all enabled again
      // (a recovery), the operator lets go and begins anew, as a person does; otherwise the
      // model's push builds up against the stopped robot and throws it out of the workspace at
      // the recovery.
      bool enabled = true;
      for (std::size_t d = 0; d < host.drive_count(); ++d) {
        enabled = enabled &&
                  host.drive(d).state() == teleassist::drivers::cia402::State::operation_enabled;
      }
      const bool restart = a.loop && (plant->finished() || enabled != drives_enabled);
      drives_enabled = enabled;
      if (restart) {
        // The next scenario (the next seed) from where this one left the devices: a new Plant
        // (built here, in the slack of this tick) whose clock starts at the next tick.
        ++loops;
        *plant = teleassist::hil_mocks::Plant(config, a.seed + loops, profile_name);
        host.restart_plant_clock();
      }
    }
    if (verbose && now >= next_status_ns) {
      // Once a second, in the slack of the cycle (the simulator is soft real time).
      next_status_ns += 1'000'000'000;
      std::string scenario;
      if (plant) {
        const auto& o = host.plant_outputs();
        const char* phase =
            o.phase_index >= 0 ? plant->phase(static_cast<std::size_t>(o.phase_index)).name : "-";
        scenario =
            fmt::format(" | phase {}/{} {} truth={} grasp={} |f_h|={:.1f}N |f_e|={:.1f}N{}",
                        o.phase_index + 1, plant->phase_count(), phase,
                        o.ground_truth_task == teleassist::ipc::kNoLabel
                            ? std::string("none")
                            : fmt::format("{}", static_cast<int>(o.ground_truth_task)),
                        o.grasped ? 1 : 0,
                        std::hypot(o.human_force_n[0], o.human_force_n[1], o.human_force_n[2]),
                        std::hypot(o.environment_force_n[0], o.environment_force_n[1],
                                   o.environment_force_n[2]),
                        o.finished ? " FINISHED" : "");
      }
      std::printf("t=%llds %s%s\n", static_cast<long long>((now - start_ns) / 1'000'000'000),
                  host.status_line().c_str(), scenario.c_str());
      std::fflush(stdout);
    }
    add_ns(next, kPeriodNs);
    const std::int64_t after = teleassist::drivers::monotonic_now_ns();
    if (after > to_ns(next)) {
      // Overrun: resume on the period grid after now, never catch up with a burst of ticks.
      const std::int64_t missed = (after - to_ns(next)) / kPeriodNs + 1;
      overruns += static_cast<std::uint64_t>(missed);
      add_ns(next, missed * kPeriodNs);
    }
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR) {
      if (g_stop.load(std::memory_order_relaxed)) break;
    }
  }

  done.store(true, std::memory_order_release);
  if (flusher.joinable()) flusher.join();
  if (publisher.joinable()) publisher.join();
  std::uint64_t dropped = 0;
  for (std::size_t b = 0; b < host.bus_count(); ++b) dropped += host.candump_dropped(b);
  const bool others = other_endpoints_alive(host);
  if (verbose) {
    std::printf("teleassist-hil: %llu cycles, %llu missed periods, %llu candump frames dropped\n",
                static_cast<unsigned long long>(cycles), static_cast<unsigned long long>(overruns),
                static_cast<unsigned long long>(dropped));
    if (plant) {
      const auto& o = host.plant_outputs();
      std::printf("teleassist-hil: scenario %s, %s (operator %s), last phase %d/%zu\n",
                  std::string(teleassist::config::to_string(plant->scenario())).c_str(),
                  plant->finished() ? "finished" : "not finished",
                  plant->operator_profile().name.c_str(), o.phase_index + 1, plant->phase_count());
      if (a.loop)
        std::printf("teleassist-hil: %llu scenario restarts (--loop)\n",
                    static_cast<unsigned long long>(loops));
    }
  }
  if (!a.keep_shm && !others) {
    // Our endpoints detach when `host` is destroyed; nobody else is attached, so the names go.
    for (const auto& name : shm_names(config)) teleassist::drivers::ShmCanPort::remove(name);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "teleassist-hil: the simulated JR3 sensors and CiA 402 drives of a configuration, on its\n"
      "CAN buses (shm: between processes), stepped at 1 kHz in real time. See docs/hil.md."};
  Args a;
  app.add_option("--config", a.config, "configuration file (YAML)")->required();
  app.add_option("--duration", a.duration_s, "seconds to run; 0 = until SIGINT/SIGTERM")
      ->default_val(0.0);
  app.add_option("--seed", a.seed, "seed of the force profile and the sensor noise")
      ->default_val(1);
  app.add_option("--candump", a.candump_dir, "record every bus to DIR/<bus>.log (candump -L)");
  app.add_option("--inject", a.inject,
                 "test hook: fault KIND[:BUS]@SECONDS (drive-fault, following-error, "
                 "heartbeat-loss, drive-silence, jr3-silence, jr3-reboot, jr3-frozen, bus-off, "
                 "bus-restart, error-passive, malformed, jr3-resume; recover: the operator "
                 "requests a recovery, scenario plant only); repeatable");
  auto* amplitude = app.add_option("--push-amplitude", a.push_amplitude_n,
                                   "scripted plant: peak operator push on the master sensor, N "
                                   "[0, 1000]")
                        ->default_val(10.0);
  auto* frequency = app.add_option("--push-frequency", a.push_frequency_hz,
                                   "scripted plant: frequency of the push, Hz [0, 50]")
                        ->default_val(0.2);
  auto* delay = app.add_option("--push-delay", a.push_delay_s,
                               "scripted plant: seconds without a push after the start, so the "
                               "JR3s zero with the handle released [0, 3600]")
                    ->default_val(0.0);
  app.add_option("--plant", a.plant,
                 "scripted (ForceProfile) | scenario (the simulation section's plant); default "
                 "scenario when the config has one and no --push-* option is given");
  app.add_option("--operator", a.operator_profile,
                 "scenario plant: operator profile (simulation.operator.profiles)");
  app.add_flag("--until-finished", a.until_finished,
               "scenario plant: exit when the scenario's last phase is done");
  app.add_flag("--loop", a.loop,
               "scenario plant, for endurance runs (scripts/soak.sh): start the scenario again "
               "(next seed) after its last phase and whenever the drives stop or are enabled "
               "again");
  app.add_flag("--verbose,-v", a.verbose, "status line every second even when not on a terminal");
  app.add_flag("--keep-shm", a.keep_shm, "leave the shm: segments in place at exit");
  app.add_flag("--allow-real-can", a.allow_real_can,
               "host the simulated nodes on socketcan: interfaces that are not vcan (a bench "
               "without a robot only; docs/hil.md)");
  return teleassist::config::run_program("teleassist-hil", app, argc, argv, [&] {
    a.push_given = amplitude->count() > 0 || frequency->count() > 0 || delay->count() > 0;
    return run(a);
  });
}
