// `teleassist eval --config C --models MODELS --trials N --seed S --out DIR`: the evaluation of
// AGR §3.2 in lock-step simulation (DESIGN §3.6, §10; docs/evaluation.md, docs/cli.md). Runs N
// trials without correction (classical, judged by the raw label), N with correction (judged by
// the corrected label; also the assisted group of the task-performance figures) and N without
// any assistance (unassisted), all on the seeds S … S+N−1, so the groups meet the same
// operators and phase timings. Writes the recordings to DIR/recordings/<group>/, then
// report.json, report.md and the plots to DIR.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "teleassist/classifier_service/classifier_service.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/hil_mocks/evaluation.hpp"
#include "teleassist/hil_mocks/lockstep.hpp"
#include "teleassist/hil_mocks/report.hpp"
#include "teleassist/ipc/recording.hpp"

namespace teleassist::app {
namespace {

namespace fs = std::filesystem;

struct EvalArgs {
  std::string config;
  std::string models;
  std::size_t trials = 25;
  std::uint64_t seed = 1;
  std::string out;
  std::string score;
  OperatorSelection operator_selection;  // --operator, --population N, --population-seed
  unsigned jobs = 0;
  double max_duration_s = 600.0;
  bool no_plots = false;
  bool no_unassisted = false;  // --no-unassisted: classical and correction only
  hil_mocks::EvaluationOptions options;
};

struct Group {
  std::string name;
  bool correction = false;
  std::optional<config::ForcedAssistance> assistance;  // nullopt: automatic
  std::vector<hil_mocks::Trial> trials;
};

int run_eval(const EvalArgs& a) {
  const config::Configuration config = config::load_configuration(a.config);
  if (!config.simulation.present) {
    throw std::invalid_argument(
        fmt::format("{}: simulation: expected a simulation section (the plant and operator of the "
                    "lock-step trials), got none",
                    a.config));
  }
  const classifier::ModelSet models = classifier::read_model_file(a.models);
  if (const std::string mismatch = classifier::check_alphabet(config.recognition.features, models);
      !mismatch.empty()) {
    throw std::invalid_argument("--models: " + mismatch);
  }
  std::optional<config::ScoreMode> score;
  if (!a.score.empty()) {
    for (const auto& n : config::kScoreModeNames) {
      if (n.name == a.score) score = n.value;
    }
    if (!score) {
      throw std::invalid_argument(
          fmt::format("--score: expected per_symbol or raw, got '{}'", a.score));
    }
  }
  const OperatorSelection& who = a.operator_selection;
  const std::uint64_t population_seed = who.population_seed_or(a.seed);
  const std::size_t trials = who.population > 0 ? who.population : a.trials;
  // No evaluation on what the models were trained on (docs/training.md, seed ranges).
  if (const std::string overlap = classifier::training_seed_overlap(
          models, a.seed, trials,
          who.population > 0 ? std::optional<std::uint64_t>(population_seed) : std::nullopt);
      !overlap.empty()) {
    throw std::invalid_argument(
        fmt::format("--seed: expected evaluation seeds disjoint from the training seeds of {} "
                    "(training_seeds), got {}",
                    a.models, overlap));
  }
  std::vector<Group> groups;
  groups.push_back({"classical", false, std::nullopt, {}});
  groups.push_back({"correction", true, std::nullopt, {}});
  if (!a.no_unassisted) {
    groups.push_back({"unassisted", false, config::ForcedAssistance::none, {}});
  }
  for (auto& g : groups) {
    g.trials.resize(trials);
    fs::create_directories(fs::path(a.out) / "recordings" / g.name);
  }

  // Trials are independent (each has its own in-process buses, plant and classifier): a pool of
  // `jobs` threads takes them in order; the results do not depend on the pool size.
  const std::size_t total = groups.size() * trials;
  std::vector<std::vector<hil_mocks::TrialSafety>> safety(
      groups.size(), std::vector<hil_mocks::TrialSafety>(trials));
  const unsigned jobs =
      std::max(1U, std::min<unsigned>(a.jobs > 0 ? a.jobs : std::thread::hardware_concurrency(),
                                      static_cast<unsigned>(total)));
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::mutex report_mutex;
  std::exception_ptr failure;
  const auto start = std::chrono::steady_clock::now();
  const bool tty = ::isatty(STDERR_FILENO) == 1;
  auto worker = [&] {
    for (std::size_t job = next++; job < total; job = next++) {
      Group& g = groups[job / trials];
      const std::size_t i = job % trials;
      try {
        hil_mocks::LockstepOptions o;
        o.seed = a.seed + i;
        o.correction = g.correction;
        o.assistance = g.assistance;
        o.models = &models;
        o.score = score;
        o.operator_profile = who.profile;
        if (who.population > 0) {
          // Operator i of the population, the same in every group.
          o.drawn_operator = config::draw_operator(config.simulation.operator_model.population,
                                                   population_seed, i);
        }
        o.max_duration_s = a.max_duration_s;
        hil_mocks::TrialResult r = hil_mocks::run_lockstep_trial(config, o);
        const fs::path file =
            fs::path(a.out) / "recordings" / g.name / hil_mocks::trial_file_name(i);
        r.recording = file;
        hil_mocks::write_trial_recording(r);
        safety[job / trials][i] = r.safety;
        const std::lock_guard<std::mutex> lock(report_mutex);
        const std::size_t k = ++done;
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::fprintf(stderr,
                     "%s[%zu/%zu] %-10s trial %zu (seed %llu): %.1f s simulated in %.1f s "
                     "(%.0fx), %s, %llu labels, %llu safe stops; elapsed %.0f s, about %.0f s "
                     "left%s",
                     tty ? "\r\033[K" : "", k, total, g.name.c_str(), i,
                     static_cast<unsigned long long>(o.seed), r.simulated_s, r.wall_s,
                     r.wall_s > 0.0 ? r.simulated_s / r.wall_s : 0.0,
                     r.finished ? "finished" : "NOT finished",
                     static_cast<unsigned long long>(r.counters.labels_accepted),
                     static_cast<unsigned long long>(r.counters.safe_stops), elapsed,
                     elapsed / static_cast<double>(k) * static_cast<double>(total - k),
                     tty && k < total ? "" : "\n");
        std::fflush(stderr);
        g.trials[i] = {file.string(), std::move(r.rows)};
      } catch (...) {
        const std::lock_guard<std::mutex> lock(report_mutex);
        if (!failure) failure = std::current_exception();
        next = total;
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < jobs; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  hil_mocks::EvaluationInput input;
  input.classical = std::move(groups[0].trials);
  input.correction = std::move(groups[1].trials);
  input.assisted = input.correction;  // the assisted runs are the system as deployed
  if (groups.size() > 2) input.unassisted = std::move(groups[2].trials);
  hil_mocks::EvaluationResult result = hil_mocks::evaluate(input, a.options);
  for (std::size_t k = 0; k < groups.size(); ++k) {
    result.safety.push_back({groups[k].name, std::move(safety[k])});
  }
  hil_mocks::ReportOptions options;
  options.plots = !a.no_plots;
  options.timeline = input.correction.front().rows;
  options.timeline_name = fs::path(input.correction.front().name).filename().string();
  std::cout << hil_mocks::report_summary(result) << hil_mocks::safety_summary(result);
  const hil_mocks::ReportFiles files = hil_mocks::write_report(result, a.out, options);
  std::cout << "wrote " << files.json.string() << ", " << files.markdown.string();
  for (const auto& p : files.plots) std::cout << ", " << p.string();
  std::cout << "\nrecordings in " << (fs::path(a.out) / "recordings").string() << '\n';
  return 0;
}

}  // namespace

void add_eval_command(CLI::App& app, std::function<int()>& run) {
  auto args = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand(
      "eval",
      "Evaluate the method in lock-step simulation: N classical, N correction and N unassisted "
      "trials, then report.json, report.md and PNG plots (AGR §3.2)");
  cmd->add_option("--config", args->config, "configuration with a simulation section")->required();
  cmd->add_option("--models", args->models, "model file (teleassist-models/1)")->required();
  auto* trials = cmd->add_option("--trials", args->trials, "trials per group")
                     ->check(CLI::Range(std::size_t{1}, std::size_t{10000}))
                     ->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of the first trial (trial i uses seed + i)")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "output directory (created if needed)")->required();
  cmd->add_option("--score", args->score,
                  "per_symbol or raw (default: recognition.classifier.score of the config)");
  add_operator_options(*cmd, trials, args->operator_selection, 10000, " per group");
  cmd->add_option("--jobs", args->jobs, "trials run in parallel (0 = one per CPU)")
      ->capture_default_str();
  cmd->add_option("--max-duration", args->max_duration_s, "cap on simulated seconds per trial")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--exclusion", args->options.exclusion_s,
                  "seconds left out before and after every ground-truth change")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--no-plots", args->no_plots, "write report.json and report.md only");
  cmd->add_flag("--no-unassisted", args->no_unassisted,
                "skip the unassisted group (recognition figures only, a third less time; no "
                "task-performance comparison)");
  cmd->callback([&run, args] { run = [args] { return run_eval(*args); }; });
}

}  // namespace teleassist::app
