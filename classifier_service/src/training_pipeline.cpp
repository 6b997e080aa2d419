#include "teleassist/classifier_service/training_pipeline.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "teleassist/classifier_service/feature_extraction.hpp"
#include "teleassist/classifier_service/kmeans.hpp"

namespace teleassist::classifier {
namespace {

namespace fs = std::filesystem;
using config::AssistanceLaw;

std::string signal_name(config::FeatureSignal s) {
  return std::string(config::to_string(s));
}

std::size_t rows_for(double seconds, double sample_rate_hz) {
  return static_cast<std::size_t>(std::max(0.0, std::round(seconds * sample_rate_hz)));
}

// The law the configuration switches on for a task (idle always selects none).
AssistanceLaw own_law(Task task, const config::TaskAssistanceParameters& p) noexcept {
  switch (task) {
    case Task::transportation:
      return p.transportation;
    case Task::positioning:
      return p.positioning;
    case Task::carrying:
      return p.carrying;
    case Task::idle:
      break;
  }
  return AssistanceLaw::none;
}

std::string percent(double share) {
  return fmt::format("{:.1f} %", 100.0 * share);
}

}  // namespace

TrainingTrial make_training_trial(std::string name, std::span<const ipc::RecordingRow> rows) {
  if (rows.empty()) {
    throw std::invalid_argument(name + ": the recording has no rows");
  }
  TrainingTrial t;
  t.name = std::move(name);
  t.signal_count = rows.front().signal_count;
  if (t.signal_count < 1) {
    throw std::invalid_argument(t.name + ": row 1: signal_count is 0, expected the D ≥ 1 " +
                                "feature signals");
  }
  const auto d = static_cast<std::size_t>(t.signal_count);
  t.ground_truth.reserve(rows.size());
  t.assistance.reserve(rows.size());
  t.master_speed_m_per_s.reserve(rows.size());
  t.signals.reserve(rows.size() * d);
  t.interactive_force_n.reserve(rows.size());
  t.interactive_acceleration_m_per_s2.reserve(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    if (r.signal_count != t.signal_count) {
      throw std::invalid_argument(fmt::format(
          "{}: row {}: signal_count is {}, the first row has {}; a recording has one set of "
          "feature signals",
          t.name, i + 1, r.signal_count, t.signal_count));
    }
    t.ground_truth.push_back(r.safe_stop ? ipc::kNoLabel : r.ground_truth);
    t.assistance.push_back(r.assistance);
    const auto& v = r.master_velocity_m_per_s;
    t.master_speed_m_per_s.push_back(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
    t.signals.insert(t.signals.end(), r.signals.begin(),
                     r.signals.begin() + static_cast<std::ptrdiff_t>(d));
    t.interactive_force_n.push_back(r.interactive_force_n);
    t.interactive_acceleration_m_per_s2.push_back(r.interactive_acceleration_m_per_s2);
  }
  return t;
}

std::vector<TrainingTrial> read_training_directory(const fs::path& directory) {
  std::error_code ec;
  if (!fs::exists(directory, ec)) {
    throw std::invalid_argument(
        fmt::format("--recordings: expected a directory of recordings, got '{}', which does "
                    "not exist",
                    directory.string()));
  }
  if (!fs::is_directory(directory, ec)) {
    throw std::invalid_argument(
        fmt::format("--recordings: expected a directory of recordings, got '{}', which is not "
                    "a directory",
                    directory.string()));
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(directory)) {
    if (entry.is_regular_file() && entry.path().extension() == ".csv") {
      files.push_back(entry.path());
    }
  }
  // Sorted by file name, so the training data (and the model file) do not depend on the
  // order the file system lists them in.
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    throw std::invalid_argument(
        fmt::format("--recordings: expected at least one *.csv recording in '{}', found none",
                    directory.string()));
  }
  std::vector<TrainingTrial> trials;
  for (const auto& f : files) {
    const auto rows = ipc::read_recording(f);
    trials.push_back(make_training_trial(f.string(), rows));
    trials.back().name = f.filename().string();
    for (const std::string& line : ipc::read_recording_header_lines(f)) {
      const auto value = [&](std::string_view key) -> std::optional<std::uint64_t> {
        if (!line.starts_with(key)) return std::nullopt;
        std::uint64_t v = 0;
        const char* begin = line.data() + key.size();
        const char* end = line.data() + line.size();
        const auto r = std::from_chars(begin, end, v);
        if (r.ec != std::errc{} || r.ptr != end || begin == end) {
          throw std::invalid_argument(fmt::format(
              "{}: header line '# {}': expected '{}<unsigned integer>'", f.string(), line, key));
        }
        return v;
      };
      if (auto s = value("seed ")) trials.back().seed = s;
      if (auto s = value("population_seed ")) trials.back().population_seed = s;
    }
  }
  return trials;
}

std::vector<TaskSegment> task_segments(const TrainingTrial& trial, std::size_t trial_index,
                                       bool split_at_assistance_changes) {
  std::vector<TaskSegment> out;
  const std::size_t n = trial.rows();
  std::size_t i = 0;
  while (i < n) {
    const std::uint8_t gt = trial.ground_truth[i];
    std::size_t j = i + 1;
    while (j < n && trial.ground_truth[j] == gt &&
           (!split_at_assistance_changes || trial.assistance[j] == trial.assistance[i])) {
      ++j;
    }
    if (gt < kTaskCount) {
      out.push_back({trial_index, i, j, static_cast<Task>(gt), trial.assistance[i]});
    }
    i = j;
  }
  return out;
}

std::vector<TaskSegment> steady_state_windows(const TrainingTrial& trial, std::size_t trial_index,
                                              double speed_m_per_s, std::size_t min_rows) {
  std::vector<TaskSegment> out;
  for (const auto& segment : task_segments(trial, trial_index, false)) {
    std::size_t i = segment.begin;
    while (i < segment.end) {
      if (!(trial.master_speed_m_per_s[i] < speed_m_per_s)) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < segment.end && trial.master_speed_m_per_s[j] < speed_m_per_s) {
        ++j;
      }
      if (j - i >= std::max<std::size_t>(min_rows, 1)) {
        TaskSegment w = segment;
        w.begin = i;
        w.end = j;
        w.assistance = trial.assistance[i];
        out.push_back(w);
      }
      i = j;
    }
  }
  return out;
}

