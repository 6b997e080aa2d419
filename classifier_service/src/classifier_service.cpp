#include "teleassist/classifier_service/classifier_service.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

namespace teleassist::classifier {
namespace {

Assistance assistance_of(std::uint8_t id) noexcept {
  // Only none..carrying are active assistances; anything else is treated as none (no
  // assistance), the safe reading of a corrupt value.
  return id < ipc::kAssistanceCount ? static_cast<Assistance>(id) : Assistance::none;
}

std::vector<Task> modelled_tasks(std::span<const TaskClassifierModel> classifiers) {
  std::array<bool, kTaskCount> seen{};
  for (const auto& c : classifiers) {
    for (const auto& m : c.models) {
      seen[static_cast<std::size_t>(m.task)] = true;
    }
  }
  std::vector<Task> tasks;
  for (std::size_t t = 0; t < seen.size(); ++t) {
    if (seen[t]) tasks.push_back(static_cast<Task>(t));
  }
  return tasks;
}

}  // namespace

std::uint64_t make_classifier_instance() {
  std::random_device rd;
  std::uint64_t v = (std::uint64_t{rd()} << 32) ^ std::uint64_t{rd()};
  v ^= static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  v ^= static_cast<std::uint64_t>(::getpid()) << 17;
  // splitmix64 finaliser: spreads the mixed bits; 0 is reserved (LabelGate's bad_instance).
  v += 0x9E3779B97F4A7C15ULL;
  v = (v ^ (v >> 30)) * 0xBF58476D1CE4E5B9ULL;
  v = (v ^ (v >> 27)) * 0x94D049BB133111EBULL;
  v ^= v >> 31;
  return v == 0 ? 1 : v;
}

ClassifierServiceOptions service_options(const config::RecognitionParameters& r,
                                         const ModelSet& models,
                                         std::uint64_t classifier_instance) {
  ClassifierServiceOptions o;
  o.mode = r.classifier.mode;
  o.score = r.classifier.score;
  o.classifier_instance = classifier_instance;
  if (models.features) {
    o.initial_thresholds = models.features->thresholds;
    o.hysteresis = models.features->hysteresis;
  } else {
    o.initial_thresholds = r.features.thresholds;
  }
  if (models.agreement_thresholds) o.agreement_thresholds = *models.agreement_thresholds;
  o.adaptation_enabled = r.adaptation.enabled && !o.initial_thresholds.empty();
  if (!r.adaptation.decay_c_per_signal.empty()) {
    o.decay_per_signal = r.adaptation.decay_c_per_signal;
  } else {
    o.decay_per_signal = {r.adaptation.decay_c};
  }
  o.min_samples_per_task = static_cast<std::size_t>(r.adaptation.min_samples_per_task);
  o.update_period_ns = static_cast<std::int64_t>(std::llround(r.adaptation.update_period_s * 1e9));
  return o;
}

ClassifierServiceOptions service_options(const config::Configuration& c, const ModelSet& models,
                                         std::uint64_t classifier_instance) {
  ClassifierServiceOptions o = service_options(c.recognition, models, classifier_instance);
  o.republish_period_ns = std::llround(c.ipc.labels.republish_period_s * 1e9);
  return o;
}

std::string check_alphabet(const config::FeatureParameters& features, const ModelSet& models) {
  const std::int64_t expected = features.alphabet_size();
  const int have = models.symbols();
  if (have != expected) {
    return fmt::format(
        "model alphabet has {} symbols, but recognition.features gives M = 2^(D·⌈log2 G⌉) = "
        "2^({}·{}) = {} (D = {} signals, G = {} subranges)",
        have, features.signals.size(), features.bits_per_signal(), expected,
        features.signals.size(), features.subranges);
  }
  if (models.features) {
    const FeatureModel& f = *models.features;
    if (f.signals.size() != features.signals.size() || f.subranges != features.subranges) {
      return fmt::format(
          "model features have {} signals and {} subranges, but recognition.features has {} "
          "signals and {} subranges",
          f.signals.size(), f.subranges, features.signals.size(), features.subranges);
    }
    for (std::size_t d = 0; d < f.signals.size(); ++d) {
      if (f.signals[d] != config::to_string(features.signals[d])) {
        return fmt::format(
            "model features signal {} is {}, but recognition.features.signals[{}] is {}", d,
            f.signals[d], d, config::to_string(features.signals[d]));
      }
    }
  }
  return {};
}

ClassifierService::ClassifierService(std::span<const TaskClassifierModel> classifiers,
                                     const ClassifierServiceOptions& options)
    : bank_(classifiers, options.mode),
      score_(options.score),
      instance_(options.classifier_instance),
      republish_period_ns_(options.republish_period_ns),
      adaptation_tasks_(modelled_tasks(classifiers)),
      update_period_ns_(options.update_period_ns) {
  if (instance_ == 0) {
    throw std::invalid_argument("classifier instance must not be 0");
  }
  if (republish_period_ns_ < 0) {
    throw std::invalid_argument("label republish period must not be negative");
  }
  const auto check_threshold = [](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0.0)) {
      throw std::invalid_argument(
          fmt::format("agreement threshold {}: expected a finite number > 0, got {}", name, v));
    }
  };
  const AgreementThresholdModel& agreement = options.agreement_thresholds;
  if (agreement.transportation_interactive_force_n) {
    check_threshold("transportation.interactive_force_n",
                    *agreement.transportation_interactive_force_n);
  }
  if (agreement.positioning_interactive_force_n) {
    check_threshold("positioning.interactive_force_n", *agreement.positioning_interactive_force_n);
  }
  if (agreement.carrying_interactive_acceleration_m_per_s2) {
    for (const double v : *agreement.carrying_interactive_acceleration_m_per_s2) {
      check_threshold("carrying.interactive_acceleration_m_per_s2", v);
    }
  }
  agreement_ = agreement;
  adaptation_index_.fill(-1);
  for (std::size_t i = 0; i < adaptation_tasks_.size(); ++i) {
    adaptation_index_[static_cast<std::size_t>(adaptation_tasks_[i])] = static_cast<int>(i);
  }
  const auto& th = options.initial_thresholds;
  if (!th.empty() && th.size() <= ipc::kMaxSignals &&
      std::all_of(th.begin(), th.end(), [&](const std::vector<double>& t) {
        return t.size() == th[0].size() && t.size() <= ipc::kMaxThresholdsPerSignal;
      })) {
    initial_thresholds_ = th;
  }
  if (options.hysteresis.size() == th.size() && th.size() <= ipc::kMaxSignals &&
      std::all_of(options.hysteresis.begin(), options.hysteresis.end(),
                  [](double h) { return std::isfinite(h) && h >= 0.0; })) {
    hysteresis_ = options.hysteresis;
  }
  if (!options.adaptation_enabled) {
    return;
  }
  if (th.empty() || th.size() > ipc::kMaxSignals) {
    throw std::invalid_argument(
        fmt::format("threshold adaptation needs 1..{} signals of thresholds, got {}",
                    ipc::kMaxSignals, th.size()));
  }
  if (options.decay_per_signal.size() != 1 && options.decay_per_signal.size() != th.size()) {
    throw std::invalid_argument(fmt::format("threshold adaptation: {} decay values for {} signals",
                                            options.decay_per_signal.size(), th.size()));
  }
  for (std::size_t d = 0; d < th.size(); ++d) {
    if (th[d].size() != th[0].size() || th[d].size() > ipc::kMaxThresholdsPerSignal) {
      throw std::invalid_argument(
          fmt::format("threshold adaptation: signal {} has {} thresholds", d, th[d].size()));
    }
    ThresholdAdaptationOptions a;
    a.tasks = static_cast<int>(adaptation_tasks_.size());
    a.min_samples_per_task = options.min_samples_per_task;
    // Bounded buffers: twice the minimum keeps the newest data when one task dominates.
    a.max_samples_per_task = 2 * options.min_samples_per_task;
    a.decay = options.decay_per_signal.size() == 1 ? options.decay_per_signal[0]
                                                   : options.decay_per_signal[d];
    a.clear_after_update = true;
    adaptation_.emplace_back(th[d], a);
  }
}

