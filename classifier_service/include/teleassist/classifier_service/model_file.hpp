#pragma once
// The model file (DESIGN §9, format `teleassist-models/1`): feature thresholds, agreement
// thresholds and the classifiers' HMMs, written by training and read by the classifier.
// Reading validates everything and reports every problem with its key path
// ("classifiers[0].models[1].transition[2]: expected a row summing to 1 within 1e-06, got 0.9");
// writing prints 17 significant digits, so a written file reads back to the same numbers.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/classifier_service/classifier.hpp"

namespace teleassist::classifier {

inline constexpr std::string_view kModelFormat = "teleassist-models/1";
inline constexpr double kProbabilitySumTolerance = 1e-6;
// Upper bound of a window median or standard deviation, in symbols.
inline constexpr double kMaxWindowLength = 1e6;

// Feature-extraction parameters learnt in training (THMS eq. 1–6).
struct FeatureModel {
  std::vector<std::string> signals;             // names of the D signals, in CFN bit order
  int subranges = 4;                            // G
  std::vector<std::vector<double>> thresholds;  // D x (G−1), strictly increasing per signal
  std::vector<double> hysteresis;               // D, δ_d ≥ 0
};

// Agreement thresholds determined from correct-vs-wrong assistance data [AGR §2.5].
struct AgreementThresholdModel {
  std::optional<double> transportation_interactive_force_n;
  std::optional<double> positioning_interactive_force_n;
  std::optional<std::array<double, 3>> carrying_interactive_acceleration_m_per_s2;
};

// The seeds of the lock-step trials a model was trained on (the recordings' `# seed N` and
// `# population_seed S` header lines), so that an evaluation can refuse to test on them.
struct TrainingSeeds {
  std::vector<std::array<std::uint64_t, 2>> trial_ranges;  // inclusive [first, last], sorted
  std::vector<std::uint64_t> population_seeds;             // sorted, unique
  // Compacts `seeds` (any order, duplicates allowed) into sorted inclusive ranges.
  static std::vector<std::array<std::uint64_t, 2>> ranges_of(std::vector<std::uint64_t> seeds);
};

struct ModelSet {
  std::optional<FeatureModel> features;
  std::optional<AgreementThresholdModel> agreement_thresholds;
  std::vector<TaskClassifierModel> classifiers;
  std::optional<TrainingSeeds> training_seeds;  // absent in hand-written / older files
  // Comment lines written at the top of the file (without '#'), e.g. provenance.
  std::vector<std::string> header_comments;

  // The classifier trained under `assistance`, or nullptr.
  [[nodiscard]] const TaskClassifierModel* classifier(Assistance assistance) const noexcept;
  // Alphabet size M shared by every model (0 when there is no model).
  [[nodiscard]] int symbols() const noexcept;
};

// Throws config::ConfigErrors naming the file, key path and expectation of every problem.
ModelSet read_model_file(const std::filesystem::path& file);
ModelSet parse_model_file(std::string_view text, const std::string& file_name);

std::string format_model_file(const ModelSet& models);

// Empty when trials `first_seed` … `first_seed + trials − 1` (and, when given, operators drawn
// with `population_seed`) are disjoint from what `models` was trained on; otherwise what
// overlaps, e.g. "trial seeds 5000..5024 overlap training seeds 5000..5099". Models without
// training_seeds never overlap.
[[nodiscard]] std::string training_seed_overlap(const ModelSet& models, std::uint64_t first_seed,
                                                std::size_t trials,
                                                std::optional<std::uint64_t> population_seed);
// Writes atomically (temporary file + rename): a failed write never leaves a half file.
// Throws std::runtime_error naming the file when it cannot be written.
void write_model_file(const ModelSet& models, const std::filesystem::path& file);

// Symbol sequence files: one sequence per line, whitespace-separated non-negative integers,
// '#' starts a comment, blank lines are skipped. With `alphabet_size` > 0 every symbol must be
// below it. Errors (config::ConfigErrors) name the file, line and offending token.
std::vector<SymbolSequence> read_sequence_file(const std::filesystem::path& file,
                                               int alphabet_size = 0);
std::vector<SymbolSequence> parse_sequences(std::string_view text, const std::string& file_name,
                                            int alphabet_size = 0);

}  // namespace teleassist::classifier
