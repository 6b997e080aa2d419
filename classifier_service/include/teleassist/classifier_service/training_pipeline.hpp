#pragma once
// `teleassist train` (DESIGN §3.4, §3.5, §9, §10; docs/training.md): recordings of trials →
// one model file with the feature parameters (THMS eq. 1–6), the agreement thresholds
// (AGR §2.5) and the task HMMs (THMS §IV-B). Every step is deterministic for a given seed.
//
//  1. read every *.csv of a directory (ipc::read_recording), in sorted name order;
//  2. hysteresis δ_d = factor × statistic of the deviation from the mean at steady state
//     (THMS eq. 1–2, steady_state_windows below);
//  3. thresholds by K-means per signal and task, mean over the tasks (THMS eq. 4–6);
//  4. re-quantisation of every recording with the new thresholds and hysteresis by the
//     FeatureExtractor of the RT cycle, one symbol sequence per task execution;
//  5. Baum-Welch with restarts and state-count selection (select_models), pooled or one
//     classifier per active assistance;
//  6. agreement thresholds from correct- vs wrong-assistance segments (AGR §2.5).
//
// Not RT code: allocates and throws. Bad input throws std::invalid_argument (or
// config::ConfigError from the recording reader) with a message naming the file and problem.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "teleassist/classifier_service/classifier.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/classifier_service/model_selection.hpp"
#include "teleassist/config/parameters.hpp"
#include "teleassist/ipc/recording.hpp"

namespace teleassist::classifier {

// The columns of one recording that training uses, compact (a 1 kHz trial of minutes has
// 10^5 rows; the full RecordingRow is ~400 bytes).
struct TrainingTrial {
  std::string name;      // file name (no directory), for messages and the model file's comments
  int signal_count = 0;  // D
  // Per row. Ground truth is ipc::kNoLabel where unknown and in safe-stop rows (the supervisor
  // holds the device, so the operator's phase says nothing about the signals).
  std::vector<std::uint8_t> ground_truth;
  std::vector<config::AssistanceLaw> assistance;
  std::vector<double> master_speed_m_per_s;  // |ẋ_m|, from the master velocity columns
  std::vector<double> signals;               // row-major, rows × D
  std::vector<ipc::RecordedVec3> interactive_force_n;
  std::vector<ipc::RecordedVec3> interactive_acceleration_m_per_s2;
  // From the recording's `# seed N` / `# population_seed S` header lines (lock-step trials).
  std::optional<std::uint64_t> seed;
  std::optional<std::uint64_t> population_seed;

