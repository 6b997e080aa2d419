#pragma once
// Evaluation metrics of recorded trials [DESIGN §3.6; AGR §3.2 Table 1; THMS §VI; OIR §3]:
// classification rates per task with the ±0.5 s exclusion window around ground-truth changes,
// the safety-critical "T4 during T2 or T3" rate, task performance (TCT, MFH, MFE) and the
// per-intention recognition rate, per trial and as mean / sample std over trials.
// Every definition and decision is in docs/evaluation.md. Non-RT code (vectors, exceptions).

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/hil_mocks/recognition_metrics.hpp"
#include "teleassist/ipc/recording.hpp"

namespace teleassist::hil_mocks {

// Which label column a trial is judged by: `raw` = T(1) of the classifier (the "classical"
// approach of AGR §3.2), `corrected` = the output of the correction state machine (AGR Fig. 4).
enum class LabelSource : std::uint8_t { raw, corrected };
[[nodiscard]] std::string_view to_string(LabelSource source) noexcept;

// One recording = one trial. `name` identifies it in reports and errors (the file name).
struct Trial {
  std::string name;
  std::vector<ipc::RecordingRow> rows;
};

struct EvaluationOptions {
  // Samples within [t_c − exclusion_s, t_c + exclusion_s) of every ground-truth change t_c
  // (time of the first sample of the new phase) are not classification samples [AGR §3.2].
  double exclusion_s = 0.5;
  // The recognised intention of a ground-truth segment is the majority label of its samples
  // from segment start + intention_settle_s on [OIR §3, DESIGN §3.6].
  double intention_settle_s = 0.5;
  // Idle (T1) is decided by grasp, not by a classifier [DESIGN §3.1], and AGR Table 1 has no
  // idle row, so idle samples are left out of `all` and of the intentions by default. When
  // true, they count in `all`, get an `idle` rate and idle segments count as intentions.
  bool include_idle = false;
};

// The classification rates, in this order everywhere (report keys = rate_key()).
enum class Rate : std::uint8_t {
  transportation,               // CT: ground truth T2, label T2
  positioning,                  // CP: ground truth T3, label T3
  carrying,                     // CA: ground truth T4, label T4
  idle,                         // only with include_idle
  all,                          // every evaluated task sample, label = ground truth
  carrying_during_constrained,  // ground truth T2 or T3, label not T4 (AGR Table 1 last row)
};
inline constexpr std::size_t kRateCount = 6;
[[nodiscard]] std::string_view rate_key(Rate rate) noexcept;

// Task performance of one trial or one task of it [THMS §VI]. Force means are over samples
// whose ground truth is the task (T2–T4 for the whole task), exclusion window not applied.
struct TaskPerformance {
  std::optional<double> tct_s;  // task completion time
  std::optional<double> mfh_n;  // mean |f_h|
  std::optional<double> mfe_n;  // mean |f_e|
};

// Counts of ground-truth segments and of those whose majority label was right [OIR §3].
struct IntentionCounts {
  std::size_t segments = 0;
  std::size_t correct = 0;
  std::size_t skipped = 0;  // shorter than intention_settle_s: no sample to judge
  [[nodiscard]] std::optional<double> rate_pct() const noexcept;
  IntentionCounts& operator+=(const IntentionCounts& o) noexcept;
};

// The per-task entries of `per_task` arrays below, indexed by TaskId (idle … carrying).
inline constexpr std::size_t kTasks = ipc::kTaskCount;

struct TrialMetrics {
  std::string name;
  std::size_t samples = 0;           // rows of the trial
  std::size_t excluded_samples = 0;  // inside an exclusion window
  // Classification rate CR = 100·CC/L [AGR §3.2]; nullopt when the trial has no sample of
  // the rate's kind outside the exclusion windows.
  std::array<std::optional<double>, kRateCount> rate_pct{};
  TaskPerformance performance;                       // the whole task (T2–T4)
  std::array<TaskPerformance, kTasks> per_task{};    // index TaskId; idle stays empty
  std::array<IntentionCounts, kTasks> intentions{};  // index TaskId of the segment
  IntentionCounts intentions_overall;
  // One recognised intention per judged segment, in time order (for reports and tests).
  struct Segment {
    std::uint8_t ground_truth = ipc::kNoLabel;
    double start_s = 0.0;
    double end_s = 0.0;                       // time of the segment's last sample
    std::uint8_t recognised = ipc::kNoLabel;  // kNoLabel: no sample or a tie for the majority
  };
  std::vector<Segment> segments;
};

// Mean and sample standard deviation (n − 1) over the trials where the metric is defined.
struct Statistic {
  std::optional<double> mean;
  std::optional<double> std;  // needs two values
  std::size_t count = 0;      // trials that contributed
};
[[nodiscard]] Statistic statistic(const std::vector<double>& values);

struct PerformanceStatistics {
  Statistic tct_s;
  Statistic mfh_n;
  Statistic mfe_n;
};

// One group of trials (classical, correction, assisted or unassisted).
struct GroupResult {
  LabelSource label = LabelSource::raw;
  std::vector<TrialMetrics> trials;
  std::array<Statistic, kRateCount> rates{};
  PerformanceStatistics performance;
  std::array<PerformanceStatistics, kTasks> per_task{};
  // Pooled over every segment of every trial, as OIR counts its 251 intentions.
  std::array<IntentionCounts, kTasks> intentions{};
  IntentionCounts intentions_overall;
  Statistic intention_rate_pct;  // mean / std of the per-trial overall intention rate
  // Correction episodes, confusion matrix, label delays (recognition_metrics.hpp); set by
  // evaluate() for the classical and correction groups.
  std::optional<RecognitionMetrics> recognition;
};

// Groups a caller evaluates together; any may be empty (its results are then absent).
struct EvaluationInput {
  std::vector<Trial> classical;   // judged by raw_label
  std::vector<Trial> correction;  // judged by corrected_label
  std::vector<Trial> assisted;    // task performance with assistance; judged by corrected_label
  std::vector<Trial> unassisted;  // task performance without assistance; judged by raw_label
};

// Reference values the report compares with.
struct PaperRate {
  double mean_pct;
  double std_pct;
};
struct PaperReference {
  // AGR Table 1, order transportation, positioning, carrying, all, T4 during T2 or T3.
  static constexpr std::array<PaperRate, 5> kAgrClassical = {
      {{61.36, 16.01}, {84.80, 13.43}, {94.90, 6.98}, {77.21, 7.83}, {84.04, 12.59}}};
  static constexpr std::array<PaperRate, 5> kAgrCorrection = {
      {{83.42, 14.59}, {92.72, 9.40}, {92.05, 12.79}, {87.74, 9.32}, {94.42, 7.71}}};
  static constexpr double kThmsOverallPct = 65.0;  // THMS abstract: "about 65 %"
  static constexpr double kOirOverallPct = 70.73;  // OIR §3, per intention
  static constexpr double kOirTransportationPct = 59.6;
  static constexpr double kOirPositioningPct = 96.35;
};

// Goals of the evaluation; nullopt when the groups needed are missing.
struct Goals {
  std::optional<bool> correction_beats_classical_all;
  std::optional<bool> correction_beats_classical_carrying_during_constrained;
  std::optional<bool> correction_all_at_least_paper;                          // ≥ 87.74 %
  std::optional<bool> correction_carrying_during_constrained_at_least_paper;  // ≥ 94.42 %
  std::optional<bool> assisted_mfh_below_unassisted;  // THMS §VI-E2: MFH smaller assisted
  std::optional<bool> assisted_mfe_below_unassisted;  // THMS §VI-E2: MFE larger unassisted
};

// Safety figures of one trial [DESIGN §3.7; docs/evaluation.md "Safety per trial"]: how close
// normal operation came to the supervisor's limits, and the stops it reached.
struct TrialSafety {
  std::string operator_header;           // lockstep operator_header(): name and every parameter
  bool finished = false;                 // the plant reported its last phase done
  double max_environment_force_n = 0.0;  // max |f_e| over the trial
  double max_slave_speed_m_per_s = 0.0;  // max |ẋ_s| (measured) over the trial
  // max of |ẋ_m| and |ẋ_s| commanded (the shaped admittance output) over the trial
  double max_commanded_speed_m_per_s = 0.0;
  // The passivity observer's minimum over the trial (≤ 0: it starts at 0): the scale-aware
  // network (the passivity verdict, docs/control.md "Passivity observer"), the plain network and
  // the master port
  double min_scaled_network_energy_j = 0.0;
  double min_network_energy_j = 0.0;
  double min_master_port_energy_j = 0.0;
  std::uint64_t safe_stops = 0;  // rising edges of safe_stop
  std::string causes;            // the causes present when the first stop latched
  friend bool operator==(const TrialSafety&, const TrialSafety&) = default;
};

// The figures from a trial's rows (causes named by rt_core::describe_causes).
[[nodiscard]] TrialSafety trial_safety(const std::vector<ipc::RecordingRow>& rows, bool finished,
                                       std::string operator_header);

struct GroupSafety {
  std::string group;  // classical, correction, unassisted
  std::vector<TrialSafety> trials;
  [[nodiscard]] std::size_t finished() const noexcept;
  [[nodiscard]] std::size_t trials_with_safe_stop() const noexcept;
};

struct EvaluationResult {
  EvaluationOptions options;
  std::vector<GroupSafety> safety;  // per group run (teleassist eval); empty for recordings
  std::optional<GroupResult> classical;
  std::optional<GroupResult> correction;
  std::optional<GroupResult> assisted;
  std::optional<GroupResult> unassisted;
  Goals goals;
  // The largest group's trial count (`teleassist eval` runs N trials per group).
  [[nodiscard]] std::size_t trials() const noexcept;
};

// Marks the samples inside [t_c − window_s, t_c + window_s) of every ground-truth change t_c
// (time of the first sample of the new phase) [AGR §3.2].
[[nodiscard]] std::vector<bool> exclusion_mask(const std::vector<ipc::RecordingRow>& rows,
                                               double window_s);

// Metrics of one trial judged by `label`. Throws std::invalid_argument naming the trial when
// its rows are empty or time_s does not increase.
[[nodiscard]] TrialMetrics evaluate_trial(const Trial& trial, LabelSource label,
                                          const EvaluationOptions& options = {});

// Every trial of a group and the statistics over them; nullopt for an empty group.
[[nodiscard]] std::optional<GroupResult> evaluate_group(const std::vector<Trial>& trials,
                                                        LabelSource label,
                                                        const EvaluationOptions& options = {});

// All groups and the goals.
[[nodiscard]] EvaluationResult evaluate(const EvaluationInput& input,
                                        const EvaluationOptions& options = {});

// The recordings of a directory: every regular *.csv file, sorted by name, one trial each.
// Throws std::invalid_argument "OPTION: …" when `dir` is missing, not a directory or holds no
// *.csv; a malformed recording throws config::ConfigError naming file:line:column.
[[nodiscard]] std::vector<Trial> read_trials(const std::filesystem::path& dir,
                                             std::string_view option);

}  // namespace teleassist::hil_mocks
