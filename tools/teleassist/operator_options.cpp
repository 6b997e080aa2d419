// The operator options `teleassist simulate` and `teleassist eval` share (commands.hpp,
// docs/cli.md).
#include <fmt/format.h>

#include <charconv>
#include <stdexcept>

#include "commands.hpp"

namespace teleassist::app {

std::uint64_t parse_seed(const std::string& text, const std::string& option) {
  // CLI11 would wrap "-1" into 2^64 − 1 for an unsigned option: digits only.
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc{} || r.ptr != end) {
    throw std::invalid_argument(
        fmt::format("{}: expected a whole number in [0, 2^64), got '{}'", option, text));
  }
  return v;
}

std::uint64_t OperatorSelection::population_seed_or(std::uint64_t seed) const {
  if (population == 0) {
    if (!population_seed.empty()) {
      throw std::invalid_argument(fmt::format(
          "--population-seed: expected --population N with it, got '{}'", population_seed));
    }
    return seed;
  }
  return population_seed.empty() ? seed : parse_seed(population_seed, "--population-seed");
}

void add_operator_options(CLI::App& command, CLI::Option* trials, OperatorSelection& selection,
                          std::size_t max_trials, const std::string& per) {
  auto* profile = command.add_option(
      "--operator", selection.profile,
      "operator profile of simulation.operator.profiles (default: simulation.operator.profile)");
  command
      .add_option("--population", selection.population,
                  fmt::format("N trials{}, trial i with operator i drawn from "
                              "simulation.operator.population (instead of --trials and --operator)",
                              per))
      ->check(CLI::Range(std::size_t{1}, max_trials))
      ->excludes(trials)
      ->excludes(profile);
  command.add_option("--population-seed", selection.population_seed,
                     "seed of the population draw (default: --seed)");
}

}  // namespace teleassist::app