HysteresisResult steady_state_hysteresis(std::span<const TrainingTrial> trials,
                                         const config::HysteresisParameters& parameters,
                                         double speed_m_per_s, std::size_t min_rows) {
  if (trials.empty()) {
    throw std::invalid_argument("no recordings for the hysteresis");
  }
  const int d_count = trials.front().signal_count;
  HysteresisResult result;
  // deviations[d]: u − mean(u of its window), pooled over all windows (THMS eq. 1–2: "the
  // deviation of each of the signals from its average value in the steady state"). Every window
  // has its own mean because the steady level differs between holds.
  std::vector<std::vector<double>> deviations(static_cast<std::size_t>(d_count));
  for (std::size_t t = 0; t < trials.size(); ++t) {
    const auto& trial = trials[t];
    for (const auto& w : steady_state_windows(trial, t, speed_m_per_s, min_rows)) {
      ++result.windows;
      result.samples += w.end - w.begin;
      for (int d = 0; d < d_count; ++d) {
        double sum = 0.0;
        for (std::size_t i = w.begin; i < w.end; ++i) {
          sum += trial.sample(i)[static_cast<std::size_t>(d)];
        }
        const double mean = sum / static_cast<double>(w.end - w.begin);
        auto& dev = deviations[static_cast<std::size_t>(d)];
        for (std::size_t i = w.begin; i < w.end; ++i) {
          dev.push_back(trial.sample(i)[static_cast<std::size_t>(d)] - mean);
        }
      }
    }
  }
  if (result.windows == 0) {
    throw std::invalid_argument(fmt::format(
        "hysteresis: no steady-state window in the recordings (|ẋ_m| < {:g} m/s for at least {} "
        "rows within one ground-truth segment); lower the requirement (--steady-min-duration, "
        "--steady-speed) or set recognition.features.hysteresis.values",
        speed_m_per_s, min_rows));
  }
  for (const auto& dev : deviations) {
    result.hysteresis.push_back(
        hysteresis_from_steady_state(dev, parameters.statistic, parameters.factor));
  }
  return result;
}

