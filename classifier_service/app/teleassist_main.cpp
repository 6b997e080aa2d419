// teleassist — the offline tool: configuration check, HMM commands, CAN capture decoding,
// training, the lock-step simulation and evaluation reports (DESIGN §10).
// Exit codes: 0 success, 2 bad input (arguments, configuration, model, sequence or recording
// files), 1 any other failure.

#include <CLI/CLI.hpp>
#include <exception>
#include <functional>
#include <iostream>

#include "can_commands.hpp"
#include "eval_command.hpp"
#include "hmm_commands.hpp"
#include "report_command.hpp"
#include "simulate_command.hpp"
#include "teleassist/config/check_config.hpp"
#include "teleassist/config/error.hpp"
#include "teleassist/config/program_main.hpp"
#include "train_command.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "teleassist: offline tool of the teleassist haptic teleoperation controller.\n"
      "Checks configurations, trains, scores and runs the task-recognition HMMs, decodes\n"
      "CAN captures, runs lock-step simulations and writes evaluation reports."};
  app.require_subcommand(1);
  app.fallthrough(false);

  std::function<int()> run;
  std::string config_file;
  auto* check = app.add_subcommand(
      "check-config", "Validate a configuration file and print it with every default filled in");
  check->add_option("CONFIG", config_file, "configuration file (YAML)")->required();
  check->callback([&] {
    run = [&] { return teleassist::config::check_config_main(config_file, std::cout, std::cerr); };
  });
  teleassist::app::add_hmm_commands(app, run);
  teleassist::app::add_can_commands(app, run);
  teleassist::app::add_train_command(app, run);
  teleassist::app::add_report_command(app, run);
  teleassist::app::add_eval_command(app, run);
  teleassist::app::add_simulate_command(app, run);

  return teleassist::config::run_program("teleassist", app, argc, argv,
                                         [&] { return run ? run() : 2; });
}
