// Recognition metrics: definitions in recognition_metrics.hpp and docs/evaluation.md.

#include "teleassist/hil_mocks/recognition_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <utility>

#include "teleassist/hil_mocks/evaluation.hpp"

namespace teleassist::hil_mocks {
namespace {

bool known_task(std::uint8_t task) noexcept {
  return task < kTasks;
}

std::uint8_t judged_label(const ipc::RecordingRow& row, LabelSource source) noexcept {
  return source == LabelSource::raw ? row.raw_label : row.corrected_label;
}

// Nearest-rank quantile of sorted values (q in (0, 1]).
double quantile(const std::vector<double>& sorted, double q) {
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

void add_episodes(const std::vector<ipc::RecordingRow>& rows, CorrectionEpisodes& out,
                  std::vector<double>& all, std::vector<double>& right,
                  std::vector<double>& wrong) {
  std::size_t i = 0;
  while (i < rows.size()) {
    if (rows[i].corrected_label == rows[i].raw_label) {
      ++i;
      continue;
    }
    const std::size_t begin = i;
    std::size_t right_samples = 0;
    std::size_t wrong_samples = 0;
    std::size_t judged = 0;
    while (i < rows.size() && rows[i].corrected_label != rows[i].raw_label) {
      const std::uint8_t truth = rows[i].ground_truth;
      if (known_task(truth)) {
        ++judged;
        if (rows[i].raw_label == truth) {
          ++wrong_samples;
        } else if (rows[i].corrected_label == truth) {
          ++right_samples;
        }
      }
      ++i;
    }
    // Duration: first sample of the episode to the first sample after it (or the last one).
    const double end_s = i < rows.size() ? rows[i].time_s : rows[i - 1].time_s;
    const double duration_s = end_s - rows[begin].time_s;
    ++out.count;
    all.push_back(duration_s);
    if (2 * right_samples > judged) {
      ++out.right;
      right.push_back(duration_s);
    } else if (2 * wrong_samples > judged) {
      ++out.wrong;
      wrong.push_back(duration_s);
    } else {
      ++out.neither;
    }
  }
}

void add_confusion(const std::vector<ipc::RecordingRow>& rows, LabelSource source,
                   const EvaluationOptions& options, ConfusionMatrix& confusion) {
  const std::vector<bool> excluded = exclusion_mask(rows, options.exclusion_s);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::uint8_t truth = rows[i].ground_truth;
    if (excluded[i] || !known_task(truth)) continue;
    const std::uint8_t l = judged_label(rows[i], source);
    ++confusion[truth][known_task(l) ? l : kTasks];
  }
}

using DelayKey = std::pair<std::uint8_t, std::uint8_t>;
struct DelaySamples {
  std::size_t transitions = 0;
  std::size_t missed = 0;
  std::vector<double> delays_s;
};

void add_delays(const std::vector<ipc::RecordingRow>& rows, LabelSource source,
                std::map<DelayKey, DelaySamples>& delays) {
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const std::uint8_t from = rows[i - 1].ground_truth;
    const std::uint8_t to = rows[i].ground_truth;
    if (from == to || !known_task(from) || !known_task(to)) continue;
    DelaySamples& d = delays[{from, to}];
    ++d.transitions;
    bool found = false;
    for (std::size_t k = i; k < rows.size() && rows[k].ground_truth == to; ++k) {
      if (judged_label(rows[k], source) == to) {
        d.delays_s.push_back(rows[k].time_s - rows[i].time_s);
        found = true;
        break;
      }
    }
    if (!found) ++d.missed;
  }
}

}  // namespace

DurationSummary summarise_durations(std::vector<double> durations_s) {
  DurationSummary s;
  s.count = durations_s.size();
  if (durations_s.empty()) return s;
  std::sort(durations_s.begin(), durations_s.end());
  s.median_s = quantile(durations_s, 0.5);
  s.p90_s = quantile(durations_s, 0.9);
  s.mean_s = std::accumulate(durations_s.begin(), durations_s.end(), 0.0) /
             static_cast<double>(durations_s.size());
  s.max_s = durations_s.back();
  return s;
}

RecognitionMetrics recognition_metrics(const std::vector<Trial>& trials, LabelSource label,
                                       const EvaluationOptions& options) {
  RecognitionMetrics m;
  std::vector<double> all;
  std::vector<double> right;
  std::vector<double> wrong;
  std::map<DelayKey, DelaySamples> delays;
  for (const Trial& t : trials) {
    add_episodes(t.rows, m.episodes, all, right, wrong);
    add_confusion(t.rows, label, options, m.confusion);
    add_delays(t.rows, label, delays);
  }
  m.episodes.durations = summarise_durations(std::move(all));
  m.episodes.right_durations = summarise_durations(std::move(right));
  m.episodes.wrong_durations = summarise_durations(std::move(wrong));
  for (auto& [key, d] : delays) {
    TransitionDelay td;
    td.from = key.first;
    td.to = key.second;
    td.transitions = d.transitions;
    td.missed = d.missed;
    td.delay = summarise_durations(std::move(d.delays_s));
    m.delays.push_back(td);
  }
  return m;
}

}  // namespace teleassist::hil_mocks
