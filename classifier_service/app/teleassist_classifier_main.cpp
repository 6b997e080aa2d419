// teleassist-classifier — the classifier process [DESIGN §7, §10]: reads the RT process's event
// stream (shared memory, or DDS for a remote classifier), answers every feature event with a
// TaskLabel on rt/teleassist/task_label and publishes adapted thresholds on
// rt/teleassist/thresholds. The process is run_classifier_process() (classifier_process.hpp),
// its loop run_service_loop() (service_loop.hpp); this file only parses the options.
// Exit codes: 0 success (also after SIGINT/SIGTERM), 2 bad input (arguments, configuration,
// model file, alphabet mismatch), 1 any other failure. docs/classifier_service.md.

#include <CLI/CLI.hpp>

#include "teleassist/classifier_service/classifier_process.hpp"
#include "teleassist/config/program_main.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "teleassist-classifier: the task classifier process. Reads the RT process's feature "
      "events, publishes a TaskLabel per event and adapted feature thresholds over DDS."};
  teleassist::classifier::ClassifierProcessOptions opt;
  app.add_option("--config", opt.config_file, "configuration file (YAML)")->required();
  app.add_option("--models", opt.models_file, "model file (teleassist-models/1)")->required();
  app.add_option("--duration", opt.duration_s, "stop after S seconds (default: until a signal)")
      ->check(CLI::PositiveNumber);
  app.add_option("--stats-json", opt.stats_json, "write run statistics (JSON) here at exit");
  return teleassist::config::run_program("teleassist-classifier", app, argc, argv, [&] {
    return teleassist::classifier::run_classifier_process(opt);
  });
}
