#pragma once
// Recognition metrics of recorded trials beside the classification rates (docs/evaluation.md
// "Recognition metrics"): what the correction did, measured causally inside each trial instead of
// by comparing groups whose trajectories diverge; where the labels go (confusion matrix); how
// long a label takes to follow a task change. Non-RT code.
//
// - Correction episode: a maximal run of samples whose corrected label differs from the raw one
//   (the state machine of AGR Fig. 4 substituted T(2) for T(1)). It is *right* when most of its
//   judged samples had T(1) wrong and T(2) equal to the ground truth, *wrong* when most had T(1)
//   right, else *neither* (both wrong, or no ground truth).
// - Confusion matrix: samples outside the exclusion windows with a known ground truth; rows the
//   ground truth (idle … carrying), columns the judged label (idle … carrying, none).
// - Label delay: for every ground-truth change A → B (both known), the time from the change to
//   the first sample of the new phase whose label is B; a phase that ends without one counts as
//   `missed`. Median and 90th percentile per transition type.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "teleassist/ipc/messages.hpp"

namespace teleassist::hil_mocks {

// evaluation.hpp (which includes this header for GroupResult::recognition).
struct Trial;
struct EvaluationOptions;
enum class LabelSource : std::uint8_t;

// Median, p90 and maximum of a sample of durations (nearest-rank quantiles); empty → nullopt.
struct DurationSummary {
  std::size_t count = 0;
  std::optional<double> median_s;
  std::optional<double> p90_s;
  std::optional<double> mean_s;
  std::optional<double> max_s;
};
[[nodiscard]] DurationSummary summarise_durations(std::vector<double> durations_s);

struct CorrectionEpisodes {
  std::size_t count = 0;
  std::size_t right = 0;    // T(1) wrong, T(2) = ground truth (most judged samples)
  std::size_t wrong = 0;    // T(1) was right (most judged samples)
  std::size_t neither = 0;  // both wrong, or no ground truth
  DurationSummary durations;
  DurationSummary right_durations;
  DurationSummary wrong_durations;
};

inline constexpr std::size_t kConfusionColumns = ipc::kTaskCount + 1;  // idle … carrying, none
using ConfusionMatrix = std::array<std::array<std::size_t, kConfusionColumns>, ipc::kTaskCount>;

struct TransitionDelay {
  std::uint8_t from = ipc::kNoLabel;  // TaskId
  std::uint8_t to = ipc::kNoLabel;
  std::size_t transitions = 0;
  std::size_t missed = 0;  // the phase ended before a label equal to `to`
  DurationSummary delay;   // over the transitions that got the label
};

struct RecognitionMetrics {
  CorrectionEpisodes episodes;  // empty for a group judged by the raw label only in name
  ConfusionMatrix confusion{};
  std::vector<TransitionDelay> delays;  // sorted by (from, to)
};

// Metrics over every trial of a group, judged by `label` (episodes always compare raw and
// corrected, whatever `label` is).
[[nodiscard]] RecognitionMetrics recognition_metrics(const std::vector<Trial>& trials,
                                                     LabelSource label,
                                                     const EvaluationOptions& options);

}  // namespace teleassist::hil_mocks