std::vector<std::vector<double>> training_thresholds(std::span<const TrainingTrial> trials,
                                                     std::span<const Task> tasks, int subranges,
                                                     const config::KMeansParameters& kmeans) {
  if (trials.empty() || tasks.empty()) {
    throw std::invalid_argument("K-means thresholds: no recordings or no task");
  }
  const auto d_count = static_cast<std::size_t>(trials.front().signal_count);
  KMeansOptions options;
  options.max_iterations = kmeans.max_iterations;
  options.tolerance = kmeans.tolerance;
  std::vector<std::vector<double>> thresholds(
      d_count, std::vector<double>(static_cast<std::size_t>(subranges - 1), 0.0));
  std::vector<double> samples;
  for (std::size_t d = 0; d < d_count; ++d) {
    for (const Task task : tasks) {
      samples.clear();
      for (const auto& trial : trials) {
        for (std::size_t i = 0; i < trial.rows(); ++i) {
          if (trial.ground_truth[i] == static_cast<std::uint8_t>(task)) {
            samples.push_back(trial.sample(i)[d]);
          }
        }
      }
      std::vector<double> th;
      try {
        th = task_thresholds(samples, subranges, options);  // THMS eq. 4–5
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(fmt::format("K-means thresholds of signal {}, task '{}': {}", d,
                                                to_string(task), e.what()));
      }
      for (std::size_t g = 0; g < th.size(); ++g) {
        thresholds[d][g] += th[g];
      }
    }
    for (double& th : thresholds[d]) {
      th /= static_cast<double>(tasks.size());  // THMS eq. 6: mean over the R tasks
    }
  }
  return thresholds;
}

Assistance classifier_assistance(config::AssistanceLaw law) noexcept {
  switch (law) {
    case AssistanceLaw::none:
      return Assistance::none;
    case AssistanceLaw::transportation:
      return Assistance::transportation;
    case AssistanceLaw::positioning:
    case AssistanceLaw::static_friction:
      return Assistance::positioning;
    case AssistanceLaw::carrying:
      return Assistance::carrying;
  }
  return Assistance::none;
}

SequenceCut cut_sequences(std::span<const TrainingTrial> trials, const FeatureModel& features,
                          std::span<const Task> tasks, bool per_assistance,
                          std::size_t min_length) {
  std::vector<SignalQuantizerConfig> quantizers;
  for (std::size_t d = 0; d < features.thresholds.size(); ++d) {
    quantizers.push_back({features.thresholds[d], features.hysteresis[d]});
  }
  FeatureExtractor extractor(features.subranges, quantizers);
  SequenceCut cut;
  FeatureEventBuffer events{};
  for (std::size_t t = 0; t < trials.size(); ++t) {
    const auto& trial = trials[t];
    if (trial.signal_count != extractor.signals()) {
      throw std::invalid_argument(
          fmt::format("{}: the recording has {} feature signals, the configuration {}", trial.name,
                      trial.signal_count, extractor.signals()));
    }
    // One extractor run over the whole trial, as the RT cycle quantises continuously: the level
    // state carries over task changes, so the first symbol of a segment is the first change in
    // it (THMS: event-triggered).
    extractor.reset();
    const auto segments = task_segments(trial, t, per_assistance);
    std::size_t next_segment = 0;
    std::vector<SymbolSequence> segment_symbols(segments.size());
    for (std::size_t i = 0; i < trial.rows(); ++i) {
      const std::size_t n =
          extractor.process(trial.sample(i), i, static_cast<std::int64_t>(i), events);
      while (next_segment < segments.size() && segments[next_segment].end <= i) {
        ++next_segment;
      }
      if (next_segment < segments.size() && segments[next_segment].begin <= i) {
        for (std::size_t e = 0; e < n; ++e) {
          segment_symbols[next_segment].push_back(events[e].symbol);
        }
      }
    }
    for (std::size_t s = 0; s < segments.size(); ++s) {
      const auto& seg = segments[s];
      if (std::find(tasks.begin(), tasks.end(), seg.task) == tasks.end()) {
        ++cut.skipped_tasks;
        continue;
      }
      ++cut.segments;
      if (segment_symbols[s].size() < std::max<std::size_t>(min_length, 1)) {
        ++cut.skipped_short;
        continue;
      }
      cut.sequences.push_back(
          {seg.task, per_assistance ? classifier_assistance(seg.assistance) : Assistance::any, t,
           seg.begin, seg.end - seg.begin, std::move(segment_symbols[s])});
    }
  }
  return cut;
}

