#pragma once
// teleassist-classifier as a function (DESIGN §7, docs/classifier_service.md): loads the
// configuration and the model file, takes the scheduling of `ipc.classifier`, opens DDS, picks
// the event source of `ipc.event_stream.transport` (shm, or DDS for a remote classifier) and
// runs run_service_loop() until SIGINT/SIGTERM or the duration; library
// teleassist::classifier_process (links Cyclone DDS; teleassist::classifier_service does not).

#include <string>

namespace teleassist::classifier {

struct ClassifierProcessOptions {
  std::string config_file;
  std::string models_file;
  double duration_s = 0.0;  // 0: until SIGINT/SIGTERM
  std::string stats_json;   // run statistics written here at exit (empty: none)
};

// Returns the exit code (0). Bad input (configuration, model file, alphabet mismatch) throws
// config::ConfigError(s) or std::invalid_argument naming the file; anything else throws
// std::exception (config::run_program maps them to exit codes 2 and 1).
int run_classifier_process(const ClassifierProcessOptions& options);

}  // namespace teleassist::classifier
