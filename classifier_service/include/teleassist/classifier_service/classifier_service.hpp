#pragma once
// The classifier service [DESIGN §7]: the process-independent part of teleassist-classifier.
// It consumes the RT side's feature events in order, keeps the symbol history in a
// ClassifierBank (incremental window scoring, THMS §IV-B2), answers every event with one
// TaskLabel, and runs the online threshold adaptation (THMS eq. 7–8) on the 1 kHz signal
// samples, producing ThresholdUpdate messages. No processes, shared memory or DDS here:
// run_service_loop() (service_loop.hpp) moves records in and messages out, the tests script them.
//
// Scores on the wire must be finite (LabelGate rejects NaN/±∞), so (docs/classifier_service.md):
//  - a task without a model in the classifier in use gets kUnmodelledScore and is ranked after
//    every modelled task (in task-id order);
//  - a modelled task whose windows are all impossible (log P = −∞) gets kImpossibleScore, just
//    above kUnmodelledScore; the order among modelled tasks is rank_tasks'.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "teleassist/classifier_service/classifier.hpp"
#include "teleassist/classifier_service/kmeans.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/config/parameters.hpp"
#include "teleassist/ipc/messages.hpp"

namespace teleassist::classifier {

inline constexpr double kUnmodelledScore = -1e300;
inline constexpr double kImpossibleScore = -1e299;

struct ClassifierServiceOptions {
  ClassifierMode mode = ClassifierMode::pooled;
  ScoreMode score = ScoreMode::per_symbol;
  // Identifies this run in every TaskLabel; must not be 0 (LabelGate's bad_instance).
  std::uint64_t classifier_instance = 1;
  // THMS eq. 7–8; needs initial thresholds (`initial_thresholds`, D × (G−1)).
  bool adaptation_enabled = false;
  std::vector<std::vector<double>> initial_thresholds;
  // δ_d per signal sent with every ThresholdUpdate (the model file's trained hysteresis); empty =
  // none sent, the RT side keeps its configured hysteresis.
  std::vector<double> hysteresis;
  // The model file's agreement thresholds DT [AGR §2.5], sent with every ThresholdUpdate; an
  // unset one leaves the RT side's configured agreement.* threshold in force.
  AgreementThresholdModel agreement_thresholds;
  std::vector<double> decay_per_signal;  // c_d < 0, one per signal (or one for all)
  std::size_t min_samples_per_task = 5000;
  // Least time between two threshold updates, measured on the samples' RT clock.
  std::int64_t update_period_ns = 10'000'000'000;
  // ipc.labels.republish_period_s: while no symbol arrives, the ranking in force is republished
  // against the newest signal sample once this much RT time has passed since the record the
  // last label answered (THMS §IV-B2, AGR §2.4: the last result holds until the next symbol;
  // docs/ipc.md "Label validity"). 0 = never (the label then lapses ipc.labels.timeout_s after
  // the last symbol).
  std::int64_t republish_period_ns = 0;
};

struct ClassifierServiceStats {
  std::uint64_t events = 0;              // events consumed
  std::uint64_t labels = 0;              // labels produced
  std::uint64_t events_missed = 0;       // sequence gaps: events the RT side dropped
  std::uint64_t unclassified = 0;        // events without a classifier for the active assistance
  std::uint64_t writer_restarts = 0;     // history resets (new epoch or sequence going back)
  std::uint64_t samples = 0;             // signal samples consumed
  std::uint64_t samples_unlabelled = 0;  // samples without a usable label (not adapted on)
  std::uint64_t threshold_updates = 0;   // ThresholdUpdate messages produced
  std::uint64_t republished = 0;         // labels republished against a signal sample
};

// A random non-zero instance id (random_device mixed with the clock and the PID).
[[nodiscard]] std::uint64_t make_classifier_instance();

// Options from the validated configuration and the model file. Initial thresholds for the
// adaptation come from the model file's features, else from recognition.features.thresholds;
// without either, adaptation stays off (`adaptation_enabled` false). The agreement thresholds
// are the model file's agreement_thresholds (none when it has no such section).
[[nodiscard]] ClassifierServiceOptions service_options(const config::RecognitionParameters& r,
                                                       const ModelSet& models,
                                                       std::uint64_t classifier_instance);
// The same plus what the service takes from outside `recognition` (ipc.labels.republish_period_s).
[[nodiscard]] ClassifierServiceOptions service_options(const config::Configuration& c,
                                                       const ModelSet& models,
                                                       std::uint64_t classifier_instance);

// Empty when the model file's alphabet matches the configured feature extraction
// (M = 2^(D·⌈log2 G⌉), and the model file's own features if it has any); otherwise one message
// naming both.
[[nodiscard]] std::string check_alphabet(const config::FeatureParameters& features,
                                         const ModelSet& models);

class ClassifierService {
 public:
  // Throws std::invalid_argument when the bank cannot serve the mode, the adaptation options
  // are invalid or an agreement threshold is not finite and > 0.
  ClassifierService(std::span<const TaskClassifierModel> classifiers,
                    const ClassifierServiceOptions& options);