std::vector<SequenceSummary> summarise_sequences(std::span<const LabelledSequence> sequences) {
  std::vector<SequenceSummary> out;
  for (const auto& q : sequences) {
    auto it = std::find_if(out.begin(), out.end(), [&](const SequenceSummary& s) {
      return s.task == q.task && s.assistance == q.assistance;
    });
    if (it == out.end()) it = out.insert(out.end(), {q.task, q.assistance, 0, 0, 0});
    ++it->sequences;
    it->symbols += q.symbols.size();
    it->rows += q.segment_rows;
  }
  std::sort(out.begin(), out.end(), [](const SequenceSummary& a, const SequenceSummary& b) {
    return std::pair{a.assistance, a.task} < std::pair{b.assistance, b.task};
  });
  return out;
}

std::optional<SeparatingThreshold> separating_threshold(std::span<const double> correct,
                                                        std::span<const double> wrong) {
  if (correct.empty() || wrong.empty()) {
    return std::nullopt;
  }
  // AGR eq. 2: DC fires at |f_i| ≥ DT; every correct peak stays below, wrong ones above reach it.
  const double top = *std::max_element(correct.begin(), correct.end());
  std::vector<double> above;  // the largest correct peak, then every wrong peak above it
  above.push_back(top);
  for (const double w : wrong) {
    if (w > top) above.push_back(w);
  }
  if (above.size() < 2) {
    return std::nullopt;
  }
  // "Considerably above": DT in the widest gap (by ratio, the peaks span decades) between
  // consecutive values, so wrong peaks that only just clear the correct ones do not pull DT to
  // the top of the correct assistance's range.
  std::sort(above.begin(), above.end());
  std::size_t gap = 0;
  const auto ratio = [&](std::size_t i) {
    return above[i] > 0.0 ? above[i + 1] / above[i] : std::numeric_limits<double>::infinity();
  };
  for (std::size_t i = 1; i + 1 < above.size(); ++i) {
    if (ratio(i) > ratio(gap)) gap = i;
  }
  const double threshold = 0.5 * (above[gap] + above[gap + 1]);
  return SeparatingThreshold{threshold, *agreement_balanced_accuracy(correct, wrong, threshold)};
}

std::optional<double> agreement_balanced_accuracy(std::span<const double> correct,
                                                  std::span<const double> wrong, double dt) {
  if (correct.empty() || wrong.empty()) return std::nullopt;
  const auto below =
      std::count_if(correct.begin(), correct.end(), [&](double v) { return v < dt; });
  const auto above = std::count_if(wrong.begin(), wrong.end(), [&](double v) { return v >= dt; });
  return 0.5 * (static_cast<double>(below) / static_cast<double>(correct.size()) +
                static_cast<double>(above) / static_cast<double>(wrong.size()));
}

std::optional<double> best_agreement_balanced_accuracy(std::span<const double> correct,
                                                       std::span<const double> wrong) {
  if (correct.empty() || wrong.empty()) return std::nullopt;
  // DC fires at |x| ≥ DT: every distinct peak is a candidate edge, +∞ is "never fires".
  double best =
      *agreement_balanced_accuracy(correct, wrong, std::numeric_limits<double>::infinity());
  for (const auto* peaks : {&correct, &wrong}) {
    for (const double dt : *peaks) {
      best = std::max(best, *agreement_balanced_accuracy(correct, wrong, dt));
    }
  }
  return best;
}

PeakSummary summarise_peaks(std::span<const double> peaks) {
  PeakSummary s;
  s.segments = peaks.size();
  if (peaks.empty()) return s;
  std::vector<double> v(peaks.begin(), peaks.end());
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  const std::size_t n = v.size();
  s.median = n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return s;
}

