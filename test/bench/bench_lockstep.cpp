// Lock-step simulation speed [DESIGN §1, §8]: one trial of each shipped configuration (the
// scenario plant, the shipped provisional models, seed 1) through run_lockstep_trial, reporting
// simulated time, wall time and the speed-up over real time (goal ≥ 20×), plus the speed-up
// over the process CPU time (what the run costs without the other load of a shared machine).
// Reported, not asserted. Usage: bench_lockstep [--seed S] [--max-duration S]
#include <fmt/format.h>
#include <time.h>

#include <cstdlib>
#include <optional>
#include <string>

#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/hil_mocks/lockstep.hpp"

namespace {
double cpu_s() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 1;
  double max_duration_s = 600.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string option = argv[i];
    if (option == "--seed") {
      seed = std::strtoull(argv[i + 1], nullptr, 10);
    } else if (option == "--max-duration") {
      max_duration_s = std::strtod(argv[i + 1], nullptr);
    } else {
      fmt::print(stderr, "usage: bench_lockstep [--seed S] [--max-duration S]\n");
      return 2;
    }
  }
  fmt::print("{:<26} {:>8} {:>12} {:>8} {:>9} {:>8} {:>9} {:>8} {:>8} {:>6}\n", "configuration",
             "finished", "simulated_s", "wall_s", "speed_up", "cpu_s", "cpu_speed", "us/tick",
             "labels", "stops");
  for (const char* name : {"hard_drive.yaml", "sliding_object_1dof.yaml"}) {
    const auto config = teleassist::config::load_configuration(std::string(TELEASSIST_SOURCE_DIR) +
                                                               "/config/" + name);
    std::optional<teleassist::classifier::ModelSet> models;
    teleassist::hil_mocks::LockstepOptions options;
    options.seed = seed;
    options.max_duration_s = max_duration_s;
    if (config.recognition.classifier.models) {
      models = teleassist::classifier::read_model_file(*config.recognition.classifier.models);
      options.models = &*models;
    }
    const double cpu_start = cpu_s();
    const auto r = teleassist::hil_mocks::run_lockstep_trial(config, options);
    const double cpu = cpu_s() - cpu_start;
    fmt::print(
        "{:<26} {:>8} {:>12.3f} {:>8.3f} {:>8.1f}x {:>8.3f} {:>8.1f}x {:>8.1f} {:>8} {:>6}\n", name,
        r.finished ? "yes" : "no", r.simulated_s, r.wall_s, r.simulated_s / r.wall_s, cpu,
        r.simulated_s / cpu, 1e6 * r.wall_s / static_cast<double>(r.counters.ticks),
        r.counters.labels_accepted, r.counters.safe_stops);
  }
  return 0;
}
