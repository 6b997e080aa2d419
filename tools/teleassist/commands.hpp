#pragma once
// The commands of the `teleassist` tool, one source file each (DESIGN §10, formats and exit
// codes in docs/cli.md). Each add_* registers its subcommand(s) on `app`; the chosen command's
// action is stored in `run` and returns the process exit code.

#include <CLI/CLI.hpp>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace teleassist::app {

// A seed option's value: digits only (CLI11 would wrap "-1" into 2^64 − 1). Throws
// std::invalid_argument naming `option` (operator_options.cpp).
[[nodiscard]] std::uint64_t parse_seed(const std::string& text, const std::string& option);

// The operator options of `simulate` and `eval` (operator_options.cpp, docs/cli.md): --operator,
// --population N (excludes `trials` and --operator) and --population-seed.
struct OperatorSelection {
  std::string profile;          // --operator; empty = simulation.operator.profile
  std::size_t population = 0;   // --population N; 0 = not given
  std::string population_seed;  // --population-seed; empty = not given
  // The population seed: --population-seed, else `seed`. Throws std::invalid_argument when it is
  // not a whole number or was given without --population.
  [[nodiscard]] std::uint64_t population_seed_or(std::uint64_t seed) const;
};
// `per` completes "N trials…" in the help (" per group" for eval).
void add_operator_options(CLI::App& command, CLI::Option* trials, OperatorSelection& selection,
                          std::size_t max_trials, const std::string& per);

// `check-config CONFIG` (check_config.cpp).
void add_check_config_command(CLI::App& app, std::function<int()>& run);
// `hmm score|fit|classify|train|sample` (hmm.cpp).
void add_hmm_commands(CLI::App& app, std::function<int()>& run);
// `can decode` (can.cpp).
void add_can_commands(CLI::App& app, std::function<int()>& run);
// `train`: HMMs and thresholds from recordings (train.cpp, docs/training.md).
void add_train_command(CLI::App& app, std::function<int()>& run);
// `report`: the evaluation report of recorded trials (report.cpp, docs/evaluation.md).
void add_report_command(CLI::App& app, std::function<int()>& run);
// `eval`: lock-step trials (classical, correction, unassisted) and their report (eval.cpp).
void add_eval_command(CLI::App& app, std::function<int()>& run);
// `simulate`: lock-step trials to recordings (simulate.cpp, docs/simulation.md).
void add_simulate_command(CLI::App& app, std::function<int()>& run);
// `console`: the operator console on a terminal (console.cpp, console_model.hpp).
void add_console_command(CLI::App& app, std::function<int()>& run);
// `preflight`: the robot PC's readiness checks with their fixes (preflight.cpp).
void add_preflight_command(CLI::App& app, std::function<int()>& run);

}  // namespace teleassist::app