  // One event, in stream order. Returns its label, or nullopt when per_assistance has no
  // classifier for the event's active assistance (the RT side's label then times out and the
  // assistance falls back to none). `now_ns`: the publish timestamp to stamp.
  std::optional<ipc::TaskLabel> on_event(const ipc::FeatureEventRecord& event, std::int64_t now_ns);
  // One signal sample. Returns a ThresholdUpdate when the adaptation produced new thresholds.
  std::optional<ipc::ThresholdUpdate> on_sample(const ipc::SignalSampleRecord& sample,
                                                std::int64_t now_ns);
  // The label-publishing side of one signal sample: the last label's ranking republished against
  // `sample` (source_kind signal_sample, a new sequence number) when republish_period_ns of RT
  // time have passed since the record the last label answered; nullopt otherwise, before the
  // first label, after a writer restart and while the active assistance has no classifier.
  std::optional<ipc::TaskLabel> republish(const ipc::SignalSampleRecord& sample,
                                          std::int64_t now_ns);
  // The RT writer restarted (new epoch, or a replaced segment): the symbol history and the
  // sequence expectation are reset; models, thresholds and the label sequence are kept.
  // `epoch`: the new writer's stream epoch, stamped into every label as source_epoch (the RT
  // side refuses labels of another run); unchanged when omitted.
  void writer_restarted() noexcept;
  void writer_restarted(std::uint64_t epoch) noexcept;
  [[nodiscard]] std::uint64_t source_epoch() const noexcept { return epoch_; }

  [[nodiscard]] const ClassifierServiceStats& stats() const noexcept { return stats_; }
  [[nodiscard]] std::uint64_t classifier_instance() const noexcept { return instance_; }
  // The thresholds in force (D × (G−1)): the adapted ones, else the initial ones; empty when the
  // options had none.
  [[nodiscard]] std::vector<std::vector<double>> thresholds() const;
  // The thresholds in force as a ThresholdUpdate (feature thresholds, hysteresis and the agreement
  // thresholds), or nullopt when there are none of either kind. Published once at start-up and
  // whenever an RT writer attaches: the RT side's feature extraction is inactive until its first
  // update, and without symbols there are no labels to sort adaptation samples by
  // (docs/classifier_service.md). Adapted updates carry the agreement thresholds too: the topic
  // keeps only the last update for a late-joining RT process.
  [[nodiscard]] std::optional<ipc::ThresholdUpdate> threshold_update(std::int64_t now_ns);
  // Tasks the adaptation sorts samples into (the modelled tasks of all classifiers).
  [[nodiscard]] std::span<const Task> adaptation_tasks() const noexcept {
    return adaptation_tasks_;
  }

 private:
  ClassifierBank bank_;
  ScoreMode score_;
  std::uint64_t instance_;
  std::uint64_t label_sequence_ = 0;
  std::int64_t republish_period_ns_ = 0;
  std::optional<ipc::TaskLabel> last_label_;  // the ranking in force, for republish()
  std::uint64_t epoch_ = 0;                   // source_epoch of the labels
  std::optional<std::uint64_t> expected_sequence_;
  ClassifierServiceStats stats_;
  std::vector<Task> adaptation_tasks_;
  std::array<int, kTaskCount> adaptation_index_{};  // Task → index into adaptation_tasks_, or −1
  std::vector<std::vector<double>> initial_thresholds_;  // from the options, D × (G−1)
  std::vector<double> hysteresis_;                       // D, or empty
  AgreementThresholdModel agreement_;                    // the model file's DT
  std::vector<ThresholdAdaptation> adaptation_;          // one per signal
  std::int64_t update_period_ns_;
  std::optional<std::int64_t> last_update_attempt_ns_;
  std::uint64_t threshold_sequence_ = 0;
};

}  // namespace teleassist::classifier
