// `teleassist simulate`: N lock-step trials of a configuration (hil_mocks/lockstep.hpp), one
// recording per trial (trial_000.csv, …), progress on stderr, a summary on stdout
// (docs/simulation.md, docs/cli.md).
#include <fmt/format.h>
#include <unistd.h>

#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/hil_mocks/lockstep.hpp"
#include "teleassist/rt_core/safety_supervisor.hpp"

namespace teleassist::app {
namespace {

struct SimulateArgs {
  std::string config;
  std::size_t trials = 0;
  std::string seed;
  std::string assistance = "auto";
  std::string correction;  // empty = as configured
  std::string models;      // empty = recognition.classifier.models of the configuration
  OperatorSelection operator_selection;  // --operator, --population N, --population-seed
  double max_duration_s = 600.0;
  std::string out;
};

[[noreturn]] void bad_argument(const std::string& option, const std::string& expected,
                               const std::string& got) {
  throw std::invalid_argument(fmt::format("{}: expected {}, got '{}'", option, expected, got));
}

config::ForcedAssistance parse_assistance(const std::string& text) {
  for (const auto& n : config::kForcedAssistanceNames) {
    if (text == n.name) return n.value;
  }
  bad_argument("--assistance", "one of auto, none, transportation, positioning, carrying", text);
}

std::optional<bool> parse_correction(const std::string& text) {
  if (text.empty()) return std::nullopt;
  if (text == "on") return true;
  if (text == "off") return false;
  bad_argument("--correction", "on or off", text);
}

int run_simulate(const SimulateArgs& a) {
  const std::uint64_t seed = parse_seed(a.seed, "--seed");
  const OperatorSelection& who = a.operator_selection;
  if (a.trials == 0 && who.population == 0) {
    throw std::invalid_argument("--trials is required (or --population N)");
  }
  hil_mocks::LockstepOptions options;
  const std::uint64_t population_seed = who.population_seed_or(seed);
  if (who.population > 0) options.population_seed = population_seed;
  const std::size_t trials = who.population > 0 ? who.population : a.trials;
  options.assistance = parse_assistance(a.assistance);
  options.correction = parse_correction(a.correction);
  if (!(a.max_duration_s > 0.0 && a.max_duration_s <= 1e6)) {
    bad_argument("--max-duration", "a number of seconds in (0, 1e6]",
                 fmt::format("{}", a.max_duration_s));
  }
  options.max_duration_s = a.max_duration_s;
  options.operator_profile = who.profile;
  const config::Configuration cfg = config::load_configuration(a.config);

  std::optional<classifier::ModelSet> models;
  std::string models_file = a.models;
  if (models_file.empty() && cfg.recognition.classifier.models) {
    models_file = cfg.recognition.classifier.models->string();
  }
  if (!models_file.empty() && models_file != "none") {
    models = classifier::read_model_file(models_file);
    options.models = &*models;
  } else {
    std::cerr << "teleassist simulate: no models (--models none or none configured): no "
                 "classifier, no labels\n";
  }

  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  options.progress = [terminal](const hil_mocks::TrialProgress& p) {
    const double speed = p.wall_s > 0.0 ? p.simulated_s / p.wall_s : 0.0;
    if (terminal) {
      std::cerr << fmt::format("\rtrial {}/{}: {:.1f} s simulated, {:.1f}x real time   ",
                               p.trial + 1, p.trials, p.simulated_s, speed);
      if (p.done && p.trial + 1 == p.trials) std::cerr << '\n';
    } else if (p.done) {
      std::cerr << fmt::format("trial {}/{}: {:.1f} s simulated, {:.1f}x real time\n", p.trial + 1,
                               p.trials, p.simulated_s, speed);
    }
  };

  std::vector<hil_mocks::TrialResult> results;
  try {
    results = hil_mocks::run_trials(cfg, options, trials, seed, a.out);
  } catch (const std::invalid_argument& e) {
    // What the runner rejects is this command's input (models, operator profile, options).
    throw std::invalid_argument(fmt::format("{} (config {})", e.what(), a.config));
  }

  double simulated = 0.0;
  double wall = 0.0;
  std::size_t finished = 0;
  hil_mocks::TrialCounters total;
  std::cout
      << "trial,seed,file,finished,simulated_s,wall_s,labels_accepted,labels_rejected,"
         "events,safe_stops,first_cause,max_environment_force_n,max_slave_speed_m_per_s,"
         "max_commanded_speed_m_per_s,min_network_energy_j,min_scaled_network_energy_j,operator\n";
  for (std::size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    const auto& k = r.counters;
    simulated += r.simulated_s;
    wall += r.wall_s;
    finished += r.finished ? 1 : 0;
    total.labels_accepted += k.labels_accepted;
    total.labels_rejected += k.labels_rejected;
    total.events += k.events;
    total.safe_stops += k.safe_stops;
    std::cout << fmt::format(
        "{},{},{},{},{:.3f},{:.3f},{},{},{},{},{},{:.1f},{:.3f},{:.3f},{:.4f},{:.4f},{}\n", i,
        r.seed, r.recording.filename().string(), r.finished ? "yes" : "no", r.simulated_s, r.wall_s,
        k.labels_accepted, k.labels_rejected, k.events, k.safe_stops,
        k.safe_stops > 0
            ? std::string(rt_core::to_string(static_cast<rt_core::SafetyCause>(k.first_cause)))
            : std::string("none"),
        r.safety.max_environment_force_n, r.safety.max_slave_speed_m_per_s,
        r.safety.max_commanded_speed_m_per_s, r.safety.min_network_energy_j,
        r.safety.min_scaled_network_energy_j,
        r.operator_profile.name.empty() ? std::string("none") : r.operator_profile.name);
  }
  std::cout << fmt::format(
      "# {} trials ({} finished), {:.1f} s simulated in {:.1f} s wall: {:.1f}x real time; "
      "labels {} accepted, {} rejected; {} safe stops; recordings in {}\n",
      results.size(), finished, simulated, wall, wall > 0.0 ? simulated / wall : 0.0,
      total.labels_accepted, total.labels_rejected, total.safe_stops, a.out);
  return 0;
}

}  // namespace

void add_simulate_command(CLI::App& app, std::function<int()>& run) {
  auto args = std::make_shared<SimulateArgs>();
  auto* s = app.add_subcommand(
      "simulate",
      "Lock-step simulation: N seeded trials of controller, simulated CAN nodes, plant and "
      "classifier in one process, one recording CSV per trial");
  s->add_option("--config", args->config, "configuration file (YAML)")->required();
  auto* trials = s->add_option("--trials", args->trials, "number of trials")
                     ->check(CLI::Range(std::size_t{1}, std::size_t{100000}));
  s->add_option("--seed", args->seed, "seed of trial 0 (trial i uses seed + i)")->required();
  s->add_option("--assistance", args->assistance,
                "auto (the classified task's law), none, or a task whose law is fixed while an "
                "object is held")
      ->capture_default_str();
  s->add_option("--correction", args->correction,
                "on or off: the agreement criterion and correction (default: as configured)");
  s->add_option("--models", args->models,
                "model file (default: recognition.classifier.models; none = no classifier)");
  add_operator_options(*s, trials, args->operator_selection, 100000, "");
  s->add_option("--max-duration", args->max_duration_s, "cap on each trial's simulated seconds")
      ->capture_default_str();
  s->add_option("--out", args->out, "directory for trial_000.csv, …")->required();
  s->callback([&run, args] { run = [args] { return run_simulate(*args); }; });
}

}  // namespace teleassist::app