std::string describe(const AgreementCriterionReport& c) {
  const auto peaks = [](const PeakSummary& p) {
    return p.segments == 0 ? std::string("none")
                           : fmt::format("{:.3g}/{:.3g}/{:.3g}", p.min, p.median, p.max);
  };
  const auto share = [](const std::optional<double>& v) {
    return v ? percent(*v) : std::string("n/a");
  };
  const std::string accuracy =
      fmt::format("balanced accuracy {}, best of any DT {}", share(c.balanced_accuracy),
                  share(c.best_balanced_accuracy));
  const std::string tail = fmt::format("({}; peaks min/median/max correct {}, wrong {})", accuracy,
                                       peaks(c.correct_peaks), peaks(c.wrong_peaks));
  switch (c.basis) {
    case AgreementBasis::separated:
      return fmt::format("agreement {}: {:.6g} separates {} correct from {} wrong segments {}",
                         c.name, c.chosen, c.correct_segments, c.wrong_segments, tail);
    case AgreementBasis::switched_off:
      return fmt::format(
          "agreement {}: switched off, {:.6g} = {:g} x the largest of {} correct peaks: {} of {} "
          "wrong-assistance peaks lie above every correct one (fewer than {:g} %: nothing to "
          "separate clearly), so DC would mostly correct right labels {}",
          c.name, c.chosen, kSwitchedOffFactor, c.correct_segments, c.wrong_above_correct,
          c.wrong_segments, 100.0 * kMinDetectedWrongShare, tail);
    case AgreementBasis::configured:
      break;
  }
  return fmt::format(
      "agreement {}: kept the configured {:.6g} ({} correct, {} wrong-assistance segments: "
      "nothing to separate)",
      c.name, c.configured, c.correct_segments, c.wrong_segments);
}

AgreementCriterionReport choose_agreement_threshold(std::string name,
                                                    std::span<const double> correct,
                                                    std::span<const double> wrong,
                                                    double configured) {
  AgreementCriterionReport r;
  r.name = std::move(name);
  r.correct_segments = correct.size();
  r.wrong_segments = wrong.size();
  r.configured = configured;
  r.correct_peaks = summarise_peaks(correct);
  r.wrong_peaks = summarise_peaks(wrong);
  if (!correct.empty()) {
    r.wrong_above_correct = static_cast<std::size_t>(std::count_if(
        wrong.begin(), wrong.end(), [&](double w) { return w > r.correct_peaks.max; }));
  }
  r.learnt = separating_threshold(correct, wrong);
  const bool clearly_above =
      !wrong.empty() && static_cast<double>(r.wrong_above_correct) >=
                            kMinDetectedWrongShare * static_cast<double>(wrong.size());
  if (r.learnt && clearly_above) {
    r.basis = AgreementBasis::separated;
    r.chosen = r.learnt->threshold;
  } else if (!correct.empty() && !wrong.empty() && r.correct_peaks.max > 0.0) {
    r.learnt.reset();
    r.basis = AgreementBasis::switched_off;
    r.chosen = kSwitchedOffFactor * r.correct_peaks.max;
  } else {
    r.basis = AgreementBasis::configured;
    r.chosen = configured;
  }
  r.balanced_accuracy = agreement_balanced_accuracy(correct, wrong, r.chosen);
  r.best_balanced_accuracy = best_agreement_balanced_accuracy(correct, wrong);
  return r;
}

AgreementResult agreement_thresholds(std::span<const TrainingTrial> trials,
                                     const config::Configuration& configuration,
                                     std::size_t transition_exclusion_rows) {
  const auto& agreement = configuration.agreement;
  const auto& task_law = configuration.control.assistance.task_assistance;
  // Criteria: 0 = CT force, 1 = CP force, 2..4 = CA acceleration x, y, z.
  constexpr std::size_t kCriteria = 5;
  std::array<std::vector<double>, kCriteria> correct;
  std::array<std::vector<double>, kCriteria> wrong;
  for (std::size_t t = 0; t < trials.size(); ++t) {
    const auto& trial = trials[t];
    for (const auto& seg : task_segments(trial, t, true)) {
      if (seg.task == Task::idle || seg.end - seg.begin <= 2 * transition_exclusion_rows) {
        continue;  // idle selects no assistance; too short: nothing left after the exclusion
      }
      const std::size_t begin = seg.begin + transition_exclusion_rows;
      const std::size_t end = seg.end - transition_exclusion_rows;
      const bool is_correct = seg.assistance == own_law(seg.task, task_law);
      const auto force_peak = [&](const config::ForceAgreementParameters& p) {
        double peak = 0.0;
        for (std::size_t i = begin; i < end; ++i) {
          for (std::size_t k = 0; k < 3; ++k) {
            if (p.axes[k]) peak = std::max(peak, std::abs(trial.interactive_force_n[i][k]));
          }
        }
        return peak;
      };
      switch (seg.assistance) {
        case AssistanceLaw::none:
          break;
        case AssistanceLaw::transportation:
          (is_correct ? correct : wrong)[0].push_back(force_peak(agreement.transportation));
          break;
        case AssistanceLaw::positioning:
        case AssistanceLaw::static_friction:
          (is_correct ? correct : wrong)[1].push_back(force_peak(agreement.positioning));
          break;
        case AssistanceLaw::carrying:
          for (std::size_t k = 0; k < 3; ++k) {
            double peak = 0.0;
            for (std::size_t i = begin; i < end; ++i) {
              peak = std::max(peak, std::abs(trial.interactive_acceleration_m_per_s2[i][k]));
            }
            (is_correct ? correct : wrong)[2 + k].push_back(peak);
          }
          break;
      }
    }
  }
  AgreementResult result;
  const auto choose = [&](std::size_t c, std::string name, double configured) {
    result.criteria.push_back(
        choose_agreement_threshold(std::move(name), correct[c], wrong[c], configured));
    return result.criteria.back().chosen;
  };
  result.thresholds.transportation_interactive_force_n =
      choose(0, "transportation", agreement.transportation.interactive_force_n);
  result.thresholds.positioning_interactive_force_n =
      choose(1, "positioning", agreement.positioning.interactive_force_n);
  std::array<double, 3> ca{};
  for (std::size_t k = 0; k < 3; ++k) {
    const double configured =
        agreement.carrying.interactive_acceleration_m_per_s2[static_cast<Eigen::Index>(k)];
    if (agreement.carrying.axes[k]) {
      ca[k] = choose(2 + k, "carrying." + std::string(config::kAxisNames[k]), configured);
    } else {
      ca[k] = configured;  // the criterion does not evaluate this axis: nothing to learn
    }
  }
  result.thresholds.carrying_interactive_acceleration_m_per_s2 = ca;
  return result;
}