std::optional<ipc::TaskLabel> ClassifierService::on_event(const ipc::FeatureEventRecord& event,
                                                          std::int64_t now_ns) {
  ++stats_.events;
  if (expected_sequence_) {
    if (event.sequence > *expected_sequence_) {
      // The RT side dropped these (ring full): the history has a hole, but the windows only
      // reach back a few dozen symbols, so scoring continues on what arrived.
      stats_.events_missed += event.sequence - *expected_sequence_;
    } else if (event.sequence < *expected_sequence_) {
      // A sequence going back without a noticed epoch change is a new RT run: its symbols do
      // not continue the old history.
      writer_restarted();
    }
  }
  expected_sequence_ = event.sequence + 1;
  bank_.push(event.symbol);

  const Assistance active = bank_.mode() == ClassifierMode::pooled
                                ? Assistance::any
                                : assistance_of(event.active_assistance);
  const TaskRanking r = bank_.ranking(active, score_);
  if (!r.valid()) {
    ++stats_.unclassified;
    last_label_.reset();  // nothing to keep in force: the RT side's label lapses
    return std::nullopt;
  }
  ipc::TaskLabel label;
  label.classifier_instance = instance_;
  label.sequence = label_sequence_++;
  label.source_epoch = epoch_;
  label.source_event_sequence = event.sequence;
  label.source_event_timestamp_ns = event.timestamp_ns;
  label.publish_timestamp_ns = now_ns;
  std::array<bool, kTaskCount> ranked{};
  std::size_t k = 0;
  for (int i = 0; i < r.count; ++i) {
    const Task t = r.order[static_cast<std::size_t>(i)];
    const double s = r.score_by_task[static_cast<std::size_t>(t)];
    label.ranking[k++] = static_cast<std::uint8_t>(t);
    ranked[static_cast<std::size_t>(t)] = true;
    label.scores[static_cast<std::size_t>(t)] =
        std::isfinite(s) ? std::max(s, kImpossibleScore) : kImpossibleScore;
  }
  for (std::size_t t = 0; t < ranked.size(); ++t) {
    if (!ranked[t]) {
      label.ranking[k++] = static_cast<std::uint8_t>(t);
      label.scores[t] = kUnmodelledScore;
    }
  }
  ++stats_.labels;
  last_label_ = label;
  return label;
}

