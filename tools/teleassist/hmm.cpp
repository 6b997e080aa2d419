#include <fmt/format.h>
#include <fmt/ostream.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "teleassist/classifier_service/classifier.hpp"
#include "teleassist/classifier_service/hmm_sampling.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/classifier_service/model_selection.hpp"
#include "teleassist/config/error.hpp"
#include "teleassist/config/loader.hpp"

namespace teleassist::app {
namespace {

using classifier::Assistance;
using classifier::Task;

// Scores and log-likelihoods: 17 significant digits (≥ 12 promised), "-inf" when impossible.
std::string number(double v) {
  return fmt::format("{:.17g}", v);
}

[[noreturn]] void bad_argument(const std::string& option, const std::string& expected,
                               const std::string& got) {
  throw std::invalid_argument(fmt::format("{}: expected {}, got {}", option, expected, got));
}

Task parse_task(const std::string& option, const std::string& name) {
  if (auto t = classifier::task_from_string(name)) {
    return *t;
  }
  bad_argument(option, "one of idle, transportation, positioning, carrying", "'" + name + "'");
}

std::optional<Assistance> parse_assistance(const std::string& option, const std::string& name) {
  if (name.empty()) {
    return std::nullopt;
  }
  if (auto a = classifier::assistance_from_string(name)) {
    return *a;
  }
  bad_argument(option, "one of none, transportation, positioning, carrying, any", "'" + name + "'");
}

// The classifier a command works on: the one named by --assistance, or the only one.
classifier::TaskClassifierModel& pick_classifier(classifier::ModelSet& set,
                                                 const std::string& models_file,
                                                 const std::optional<Assistance>& assistance) {
  if (assistance) {
    for (auto& c : set.classifiers) {
      if (c.assistance == *assistance) {
        return c;
      }
    }
    bad_argument("--assistance", fmt::format("an assistance with a classifier in {}", models_file),
                 fmt::format("'{}'", classifier::to_string(*assistance)));
  }
  if (set.classifiers.size() != 1) {
    bad_argument("--assistance",
                 fmt::format("the assistance of one of the {} classifiers in {}",
                             set.classifiers.size(), models_file),
                 "nothing");
  }
  return set.classifiers.front();
}

classifier::TaskModel& pick_model(classifier::TaskClassifierModel& c, Task task,
                                  const std::string& models_file) {
  for (auto& m : c.models) {
    if (m.task == task) {
      return m;
    }
  }
  bad_argument("--task", fmt::format("a task with a model in {}", models_file),
               fmt::format("'{}'", classifier::to_string(task)));
}

classifier::SymbolSequence concatenate(const std::vector<classifier::SymbolSequence>& lines) {
  classifier::SymbolSequence all;
  for (const auto& l : lines) {
    all.insert(all.end(), l.begin(), l.end());
  }
  return all;
}

struct ScoreArgs {
  std::string models;
  std::string sequences;
  std::string assistance;
};

int run_score(const ScoreArgs& a) {
  auto set = classifier::read_model_file(a.models);
  auto& c = pick_classifier(set, a.models, parse_assistance("--assistance", a.assistance));
  const auto sequences = classifier::read_sequence_file(a.sequences, set.symbols());
  std::cout << "sequence,task,log_likelihood\n";
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    for (const auto& m : c.models) {
      std::cout << s << ',' << classifier::to_string(m.task) << ','
                << number(classifier::log_likelihood(m.hmm, sequences[s])) << '\n';
    }
  }
  return 0;
}

struct FitArgs {
  std::string models;
  std::string task;
  std::string sequences;
  std::string assistance;
  std::string out;
  int iterations = 0;
  double tolerance = 0.0;
  double emission_floor = 0.0;
};

int run_fit(const FitArgs& a) {
  const Task task = parse_task("--task", a.task);
  auto set = classifier::read_model_file(a.models);
  auto& c = pick_classifier(set, a.models, parse_assistance("--assistance", a.assistance));
  auto& model = pick_model(c, task, a.models);
  const int m = model.hmm.symbols();
  if (a.emission_floor * m >= 1.0) {
    bad_argument("--emission-floor", fmt::format("a floor below 1/M = {:g}", 1.0 / m),
                 number(a.emission_floor));
  }
  const auto sequences = classifier::read_sequence_file(a.sequences, m);
  if (sequences.empty()) {
    bad_argument("--sequences", "a file with at least one sequence", "'" + a.sequences + "'");
  }
  classifier::BaumWelchOptions options;
  options.max_iterations = a.iterations;
  options.tolerance = a.tolerance;
  options.emission_floor = a.emission_floor;
  const auto report = classifier::baum_welch(model.hmm, sequences, options);
  classifier::write_model_file(set, a.out);
  std::cout << "iteration,total_log_likelihood\n";
  for (std::size_t i = 0; i < report.total_log_likelihood.size(); ++i) {
    std::cout << i << ',' << number(report.total_log_likelihood[i]) << '\n';
  }
  return 0;
}

struct ClassifyArgs {
  std::string models;
  std::string stream;
  std::string score = "per_symbol";
  std::string assistance;
  std::string output;
  std::string truth;
};

int run_classify(const ClassifyArgs& a) {
  auto set = classifier::read_model_file(a.models);
  auto& c = pick_classifier(set, a.models, parse_assistance("--assistance", a.assistance));
  const auto mode =
      a.score == "raw" ? classifier::ScoreMode::raw : classifier::ScoreMode::per_symbol;
  const auto lines = classifier::read_sequence_file(a.stream, set.symbols());
  const auto stream = concatenate(lines);

  // --truth: one task name per stream line, labelling every symbol of that line.
  std::vector<Task> truth;
  if (!a.truth.empty()) {
    std::ifstream in(a.truth);
    if (!in) {
      throw config::ConfigErrors(config::ConfigError(a.truth, "", "a readable truth file",
                                                     "a file that cannot be opened"));
    }
    std::vector<Task> line_tasks;
    std::string word;
    while (in >> word) {
      line_tasks.push_back(parse_task(a.truth, word));
    }
    if (line_tasks.size() != lines.size()) {
      bad_argument(
          a.truth,
          fmt::format("one task name per sequence line of {} ({} lines)", a.stream, lines.size()),
          fmt::format("{} names", line_tasks.size()));
    }
    for (std::size_t l = 0; l < lines.size(); ++l) {
      truth.insert(truth.end(), lines[l].size(), line_tasks[l]);
    }
  }

  std::ofstream file;
  if (!a.output.empty()) {
    file.open(a.output, std::ios::trunc);
    if (!file) {
      throw std::runtime_error(fmt::format("{}: cannot open the output file", a.output));
    }
  }
  std::ostream& out = a.output.empty() ? std::cout : file;
  out << "index,symbol,best,second";
  for (const auto& m : c.models) {
    out << ',' << classifier::to_string(m.task);
  }
  out << '\n';

  classifier::IncrementalTaskClassifier engine(c);
  std::map<Task, std::pair<std::size_t, std::size_t>> per_task;  // correct, total
  for (std::size_t i = 0; i < stream.size(); ++i) {
    engine.push(stream[i]);
    const auto ranking = engine.ranking(mode);
    out << i << ',' << stream[i] << ',' << classifier::to_string(ranking.best()) << ','
        << classifier::to_string(ranking.second());
    for (const auto& m : c.models) {
      out << ',' << number(ranking.score_by_task[static_cast<std::size_t>(m.task)]);
    }
    out << '\n';
    if (!truth.empty()) {
      auto& [correct, total] = per_task[truth[i]];
      correct += ranking.best() == truth[i] ? 1U : 0U;
      ++total;
    }
  }
  if (!out) {
    throw std::runtime_error("cannot write the classification output");
  }
  if (!truth.empty()) {
    std::size_t correct = 0;
    for (const auto& [task, counts] : per_task) {
      correct += counts.first;
      std::cerr << fmt::format(
          "recognition rate {:<15} {:6.2f} % ({} of {} symbols)\n", classifier::to_string(task),
          100.0 * static_cast<double>(counts.first) / static_cast<double>(counts.second),
          counts.first, counts.second);
    }
    std::cerr << fmt::format(
        "recognition rate {:<15} {:6.2f} % ({} of {} symbols)\n", "all",
        stream.empty() ? 0.0
                       : 100.0 * static_cast<double>(correct) / static_cast<double>(stream.size()),
        correct, stream.size());
  }
  return 0;
}

struct TrainArgs {
  std::string config;                  // recognition.hmm of this file gives the defaults
  std::vector<std::string> sequences;  // TASK=FILE
  std::string out;
  std::string assistance = "any";
  std::vector<int> states{3, 4, 5, 6};
  int symbols = 0;
  int restarts = 5;
  int iterations = 100;
  double tolerance = 1e-6;
  double emission_floor = 1e-5;
  double validation_fraction = 0.1;
  std::uint64_t seed = 1;
};

// Options not given on the command line take their values from the configuration's
// recognition.hmm section.
void apply_config_defaults(TrainArgs& a, const CLI::App& cmd) {
  if (a.config.empty()) {
    return;
  }
  const auto hmm = config::load_configuration(a.config).recognition.hmm;
  const auto unset = [&cmd](const char* option) { return cmd.count(option) == 0; };
  if (unset("--states")) a.states = hmm.state_candidates;
  if (unset("--restarts")) a.restarts = hmm.restarts;
  if (unset("--iterations")) a.iterations = hmm.max_iterations;
  if (unset("--tolerance")) a.tolerance = hmm.tolerance;
  if (unset("--emission-floor")) a.emission_floor = hmm.emission_floor;
  if (unset("--validation-fraction")) a.validation_fraction = hmm.validation_fraction;
  if (unset("--seed")) a.seed = hmm.seed;
}

int run_train(const TrainArgs& a) {
  classifier::ModelSelectionOptions options;
  options.state_candidates = a.states;
  options.symbols = a.symbols;
  options.restarts = a.restarts;
  options.baum_welch.max_iterations = a.iterations;
  options.baum_welch.tolerance = a.tolerance;
  options.baum_welch.emission_floor = a.emission_floor;
  options.validation_fraction = a.validation_fraction;
  options.seed = a.seed;
  if (a.emission_floor * a.symbols >= 1.0) {
    bad_argument("--emission-floor", fmt::format("a floor below 1/M = {:g}", 1.0 / a.symbols),
                 number(a.emission_floor));
  }
  if (a.validation_fraction == 0.0 && a.states.size() > 1) {
    bad_argument(
        "--validation-fraction",
        "a fraction above 0 to choose between several state counts (or one --states value)", "0");
  }
  std::vector<classifier::TaskSequences> data;
  for (const auto& spec : a.sequences) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
      bad_argument("--sequences", "TASK=FILE", "'" + spec + "'");
    }
    const Task task = parse_task("--sequences", spec.substr(0, eq));
    for (const auto& d : data) {
      if (d.task == task) {
        bad_argument("--sequences", "each task once", "'" + spec.substr(0, eq) + "' twice");
      }
    }
    data.push_back({task, classifier::read_sequence_file(spec.substr(eq + 1), a.symbols)});
    if (data.back().sequences.empty()) {
      bad_argument("--sequences", "a file with at least one sequence", "'" + spec + "'");
    }
  }
  classifier::ModelSelectionReport report;
  const auto progress = [](const std::string& line) { std::cerr << "train: " << line << '\n'; };
  classifier::ModelSet set;
  set.header_comments.push_back("written by teleassist hmm train");
  set.classifiers.push_back(classifier::select_models(
      data, options, *parse_assistance("--assistance", a.assistance), &report, progress));
  classifier::write_model_file(set, a.out);

  std::cout << "states";
  for (const auto& d : data) {
    std::cout << ',' << classifier::to_string(d.task);
  }
  std::cout << ",validation_rate_percent,chosen\n";
  for (std::size_t i = 0; i < report.combinations.size(); ++i) {
    std::cout << i;
    for (const int n : report.combinations[i].states) {
      std::cout << ',' << n;
    }
    std::cout << ',' << fmt::format("{:.2f}", report.combinations[i].validation_rate) << ','
              << (i == report.chosen ? 1 : 0) << '\n';
  }
  std::cerr << fmt::format("train: chose states {} ({:.2f} % of {} validation sequences)\n",
                           fmt::join(report.combinations[report.chosen].states, ","),
                           report.combinations[report.chosen].validation_rate,
                           report.validation_sequences);
  return 0;
}

