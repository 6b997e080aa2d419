#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/classifier_service/training_pipeline.hpp"
#include "teleassist/config/loader.hpp"

namespace teleassist::app {
namespace {

struct TrainArgs {
  std::string config;
  std::string recordings;
  std::string out;
  std::string mode;  // empty: recognition.classifier.mode of the configuration
  std::uint64_t seed = 0;
  bool seed_given = false;
  classifier::TrainingOptions options;
};

// "sequences <task> <assistance>: N, symbols M, S symbols/s" per (task, assistance).
void print_sequence_summary(const classifier::TrainingReport& report, double sample_period_s) {
  for (const auto& s : report.sequence_summary) {
    const double seconds = static_cast<double>(s.rows) * sample_period_s;
    std::cout << fmt::format("sequences {} {}: {}, symbols {}, {:.2f} symbols/s\n",
                             classifier::to_string(s.task), classifier::to_string(s.assistance),
                             s.sequences, s.symbols,
                             seconds > 0.0 ? static_cast<double>(s.symbols) / seconds : 0.0);
  }
}

int run_train(const TrainArgs& a) {
  const auto configuration = config::load_configuration(a.config);
  classifier::TrainingOptions options = a.options;
  options.mode = a.mode.empty()               ? configuration.recognition.classifier.mode
                 : a.mode == "per_assistance" ? classifier::ClassifierMode::per_assistance
                                              : classifier::ClassifierMode::pooled;
  options.seed = a.seed_given ? a.seed : configuration.recognition.hmm.seed;
  const auto progress = [](const std::string& line) { std::cerr << "train: " << line << '\n'; };
  progress(fmt::format("reading {}", a.recordings));
  const auto trials = classifier::read_training_directory(a.recordings);
  classifier::TrainingReport report;
  const auto models = classifier::train_models(trials, configuration, options, &report, progress);
  classifier::write_model_file(models, a.out);
  progress(fmt::format("wrote {}", a.out));

  // Summary: one line per fact, "key: value", stable for scripts.
  std::cout << fmt::format("recordings: {}\nrows: {}\nmode: {}\nseed: {}\n", report.trials,
                           report.rows, config::to_string(options.mode), options.seed);
  std::cout << fmt::format("sequences: {}\nskipped_short_sequences: {}\n",
                           report.cut.sequences.size(), report.cut.skipped_short);
  print_sequence_summary(report, configuration.scenario.sample_period_s());
  for (const auto& c : report.classifiers) {
    const auto& chosen = c.selection.combinations[c.selection.chosen];
    std::string states;
    for (std::size_t r = 0; r < report.tasks.size(); ++r) {
      states += fmt::format("{}{}={}/{}", r ? " " : "", classifier::to_string(report.tasks[r]),
                            chosen.states[r], c.sequences_per_task[r]);
    }
    std::cout << fmt::format("classifier {}: states/sequences {}, validation {:.2f} %\n",
                             classifier::to_string(c.assistance), states, chosen.validation_rate);
  }
  for (const auto& why : report.skipped_assistances) {
    std::cout << "skipped " << why << '\n';
  }
  for (const auto& c : report.agreement.criteria) {
    const char* basis = c.basis == classifier::AgreementBasis::separated      ? "learnt"
                        : c.basis == classifier::AgreementBasis::switched_off ? "switched off"
                                                                              : "configured";
    std::cout << fmt::format(
        "agreement {}: {:.6g} ({}, balanced accuracy {})\n", c.name, c.chosen, basis,
        c.balanced_accuracy ? fmt::format("{:.1f} %", 100.0 * *c.balanced_accuracy) : "n/a");
  }
  std::cout << "out: " << a.out << '\n';
  return 0;
}

}  // namespace

void add_train_command(CLI::App& app, std::function<int()>& run) {
  auto args = std::make_shared<TrainArgs>();
  auto* t = app.add_subcommand(
      "train",
      "Train a model file (thresholds, hysteresis, HMMs, agreement thresholds) from recordings");
  t->add_option("--config", args->config,
                "configuration (YAML); its recognition section "
                "gives the training parameters")
      ->required();
  t->add_option("--recordings", args->recordings,
                "directory of recordings (*.csv, teleassist-recording/1)")
      ->required();
  t->add_option("--out", args->out, "model file to write")->required();
  t->add_option("--seed", args->seed, "random seed (default: recognition.hmm.seed)");
  t->add_option("--mode", args->mode,
                "pooled (one classifier) or per_assistance (one per active assistance); "
                "default: recognition.classifier.mode")
      ->check(CLI::IsMember({"pooled", "per_assistance"}));
  auto& o = args->options;
  t->add_option("--steady-speed", o.steady_speed_m_per_s, "steady state: |v_m| below this, m/s")
      ->check(CLI::Range(1e-12, 1e3))
      ->capture_default_str();
  t->add_option("--steady-min-duration", o.steady_min_duration_s,
                "steady state: for at least this long within one task segment, s")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  t->add_option("--transition-exclusion", o.transition_exclusion_s,
                "agreement thresholds: ignore this long at both ends of a segment, s")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  t->add_option("--min-sequence-length", o.min_sequence_length,
                "skip task executions with fewer symbols")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  t->add_option("--min-sequences", o.min_sequences_per_task,
                "sequences of every task a classifier needs")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  t->callback([&run, args, t] {
    args->seed_given = t->count("--seed") > 0;
    run = [args] { return run_train(*args); };
  });
}

}  // namespace teleassist::app