std::optional<ipc::TaskLabel> ClassifierService::republish(const ipc::SignalSampleRecord& sample,
                                                           std::int64_t now_ns) {
  if (republish_period_ns_ <= 0 || !last_label_ ||
      sample.timestamp_ns - last_label_->source_event_timestamp_ns < republish_period_ns_) {
    return std::nullopt;
  }
  ipc::TaskLabel label = *last_label_;
  label.sequence = label_sequence_++;
  label.source_epoch = epoch_;
  label.source_kind = static_cast<std::uint8_t>(ipc::LabelSource::signal_sample);
  label.source_event_sequence = sample.sequence;
  label.source_event_timestamp_ns = sample.timestamp_ns;
  label.publish_timestamp_ns = now_ns;
  last_label_ = label;
  ++stats_.republished;
  return label;
}

std::optional<ipc::ThresholdUpdate> ClassifierService::on_sample(
    const ipc::SignalSampleRecord& sample, std::int64_t now_ns) {
  ++stats_.samples;
  if (adaptation_.empty()) {
    return std::nullopt;
  }
  // THMS §IV-A3: samples are sorted by the classifier output. The label in force on the RT side
  // at this sample (current_label) is that output, aligned to the sample's time.
  const int task = sample.current_label < kTaskCount ? adaptation_index_[sample.current_label] : -1;
  if (task < 0 || sample.signal_count < adaptation_.size()) {
    ++stats_.samples_unlabelled;
    return std::nullopt;
  }
  for (std::size_t d = 0; d < adaptation_.size(); ++d) {
    adaptation_[d].add_sample(task, sample.signal_values[d]);
  }
  if (!std::all_of(adaptation_.begin(), adaptation_.end(),
                   [](const ThresholdAdaptation& a) { return a.ready(); })) {
    return std::nullopt;
  }
  if (last_update_attempt_ns_ &&
      sample.timestamp_ns - *last_update_attempt_ns_ < update_period_ns_) {
    return std::nullopt;
  }
  last_update_attempt_ns_ = sample.timestamp_ns;
  bool changed = false;
  for (auto& a : adaptation_) {
    changed = a.update().has_value() || changed;
  }
  if (!changed) {
    return std::nullopt;
  }
  return threshold_update(now_ns);
}

std::optional<ipc::ThresholdUpdate> ClassifierService::threshold_update(std::int64_t now_ns) {
  const std::vector<std::vector<double>> in_force = thresholds();
  const bool has_features = !in_force.empty() && !in_force[0].empty();
  ipc::ThresholdUpdate u;
  if (agreement_.transportation_interactive_force_n) {
    u.agreement_present |= ipc::kAgreementTransportation;
    u.agreement_transportation_force_n = *agreement_.transportation_interactive_force_n;
  }
  if (agreement_.positioning_interactive_force_n) {
    u.agreement_present |= ipc::kAgreementPositioning;
    u.agreement_positioning_force_n = *agreement_.positioning_interactive_force_n;
  }
  if (agreement_.carrying_interactive_acceleration_m_per_s2) {
    u.agreement_present |= ipc::kAgreementCarrying;
    u.agreement_carrying_acceleration_m_per_s2 =
        *agreement_.carrying_interactive_acceleration_m_per_s2;
  }
  if (!has_features && u.agreement_present == 0) {
    return std::nullopt;
  }
  u.sequence = threshold_sequence_++;
  u.publish_timestamp_ns = now_ns;
  if (has_features) {
    u.signal_count = static_cast<std::uint8_t>(in_force.size());
    u.thresholds_per_signal = static_cast<std::uint8_t>(in_force[0].size());
    for (std::size_t d = 0; d < in_force.size(); ++d) {
      std::copy(in_force[d].begin(), in_force[d].end(), u.thresholds[d].begin());
    }
    if (hysteresis_.size() == in_force.size()) {
      u.has_hysteresis = 1;
      std::copy(hysteresis_.begin(), hysteresis_.end(), u.hysteresis.begin());
    }
  }
  ++stats_.threshold_updates;
  return u;
}

void ClassifierService::writer_restarted(std::uint64_t epoch) noexcept {
  epoch_ = epoch;
  writer_restarted();
}

void ClassifierService::writer_restarted() noexcept {
  bank_.reset();
  last_label_.reset();  // the new run's stream has none of its records
  expected_sequence_.reset();
  ++stats_.writer_restarts;
}

std::vector<std::vector<double>> ClassifierService::thresholds() const {
  if (adaptation_.empty()) {
    return initial_thresholds_;
  }
  std::vector<std::vector<double>> out;
  for (const auto& a : adaptation_) {
    out.push_back(a.thresholds());
  }
  return out;
}

}  // namespace teleassist::classifier