  [[nodiscard]] std::size_t rows() const noexcept { return ground_truth.size(); }
  [[nodiscard]] std::span<const double> sample(std::size_t row) const noexcept {
    return {signals.data() + row * static_cast<std::size_t>(signal_count),
            static_cast<std::size_t>(signal_count)};
  }
};

// Throws std::invalid_argument when the rows disagree on signal_count or have none
// (the message names `name` and the first offending row).
TrainingTrial make_training_trial(std::string name, std::span<const ipc::RecordingRow> rows);

// Every regular file `*.csv` directly in `directory`, read in sorted name order. Throws
// std::invalid_argument when the directory does not exist, is not a directory or has no *.csv
// file, and config::ConfigError (file:line:column: column: expectation) for a bad recording.
std::vector<TrainingTrial> read_training_directory(const std::filesystem::path& directory);

struct TrainingOptions {
  ClassifierMode mode = ClassifierMode::pooled;
  std::uint64_t seed = 1;  // Baum-Welch restarts and the train/validation split
  // Steady state (THMS eq. 1–2 leave it open): a run of rows within one ground-truth segment
  // where |ẋ_m| < steady_speed_m_per_s for at least steady_min_duration_s.
  double steady_speed_m_per_s = 0.01;
  double steady_min_duration_s = 0.2;
  // Agreement thresholds: rows this close to either end of a segment are ignored (task
  // changes and assistance blends; DESIGN §3.6 excludes ±0.5 s around changes likewise).
  double transition_exclusion_s = 0.5;
  // Task-execution sequences shorter than this (in symbols) are skipped.
  std::size_t min_sequence_length = 2;
  // A classifier needs at least this many sequences of every modelled task (≥ 1).
  std::size_t min_sequences_per_task = 2;
};

// A maximal run [begin, end) of rows of one trial with the same known ground truth (and, when
// `split_at_assistance_changes`, the same active assistance law).
struct TaskSegment {
  std::size_t trial = 0;
  std::size_t begin = 0;
  std::size_t end = 0;
  Task task = Task::idle;
  config::AssistanceLaw assistance = config::AssistanceLaw::none;  // law at `begin`
};
std::vector<TaskSegment> task_segments(const TrainingTrial& trial, std::size_t trial_index,
                                       bool split_at_assistance_changes);

// Steady-state windows: within each ground-truth segment (assistance ignored), maximal runs
// of rows with |ẋ_m| < speed_m_per_s that last at least min_rows rows.
std::vector<TaskSegment> steady_state_windows(const TrainingTrial& trial, std::size_t trial_index,
                                              double speed_m_per_s, std::size_t min_rows);

struct HysteresisResult {
  std::vector<double> hysteresis;  // δ_d per signal
  std::size_t windows = 0;         // steady-state windows used
  std::size_t samples = 0;         // rows in them
};
// THMS eq. 1–2: per signal, the deviations of the samples from their own window's mean, pooled
// over all steady-state windows of all trials, then δ_d = factor × statistic (variance or
// standard deviation, hysteresis_from_steady_state). Throws std::invalid_argument when there
// is no steady-state window.
HysteresisResult steady_state_hysteresis(std::span<const TrainingTrial> trials,
                                         const config::HysteresisParameters& parameters,
                                         double speed_m_per_s, std::size_t min_rows);

// THMS eq. 4–6: for every signal d, K-means with G clusters on the samples of each task in
// `tasks` (rows whose ground truth is that task), thresholds midway between the clusters, mean
// over the tasks. Throws std::invalid_argument naming the signal and task when a task has no
// data or fewer than G distinct values.
std::vector<std::vector<double>> training_thresholds(std::span<const TrainingTrial> trials,
                                                     std::span<const Task> tasks, int subranges,
                                                     const config::KMeansParameters& kmeans);

// One task execution as a symbol sequence.
struct LabelledSequence {
  Task task = Task::idle;
  Assistance assistance = Assistance::any;  // classifier it trains (any in pooled mode)
  std::size_t trial = 0;
  std::size_t segment_begin = 0;  // first row of its segment
  std::size_t segment_rows = 0;   // rows of its segment
  SymbolSequence symbols;
};

// Training data per (task, assistance) before training takes the sequences (`teleassist train`
// prints it: too few sequences of a task, or too few symbols per second, explain a weak model).
struct SequenceSummary {
  Task task = Task::idle;
  Assistance assistance = Assistance::any;
  std::size_t sequences = 0;
  std::size_t symbols = 0;
  std::size_t rows = 0;  // rows of their segments (symbols per second = symbols / (rows · T_s))
};
// One entry per (task, assistance) present, ordered by assistance then task.
[[nodiscard]] std::vector<SequenceSummary> summarise_sequences(
    std::span<const LabelledSequence> sequences);

struct SequenceCut {
  std::vector<LabelledSequence> sequences;
  std::size_t segments = 0;       // segments of modelled tasks
  std::size_t skipped_short = 0;  // of them, fewer than min_length symbols
  std::size_t skipped_tasks = 0;  // segments of tasks that are not modelled (e.g. idle)
};

// The classifier assistance a recorded law trains [OIR §3]. Static friction compensation is
// the positioning assistance of the 1-DOF scenario (as in the agreement criterion).
[[nodiscard]] Assistance classifier_assistance(config::AssistanceLaw law) noexcept;

// Step 4: every trial is quantised from its first row by one FeatureExtractor built from
// `features` (the RT cycle's code); the events of a row belong to that row's segment. Pooled
// (`per_assistance` false): segments = ground-truth segments, assistance `any`; otherwise the
// segments are also split where the active assistance changes.
SequenceCut cut_sequences(std::span<const TrainingTrial> trials, const FeatureModel& features,
                          std::span<const Task> tasks, bool per_assistance, std::size_t min_length);

// AGR §2.5: threshold that separates per-segment criterion peaks under the correct assistance
// (DC must stay 0: value < DT) from those under a wrong one (DC must fire: value ≥ DT).
struct SeparatingThreshold {
  double threshold = 0.0;
  double balanced_accuracy = 0.0;  // ½(share of correct < DT + share of wrong ≥ DT)
};
// AGR §2.5's procedure: first the peaks under the correct assistance, then the wrong-assistance
// peaks "lying considerably above these values"; DT separates the two clearly. So DT is the
// midpoint of the widest gap (largest ratio) between consecutive values of {the largest correct
// peak} ∪ {the wrong peaks above it}: DC never fires under the correct assistance of the training
// data and fires in every wrong execution above the gap (wrong executions whose peaks lie among
// or just above the correct ones are not detectable by this criterion). nullopt when either set is
// empty or no wrong peak lies above every correct one (the criterion is inverted in this data).
std::optional<SeparatingThreshold> separating_threshold(std::span<const double> correct,
                                                        std::span<const double> wrong);

// ½(share of `correct` < DT + share of `wrong` ≥ DT): how well DT tells the two apart in AGR
// eq. 2's direction. nullopt when either set is empty.
std::optional<double> agreement_balanced_accuracy(std::span<const double> correct,
                                                  std::span<const double> wrong, double dt);

// An inverted criterion is switched off: DT = this factor × the largest correct-assistance peak,
// three orders of magnitude above anything the criterion measures in correct use (the filtered
// interactive acceleration of a velocity bounded by the 0.3 m/s recommended speed stays below
// 2αV/h ≈ 29 m/s², docs/training.md). A margin of 1.2 over the peaks of forced-assistance training
// still fired in correct carrying once the classifier switched the laws (docs/decisions.md).
inline constexpr double kSwitchedOffFactor = 1000.0;

// The largest balanced accuracy any DT reaches on these peaks (every peak and +∞ tried as DT):
// 0.5 means no threshold detects wrong assistance better than chance. nullopt when either set
// is empty.
std::optional<double> best_agreement_balanced_accuracy(std::span<const double> correct,
                                                       std::span<const double> wrong);

// Smallest, median and largest per-segment peak of one situation (correct or wrong assistance).
struct PeakSummary {
  std::size_t segments = 0;
  double min = 0.0;
  double median = 0.0;
  double max = 0.0;
};
[[nodiscard]] PeakSummary summarise_peaks(std::span<const double> peaks);

// How a criterion's DT was obtained.
enum class AgreementBasis : std::uint8_t {
  separated,     // separating_threshold: wrong-assistance peaks above the correct ones
  switched_off,  // inverted: no DT fires on wrong only; DT kSwitchedOffFactor × correct peaks
  configured,    // no correct or no wrong segment: the configured agreement.* value
};

struct AgreementCriterionReport {
  std::string name;  // "transportation", "positioning", "carrying.x", …
  std::size_t correct_segments = 0;
  std::size_t wrong_segments = 0;
  double configured = 0.0;
  double chosen = 0.0;
  std::optional<SeparatingThreshold> learnt;  // nullopt: `chosen` is not a separating DT
  std::size_t wrong_above_correct = 0;  // wrong-assistance peaks above the largest correct one
  AgreementBasis basis = AgreementBasis::configured;
  // Of `chosen` on the training segments; nullopt when either set is empty.
  std::optional<double> balanced_accuracy;
  // best_agreement_balanced_accuracy of the peaks: what any DT could reach.
  std::optional<double> best_balanced_accuracy;
  PeakSummary correct_peaks;
  PeakSummary wrong_peaks;
};

// A separating DT is kept only when it flags at least this share of the wrong-assistance
// executions ("lying considerably above", AGR §2.5); below it the criterion is switched off.
inline constexpr double kMinDetectedWrongShare = 0.5;

// One criterion's DT from its per-segment peaks under the correct and the wrong assistance:
// separating_threshold when it flags at least kMinDetectedWrongShare of the wrong peaks; switched
// off (kSwitchedOffFactor × the largest correct peak) when both sets have peaks but fewer wrong
// ones lie above every correct one; else `configured`. Fills every member of the report.
[[nodiscard]] AgreementCriterionReport choose_agreement_threshold(std::string name,
                                                                  std::span<const double> correct,
                                                                  std::span<const double> wrong,
                                                                  double configured);

// The model file comment / progress line of one criterion, e.g.
// "agreement transportation: 23.3 separates 12 correct from 16 wrong segments (balanced accuracy
// 87.5 %; peaks correct 2.1/9.8/20.4, wrong 8.8/31.2/54.1)".
[[nodiscard]] std::string describe(const AgreementCriterionReport& criterion);

struct AgreementResult {
  AgreementThresholdModel thresholds;  // every member set (learnt or configured)
  std::vector<AgreementCriterionReport> criteria;
};
// Step 6 over segments of constant ground truth and assistance (idle and unknown excluded),
// rows within transition_exclusion_rows of either end ignored, peak = max over the remaining
// rows (and the criterion's configured axes for CT/CP) of |f_i| or |a_i|. A segment under law L
// counts for L's criterion (static friction: the positioning criterion, as in the RT
// criterion); it is correct when L is the law the configuration assigns to its task
// (control.assistance.task_assistance), wrong otherwise. CA gets one threshold per axis.
// DT: choose_agreement_threshold — separating when the wrong peaks lie clearly above the
// correct ones; switched off when they do not (fewer than kMinDetectedWrongShare above, as with
// an inverted criterion), so DC never fires under the correct assistance (AGR §2.5: a high
// threshold for a task recognised well; docs/decisions.md); otherwise the configured value.
AgreementResult agreement_thresholds(std::span<const TrainingTrial> trials,
                                     const config::Configuration& configuration,
                                     std::size_t transition_exclusion_rows);

struct ClassifierTrainingReport {
  Assistance assistance = Assistance::any;
  std::vector<std::size_t> sequences_per_task;  // in the order of TrainingReport::tasks
  ModelSelectionReport selection;
};

struct TrainingReport {
  std::size_t trials = 0;
  std::size_t rows = 0;
  std::vector<Task> tasks;  // modelled tasks
  bool hysteresis_from_config = false;
  bool thresholds_from_config = false;
  HysteresisResult hysteresis;
  // δ per signal before hysteresis_within_bands; the model's δ is bounded to half the narrowest
  // threshold band of its signal.
  std::vector<double> hysteresis_before_bounds;
  SequenceCut cut;  // sequences are moved out into training; counts stay
  std::vector<SequenceSummary> sequence_summary;  // of cut.sequences, before training
  std::vector<ClassifierTrainingReport> classifiers;
  std::vector<std::string> skipped_assistances;  // per_assistance: why each was skipped
  AgreementResult agreement;
};

// The whole pipeline (steps 2–6) on trials already read. Modelled tasks: transportation,
// positioning, carrying (and idle when recognition.classifier.idle_from_grasp is false) that
// occur in the ground truth. Explicit recognition.features.thresholds / hysteresis.values of
// the configuration are used as given instead of being learnt. Throws std::invalid_argument
// when there are no trials, no modelled task, too few sequences for the pooled classifier,
// or (per_assistance) no assistance with enough data.
ModelSet train_models(std::span<const TrainingTrial> trials,
                      const config::Configuration& configuration, const TrainingOptions& options,
                      TrainingReport* report = nullptr, const ProgressCallback& progress = {});

}  // namespace teleassist::classifier