struct SampleArgs {
  std::string models;
  std::string task;
  std::string assistance;
  int count = 1;
  double length_median = 40.0;
  double length_stddev = 0.0;
  std::uint64_t seed = 1;
};

int run_sample(const SampleArgs& a) {
  const Task task = parse_task("--task", a.task);
  auto set = classifier::read_model_file(a.models);
  auto& c = pick_classifier(set, a.models, parse_assistance("--assistance", a.assistance));
  const auto& model = pick_model(c, task, a.models);
  std::mt19937_64 rng(a.seed);
  for (int i = 0; i < a.count; ++i) {
    const double l =
        std::round(a.length_median + a.length_stddev * classifier::standard_normal(rng));
    const auto length = static_cast<std::size_t>(std::clamp(l, 1.0, 1e8));
    const auto seq = classifier::sample_sequence(model.hmm, length, rng);
    std::cout << fmt::format("{}\n", fmt::join(seq, " "));
  }
  return 0;
}

}  // namespace

void add_hmm_commands(CLI::App& app, std::function<int()>& run) {
  auto* hmm = app.add_subcommand("hmm", "Discrete-HMM commands on model and sequence files");
  hmm->require_subcommand(1);

  auto score = std::make_shared<ScoreArgs>();
  auto* s =
      hmm->add_subcommand("score", "log P(O|λ) of every sequence under every task model (CSV)");
  s->add_option("--models", score->models, "model file")->required();
  s->add_option("--sequences", score->sequences, "symbol sequence file")->required();
  s->add_option(
      "--assistance", score->assistance,
      "classifier to use when the file has several (none|transportation|positioning|carrying|any)");
  s->callback([&run, score] { run = [score] { return run_score(*score); }; });

  auto fit = std::make_shared<FitArgs>();
  auto* f = hmm->add_subcommand(
      "fit", "Re-estimate one task model by Baum-Welch and write the model file");
  f->add_option("--models", fit->models, "model file")->required();
  f->add_option("--task", fit->task, "task whose model is re-estimated")->required();
  f->add_option("--sequences", fit->sequences, "training sequence file")->required();
  f->add_option("--iterations", fit->iterations, "maximum Baum-Welch steps")
      ->required()
      ->check(CLI::Range(0, 100000));
  f->add_option(
       "--tolerance", fit->tolerance,
       "stop when the total log-likelihood improves by less than T relative; 0 = exactly K steps")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  f->add_option("--emission-floor", fit->emission_floor,
                "every emission probability ≥ P after each step (0 = none; P·M < 1)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  f->add_option("--assistance", fit->assistance, "classifier to use when the file has several");
  f->add_option("--out", fit->out, "model file to write")->required();
  f->callback([&run, fit] { run = [fit] { return run_fit(*fit); }; });

  auto classify = std::make_shared<ClassifyArgs>();
  auto* c = hmm->add_subcommand("classify", "Classify a symbol stream symbol by symbol (CSV)");
  c->add_option("--models", classify->models, "model file")->required();
  c->add_option("--stream", classify->stream, "symbol stream (one sequence, may span lines)")
      ->required();
  c->add_option("--score", classify->score, "window score")
      ->check(CLI::IsMember({"per_symbol", "raw"}))
      ->capture_default_str();
  c->add_option("--assistance", classify->assistance,
                "classifier to use when the file has several");
  c->add_option("--output", classify->output, "write the CSV here instead of stdout");
  c->add_option("--truth", classify->truth,
                "task name per stream line; prints recognition rates on stderr");
  c->callback([&run, classify] { run = [classify] { return run_classify(*classify); }; });

  auto train = std::make_shared<TrainArgs>();
  auto* t = hmm->add_subcommand(
      "train",
      "Train one classifier from labelled sequences with state-count selection (THMS §IV-B)");
  t->add_option(
      "--config", train->config,
      "configuration whose recognition.hmm section gives the defaults of the options below");
  t->add_option("--sequences", train->sequences, "TASK=FILE, once per task")->required();
  t->add_option("--symbols", train->symbols, "alphabet size M")
      ->required()
      ->check(CLI::Range(1, 1 << 24));
  t->add_option("--states", train->states, "candidate state counts")
      ->delimiter(',')
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  t->add_option("--restarts", train->restarts, "random restarts per model")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  t->add_option("--iterations", train->iterations, "maximum Baum-Welch steps")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  t->add_option("--tolerance", train->tolerance, "relative stopping tolerance")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  t->add_option("--emission-floor", train->emission_floor, "emission floor")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  t->add_option("--validation-fraction", train->validation_fraction, "share of sequences held out")
      ->check(CLI::Range(0.0, 0.9))
      ->capture_default_str();
  t->add_option("--seed", train->seed, "random seed")->capture_default_str();
  t->add_option("--assistance", train->assistance, "assistance the data was recorded under")
      ->check(CLI::IsMember({"none", "transportation", "positioning", "carrying", "any"}))
      ->capture_default_str();
  t->add_option("--out", train->out, "model file to write")->required();
  t->callback([&run, train, t] {
    run = [train, t] {
      apply_config_defaults(*train, *t);
      return run_train(*train);
    };
  });

  auto sample = std::make_shared<SampleArgs>();
  auto* p = hmm->add_subcommand("sample", "Draw symbol sequences from a task model");
  p->add_option("--models", sample->models, "model file")->required();
  p->add_option("--task", sample->task, "task model to sample")->required();
  p->add_option("--assistance", sample->assistance, "classifier to use when the file has several");
  p->add_option("--count", sample->count, "number of sequences")
      ->check(CLI::Range(1, 10000000))
      ->capture_default_str();
  p->add_option("--length-median", sample->length_median, "median sequence length")
      ->check(CLI::Range(1.0, 1e7))
      ->capture_default_str();
  p->add_option("--length-stddev", sample->length_stddev, "standard deviation of the length")
      ->check(CLI::Range(0.0, 1e7))
      ->capture_default_str();
  p->add_option("--seed", sample->seed, "random seed")->capture_default_str();
  p->callback([&run, sample] { run = [sample] { return run_sample(*sample); }; });
}

}  // namespace teleassist::app
