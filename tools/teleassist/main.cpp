// teleassist — the offline tool: configuration check, HMM commands, CAN capture decoding,
// training, the lock-step simulation and evaluation reports (DESIGN §10), the operator console
// and the preflight; one file per command in this folder.
// Exit codes: 0 success, 2 bad input (arguments, configuration, model, sequence or recording
// files), 1 any other failure.

#include <CLI/CLI.hpp>
#include <functional>

#include "commands.hpp"
#include "teleassist/config/program_main.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "teleassist: offline tool of the teleassist haptic teleoperation controller.\n"
      "Checks configurations, trains, scores and runs the task-recognition HMMs, decodes\n"
      "CAN captures, runs lock-step simulations and writes evaluation reports; the operator\n"
      "console and the robot PC's preflight checks."};
  app.require_subcommand(1);
  app.fallthrough(false);

  std::function<int()> run;
  teleassist::app::add_check_config_command(app, run);
  teleassist::app::add_hmm_commands(app, run);
  teleassist::app::add_can_commands(app, run);
  teleassist::app::add_train_command(app, run);
  teleassist::app::add_report_command(app, run);
  teleassist::app::add_eval_command(app, run);
  teleassist::app::add_simulate_command(app, run);
  teleassist::app::add_console_command(app, run);
  teleassist::app::add_preflight_command(app, run);

  return teleassist::config::run_program("teleassist", app, argc, argv,
                                         [&] { return run ? run() : 2; });
}