ModelSet train_models(std::span<const TrainingTrial> trials,
                      const config::Configuration& configuration, const TrainingOptions& options,
                      TrainingReport* report, const ProgressCallback& progress) {
  const auto say = [&progress](const std::string& line) {
    if (progress) progress(line);
  };
  if (trials.empty()) {
    throw std::invalid_argument("no recordings to train from");
  }
  if (options.min_sequences_per_task < 1) {
    throw std::invalid_argument("min_sequences_per_task must be at least 1");
  }
  TrainingReport local;
  TrainingReport& rep = report != nullptr ? *report : local;
  rep = TrainingReport{};
  const auto& rec = configuration.recognition;
  const auto& feat = rec.features;
  const int d_count = static_cast<int>(feat.signals.size());
  const double rate = configuration.scenario.sample_rate_hz;
  rep.trials = trials.size();
  for (const auto& t : trials) {
    rep.rows += t.rows();
    if (t.signal_count != d_count) {
      throw std::invalid_argument(
          fmt::format("{}: the recording has {} feature signals, the configuration's "
                      "recognition.features.signals has {}",
                      t.name, t.signal_count, d_count));
    }
  }

  // Modelled tasks: those present in the ground truth; idle only with an idle HMM (DESIGN §3.1).
  std::array<bool, kTaskCount> present{};
  for (const auto& t : trials) {
    for (const auto gt : t.ground_truth) {
      if (gt < kTaskCount) present[gt] = true;
    }
  }
  for (int k = 0; k < kTaskCount; ++k) {
    const auto task = static_cast<Task>(k);
    if (present[static_cast<std::size_t>(k)] &&
        (task != Task::idle || !rec.classifier.idle_from_grasp)) {
      rep.tasks.push_back(task);
    }
  }
  if (rep.tasks.empty()) {
    throw std::invalid_argument(
        "no task to model: the recordings' ground truth has no transportation, positioning or "
        "carrying rows (idle is modelled only with recognition.classifier.idle_from_grasp: "
        "false)");
  }
  say(fmt::format("read {} recordings, {} rows; tasks {}", rep.trials, rep.rows, [&] {
    std::string s;
    for (const Task t : rep.tasks) s += (s.empty() ? "" : ", ") + std::string(to_string(t));
    return s;
  }()));

  // Step 2: hysteresis (THMS eq. 1–2).
  FeatureModel features;
  for (const auto s : feat.signals) features.signals.push_back(signal_name(s));
  features.subranges = feat.subranges;
  if (!feat.hysteresis.values.empty()) {
    rep.hysteresis_from_config = true;
    features.hysteresis = feat.hysteresis.values;
    say("hysteresis: recognition.features.hysteresis.values of the configuration");
  } else {
    rep.hysteresis = steady_state_hysteresis(
        trials, feat.hysteresis, options.steady_speed_m_per_s,
        std::max<std::size_t>(rows_for(options.steady_min_duration_s, rate), 1));
    features.hysteresis = rep.hysteresis.hysteresis;
    say(fmt::format("hysteresis: {} steady-state windows, {} rows: [{}]", rep.hysteresis.windows,
                    rep.hysteresis.samples, fmt::join(features.hysteresis, ", ")));
  }

  // Step 3: thresholds (THMS eq. 4–6).
  if (!feat.thresholds.empty()) {
    rep.thresholds_from_config = true;
    features.thresholds = feat.thresholds;
    say("thresholds: recognition.features.thresholds of the configuration");
  } else {
    features.thresholds = training_thresholds(trials, rep.tasks, feat.subranges, rec.kmeans);
    for (std::size_t d = 0; d < features.thresholds.size(); ++d) {
      say(fmt::format("thresholds {}: [{}]", features.signals[d],
                      fmt::join(features.thresholds[d], ", ")));
    }
  }

  // Step 3b: no δ larger than its signal's bands (hysteresis_within_bands).
  rep.hysteresis_before_bounds = features.hysteresis;
  for (std::size_t d = 0; d < features.hysteresis.size() && d < features.thresholds.size(); ++d) {
    double signal_min = std::numeric_limits<double>::infinity();
    for (const auto& trial : trials) {
      for (std::size_t i = 0; i < trial.rows(); ++i) {
        const double u = trial.sample(i)[d];
        if (std::isfinite(u)) signal_min = std::min(signal_min, u);
      }
    }
    if (!std::isfinite(signal_min)) signal_min = 0.0;
    signal_min = std::min(signal_min, features.thresholds[d].front());
    const double bounded =
        hysteresis_within_bands(features.hysteresis[d], features.thresholds[d], signal_min);
    if (bounded < features.hysteresis[d]) {
      say(fmt::format("hysteresis {}: {:.6g} bounded to {:.6g} ({} of the narrowest band)",
                      features.signals[d], features.hysteresis[d], bounded, kHysteresisBandShare));
      features.hysteresis[d] = bounded;
    }
  }

  // Step 4: sequences.
  const bool per_assistance = options.mode == ClassifierMode::per_assistance;
  rep.cut = cut_sequences(trials, features, rep.tasks, per_assistance, options.min_sequence_length);
  rep.sequence_summary = summarise_sequences(rep.cut.sequences);
  say(
      fmt::format("sequences: {} from {} task segments ({} shorter than {} symbols skipped, {} "
                  "segments of unmodelled tasks skipped)",
                  rep.cut.sequences.size(), rep.cut.segments, rep.cut.skipped_short,
                  options.min_sequence_length, rep.cut.skipped_tasks));

  // Step 5: HMMs.
  ModelSelectionOptions selection;
  selection.state_candidates = rec.hmm.state_candidates;
  selection.symbols = static_cast<int>(feat.alphabet_size());
  selection.restarts = rec.hmm.restarts;
  selection.baum_welch.max_iterations = rec.hmm.max_iterations;
  selection.baum_welch.tolerance = rec.hmm.tolerance;
  selection.baum_welch.emission_floor = rec.hmm.emission_floor;
  selection.validation_fraction = rec.hmm.validation_fraction;
  selection.seed = options.seed;

  std::vector<Assistance> assistances;
  if (per_assistance) {
    std::array<bool, kAssistanceCount> seen{};
    for (const auto& s : rep.cut.sequences) seen[static_cast<std::size_t>(s.assistance)] = true;
    for (int a = 0; a < kAssistanceCount; ++a) {
      if (seen[static_cast<std::size_t>(a)]) assistances.push_back(static_cast<Assistance>(a));
    }
  } else {
    assistances.push_back(Assistance::any);
  }
  ModelSet set;
  for (const Assistance a : assistances) {
    std::vector<TaskSequences> data;
    ClassifierTrainingReport cr;
    cr.assistance = a;
    std::string shortage;
    for (const Task task : rep.tasks) {
      TaskSequences ts{task, {}};
      for (const auto& s : rep.cut.sequences) {
        if (s.assistance == a && s.task == task) ts.sequences.push_back(s.symbols);
      }
      cr.sequences_per_task.push_back(ts.sequences.size());
      if (ts.sequences.size() < options.min_sequences_per_task) {
        shortage += fmt::format("{}{} has {}", shortage.empty() ? "" : ", ", to_string(task),
                                ts.sequences.size());
      }
      data.push_back(std::move(ts));
    }
    if (!shortage.empty()) {
      const std::string why =
          fmt::format("assistance '{}': too few sequences ({}; at least {} per task needed)",
                      to_string(a), shortage, options.min_sequences_per_task);
      if (!per_assistance) {
        throw std::invalid_argument("cannot train the pooled classifier: " + why);
      }
      rep.skipped_assistances.push_back(why);
      say("warning: skipped " + why);
      continue;
    }
    say(fmt::format("classifier '{}': {}", to_string(a), [&] {
      std::string s;
      for (std::size_t r = 0; r < data.size(); ++r) {
        s += fmt::format("{}{} {} sequences", r ? ", " : "", to_string(data[r].task),
                         data[r].sequences.size());
      }
      return s;
    }()));
    const auto prefix = fmt::format("classifier '{}': ", to_string(a));
    set.classifiers.push_back(select_models(data, selection, a, &cr.selection,
                                            [&](const std::string& l) { say(prefix + l); }));
    const auto& chosen = cr.selection.combinations[cr.selection.chosen];
    say(fmt::format("{}chose states {} ({:.2f} % of {} validation sequences)", prefix,
                    fmt::join(chosen.states, ","), chosen.validation_rate,
                    cr.selection.validation_sequences));
    rep.classifiers.push_back(std::move(cr));
  }
  if (set.classifiers.empty()) {
    throw std::invalid_argument(
        "per_assistance: no assistance has enough sequences for a classifier (" +
        fmt::format("{}", fmt::join(rep.skipped_assistances, "; ")) + ")");
  }

  // Step 6: agreement thresholds (AGR §2.5).
  rep.agreement =
      agreement_thresholds(trials, configuration, rows_for(options.transition_exclusion_s, rate));

  set.header_comments.push_back("written by teleassist train (docs/training.md)");
  set.header_comments.push_back(fmt::format("{} recordings: {}", trials.size(), [&] {
    std::string s;
    for (const auto& t : trials) s += (s.empty() ? "" : " ") + t.name;
    return s;
  }()));
  set.header_comments.push_back(fmt::format("mode {}, seed {}, {} sequences ({} too short skipped)",
                                            to_string(options.mode), options.seed,
                                            rep.cut.sequences.size(), rep.cut.skipped_short));
  set.header_comments.push_back(
      rep.hysteresis_from_config
          ? std::string("hysteresis: from the configuration")
          : fmt::format("hysteresis: {} x {} of the deviation from the mean in {} steady-state "
                        "windows (|v_m| < {:g} m/s for >= {:g} s)",
                        feat.hysteresis.factor, config::to_string(feat.hysteresis.statistic),
                        rep.hysteresis.windows, options.steady_speed_m_per_s,
                        options.steady_min_duration_s));
  set.header_comments.push_back(rep.thresholds_from_config
                                    ? std::string("thresholds: from the configuration")
                                    : std::string("thresholds: K-means per task, mean over tasks"));
  for (const auto& why : rep.skipped_assistances) {
    set.header_comments.push_back("skipped " + why);
  }
  for (const auto& c : rep.agreement.criteria) {
    const std::string line = describe(c);
    say(line);
    set.header_comments.push_back(line);
  }
  set.features = std::move(features);
  set.agreement_thresholds = rep.agreement.thresholds;
  // Seeds are recorded only when every recording names its seed: a partial list would let an
  // evaluation on the others' seeds pass as disjoint.
  if (std::all_of(trials.begin(), trials.end(), [](const TrainingTrial& t) { return t.seed; })) {
    TrainingSeeds seeds;
    std::vector<std::uint64_t> trial_seeds;
    for (const auto& t : trials) {
      trial_seeds.push_back(*t.seed);
      if (t.population_seed &&
          std::find(seeds.population_seeds.begin(), seeds.population_seeds.end(),
                    *t.population_seed) == seeds.population_seeds.end()) {
        seeds.population_seeds.push_back(*t.population_seed);
      }
    }
    std::sort(seeds.population_seeds.begin(), seeds.population_seeds.end());
    seeds.trial_ranges = TrainingSeeds::ranges_of(std::move(trial_seeds));
    set.training_seeds = std::move(seeds);
  }
  return set;
}

}  // namespace teleassist::classifier
