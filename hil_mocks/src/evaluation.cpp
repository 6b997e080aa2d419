// Evaluation metrics of recorded trials (DESIGN §3.6, docs/evaluation.md).

#include "teleassist/hil_mocks/evaluation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <system_error>

#include "teleassist/rt_core/safety_supervisor.hpp"

namespace teleassist::hil_mocks {

namespace {

namespace fs = std::filesystem;

// Sample times are k·1 ms printed with 17 digits: compare window edges with a tolerance far
// below one period so that "exactly 0.5 s before" is inside the window however it rounded.
constexpr double kTimeTolerance_s = 1e-9;

constexpr std::uint8_t kIdle = static_cast<std::uint8_t>(ipc::TaskId::idle);
constexpr std::uint8_t kTransportation = static_cast<std::uint8_t>(ipc::TaskId::transportation);
constexpr std::uint8_t kPositioning = static_cast<std::uint8_t>(ipc::TaskId::positioning);
constexpr std::uint8_t kCarrying = static_cast<std::uint8_t>(ipc::TaskId::carrying);

constexpr std::size_t index(Rate r) noexcept {
  return static_cast<std::size_t>(r);
}

std::uint8_t label_of(const ipc::RecordingRow& row, LabelSource source) noexcept {
  return source == LabelSource::raw ? row.raw_label : row.corrected_label;
}

// A task sample: its ground truth is a task the evaluation judges.
bool judged(std::uint8_t ground_truth, const EvaluationOptions& options) noexcept {
  if (ground_truth == kIdle) return options.include_idle;
  return ground_truth == kTransportation || ground_truth == kPositioning ||
         ground_truth == kCarrying;
}

bool is_task(std::uint8_t ground_truth) noexcept {
  return ground_truth == kTransportation || ground_truth == kPositioning ||
         ground_truth == kCarrying;
}

double norm(const ipc::RecordedVec3& v) noexcept {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

struct Ratio {
  std::size_t hits = 0;
  std::size_t total = 0;
  void add(bool hit) noexcept {
    ++total;
    if (hit) ++hits;
  }
  [[nodiscard]] std::optional<double> pct() const noexcept {
    if (total == 0) return std::nullopt;
    return 100.0 * static_cast<double>(hits) / static_cast<double>(total);  // AGR: CR = 100·CC/L
  }
};

// The majority label of rows [begin, end), kNoLabel when the top count is shared [OIR §3].
std::uint8_t majority(const std::vector<ipc::RecordingRow>& rows, std::size_t begin,
                      std::size_t end, LabelSource source) {
  std::array<std::size_t, kTasks + 1> counts{};  // last slot: no label / out of range
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint8_t l = label_of(rows[i], source);
    ++counts[l < kTasks ? l : kTasks];
  }
  std::size_t best = 0;
  for (std::size_t k = 1; k < counts.size(); ++k) {
    if (counts[k] > counts[best]) best = k;
  }
  const auto ties = std::count(counts.begin(), counts.end(), counts[best]);
  if (ties > 1 || best == kTasks) return ipc::kNoLabel;
  return static_cast<std::uint8_t>(best);
}

void check_rows(const Trial& trial) {
  if (trial.rows.empty()) {
    throw std::invalid_argument(
        fmt::format("{}: expected at least one recorded sample, got none", trial.name));
  }
  for (std::size_t i = 1; i < trial.rows.size(); ++i) {
    if (!(trial.rows[i].time_s > trial.rows[i - 1].time_s)) {
      throw std::invalid_argument(
          fmt::format("{}: sample {}: expected time_s to increase, got {} after {}", trial.name,
                      i + 1, trial.rows[i].time_s, trial.rows[i - 1].time_s));
    }
  }
}

PerformanceStatistics performance_statistics(const std::vector<const TaskPerformance*>& p) {
  std::vector<double> tct;
  std::vector<double> mfh;
  std::vector<double> mfe;
  for (const TaskPerformance* t : p) {
    if (t->tct_s) tct.push_back(*t->tct_s);
    if (t->mfh_n) mfh.push_back(*t->mfh_n);
    if (t->mfe_n) mfe.push_back(*t->mfe_n);
  }
  return {statistic(tct), statistic(mfh), statistic(mfe)};
}

std::optional<bool> greater(const std::optional<GroupResult>& a,
                            const std::optional<GroupResult>& b, Rate r) {
  if (!a || !b) return std::nullopt;
  const auto& x = a->rates[index(r)].mean;
  const auto& y = b->rates[index(r)].mean;
  if (!x || !y) return std::nullopt;
  return *x > *y;
}

std::optional<bool> at_least(const std::optional<GroupResult>& g, Rate r, double bound) {
  if (!g || !g->rates[index(r)].mean) return std::nullopt;
  return *g->rates[index(r)].mean >= bound;
}

std::optional<bool> below(const Statistic& a, const Statistic& b) {
  if (!a.mean || !b.mean) return std::nullopt;
  return *a.mean < *b.mean;
}

}  // namespace

std::string_view to_string(LabelSource source) noexcept {
  return source == LabelSource::raw ? "raw" : "corrected";
}

std::string_view rate_key(Rate rate) noexcept {
  switch (rate) {
    case Rate::transportation:
      return "transportation";
    case Rate::positioning:
      return "positioning";
    case Rate::carrying:
      return "carrying";
    case Rate::idle:
      return "idle";
    case Rate::all:
      return "all";
    case Rate::carrying_during_constrained:
      return "carrying_during_constrained";
  }
  return "unknown";
}

std::optional<double> IntentionCounts::rate_pct() const noexcept {
  if (segments == 0) return std::nullopt;
  return 100.0 * static_cast<double>(correct) / static_cast<double>(segments);
}

IntentionCounts& IntentionCounts::operator+=(const IntentionCounts& o) noexcept {
  segments += o.segments;
  correct += o.correct;
  skipped += o.skipped;
  return *this;
}

Statistic statistic(const std::vector<double>& values) {
  Statistic s;
  s.count = values.size();
  if (values.empty()) return s;
  double sum = 0.0;
  for (const double v : values) sum += v;
  const double mean = sum / static_cast<double>(values.size());
  s.mean = mean;
  if (values.size() >= 2) {
    double sq = 0.0;
    for (const double v : values) sq += (v - mean) * (v - mean);
    s.std = std::sqrt(sq / static_cast<double>(values.size() - 1));  // sample std, as AGR's σ
  }
  return s;
}

std::size_t EvaluationResult::trials() const noexcept {
  std::size_t n = 0;
  for (const auto* g : {&classical, &correction, &assisted, &unassisted}) {
    if (*g) n = std::max(n, (*g)->trials.size());
  }
  return n;
}

TrialMetrics evaluate_trial(const Trial& trial, LabelSource label,
                            const EvaluationOptions& options) {
  check_rows(trial);
  const auto& rows = trial.rows;
  TrialMetrics m;
  m.name = trial.name;
  m.samples = rows.size();

  // Classification rates over the samples outside the exclusion windows [AGR §3.2].
  const std::vector<bool> excluded = exclusion_mask(rows, options.exclusion_s);
  std::array<Ratio, kTasks> per_task{};  // index TaskId
  Ratio all;
  Ratio carrying_during_constrained;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (excluded[i]) {
      ++m.excluded_samples;
      continue;
    }
    const std::uint8_t gt = rows[i].ground_truth;
    if (!judged(gt, options)) continue;
    const std::uint8_t l = label_of(rows[i], label);
    per_task[gt].add(l == gt);
    all.add(l == gt);
    if (gt == kTransportation || gt == kPositioning) {
      // The safety-critical rate: no carrying assistance in a constrained task [AGR Table 1].
      carrying_during_constrained.add(l != kCarrying);
    }
  }
  m.rate_pct[index(Rate::transportation)] = per_task[kTransportation].pct();
  m.rate_pct[index(Rate::positioning)] = per_task[kPositioning].pct();
  m.rate_pct[index(Rate::carrying)] = per_task[kCarrying].pct();
  if (options.include_idle) m.rate_pct[index(Rate::idle)] = per_task[kIdle].pct();
  m.rate_pct[index(Rate::all)] = all.pct();
  m.rate_pct[index(Rate::carrying_during_constrained)] = carrying_during_constrained.pct();

  // Task performance [THMS §VI]: the trial's sample period turns sample counts into time.
  const double dt_s = rows.size() > 1 ? (rows.back().time_s - rows.front().time_s) /
                                            static_cast<double>(rows.size() - 1)
                                      : 0.0;
  std::array<std::size_t, kTasks> count{};
  std::array<double, kTasks> sum_fh{};
  std::array<double, kTasks> sum_fe{};
  std::optional<std::size_t> first_task;
  std::size_t last_task = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::uint8_t gt = rows[i].ground_truth;
    if (!is_task(gt)) continue;
    if (!first_task) first_task = i;
    last_task = i;
    ++count[gt];
    sum_fh[gt] += norm(rows[i].human_force_n);
    sum_fe[gt] += norm(rows[i].environment_force_n);
  }
  std::size_t total = 0;
  double total_fh = 0.0;
  double total_fe = 0.0;
  for (std::size_t t = 0; t < kTasks; ++t) {
    if (count[t] == 0) continue;
    const auto n = static_cast<double>(count[t]);
    m.per_task[t] = {n * dt_s, sum_fh[t] / n, sum_fe[t] / n};
    total += count[t];
    total_fh += sum_fh[t];
    total_fe += sum_fe[t];
  }
  if (first_task) {
    const auto n = static_cast<double>(total);
    // From the first to the last task sample, the idle regrasp in between included.
    m.performance = {rows[last_task].time_s - rows[*first_task].time_s + dt_s, total_fh / n,
                     total_fe / n};
  }

  // Per-intention recognition [OIR §3]: one verdict per ground-truth segment.
  for (std::size_t begin = 0; begin < rows.size();) {
    std::size_t end = begin + 1;
    while (end < rows.size() && rows[end].ground_truth == rows[begin].ground_truth) ++end;
    const std::uint8_t gt = rows[begin].ground_truth;
    if (judged(gt, options)) {
      const double from_s = rows[begin].time_s + options.intention_settle_s - kTimeTolerance_s;
      std::size_t judged_begin = begin;
      while (judged_begin < end && rows[judged_begin].time_s < from_s) ++judged_begin;
      IntentionCounts c;
      if (judged_begin == end) {
        c.skipped = 1;
      } else {
        const std::uint8_t recognised = majority(rows, judged_begin, end, label);
        c.segments = 1;
        c.correct = recognised == gt ? 1 : 0;
        m.segments.push_back({gt, rows[begin].time_s, rows[end - 1].time_s, recognised});
      }
      m.intentions[gt] += c;
      m.intentions_overall += c;
    }
    begin = end;
  }
  return m;
}

// exclusion_mask: evaluation.hpp.
std::vector<bool> exclusion_mask(const std::vector<ipc::RecordingRow>& rows, double window_s) {
  std::vector<bool> excluded(rows.size(), false);
  if (window_s <= 0.0) return excluded;
  const auto time_less = [](const ipc::RecordingRow& r, double t) { return r.time_s < t; };
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i].ground_truth == rows[i - 1].ground_truth) continue;
    const double t_c = rows[i].time_s;
    const auto first =
        std::lower_bound(rows.begin(), rows.end(), t_c - window_s - kTimeTolerance_s, time_less);
    const auto last =
        std::lower_bound(rows.begin(), rows.end(), t_c + window_s - kTimeTolerance_s, time_less);
    for (auto it = first; it != last; ++it) {
      excluded[static_cast<std::size_t>(it - rows.begin())] = true;
    }
  }
  return excluded;
}

std::optional<GroupResult> evaluate_group(const std::vector<Trial>& trials, LabelSource label,
                                          const EvaluationOptions& options) {
  if (trials.empty()) return std::nullopt;
  GroupResult g;
  g.label = label;
  g.trials.reserve(trials.size());
  for (const Trial& t : trials) g.trials.push_back(evaluate_trial(t, label, options));

  for (std::size_t r = 0; r < kRateCount; ++r) {
    std::vector<double> v;
    for (const TrialMetrics& m : g.trials) {
      if (m.rate_pct[r]) v.push_back(*m.rate_pct[r]);
    }
    g.rates[r] = statistic(v);
  }
  std::vector<const TaskPerformance*> whole;
  for (const TrialMetrics& m : g.trials) whole.push_back(&m.performance);
  g.performance = performance_statistics(whole);
  for (std::size_t t = 0; t < kTasks; ++t) {
    std::vector<const TaskPerformance*> p;
    for (const TrialMetrics& m : g.trials) p.push_back(&m.per_task[t]);
    g.per_task[t] = performance_statistics(p);
  }
  std::vector<double> intention_rates;
  for (const TrialMetrics& m : g.trials) {
    for (std::size_t t = 0; t < kTasks; ++t) g.intentions[t] += m.intentions[t];
    g.intentions_overall += m.intentions_overall;
    if (auto r = m.intentions_overall.rate_pct()) intention_rates.push_back(*r);
  }
  g.intention_rate_pct = statistic(intention_rates);
  return g;
}

EvaluationResult evaluate(const EvaluationInput& input, const EvaluationOptions& options) {
  EvaluationResult r;
  r.options = options;
  r.classical = evaluate_group(input.classical, LabelSource::raw, options);
  r.correction = evaluate_group(input.correction, LabelSource::corrected, options);
  r.assisted = evaluate_group(input.assisted, LabelSource::corrected, options);
  r.unassisted = evaluate_group(input.unassisted, LabelSource::raw, options);
  if (r.classical)
    r.classical->recognition = recognition_metrics(input.classical, LabelSource::raw, options);
  if (r.correction) {
    r.correction->recognition =
        recognition_metrics(input.correction, LabelSource::corrected, options);
  }

  const auto& paper = PaperReference::kAgrCorrection;
  r.goals.correction_beats_classical_all = greater(r.correction, r.classical, Rate::all);
  r.goals.correction_beats_classical_carrying_during_constrained =
      greater(r.correction, r.classical, Rate::carrying_during_constrained);
  r.goals.correction_all_at_least_paper = at_least(r.correction, Rate::all, paper[3].mean_pct);
  r.goals.correction_carrying_during_constrained_at_least_paper =
      at_least(r.correction, Rate::carrying_during_constrained, paper[4].mean_pct);
  if (r.assisted && r.unassisted) {
    r.goals.assisted_mfh_below_unassisted =
        below(r.assisted->performance.mfh_n, r.unassisted->performance.mfh_n);
    r.goals.assisted_mfe_below_unassisted =
        below(r.assisted->performance.mfe_n, r.unassisted->performance.mfe_n);
  }
  return r;
}

std::vector<Trial> read_trials(const fs::path& dir, std::string_view option) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    throw std::invalid_argument(
        fmt::format("{}: expected a directory of recordings, got '{}', which does not exist",
                    option, dir.string()));
  }
  if (!fs::is_directory(dir, ec)) {
    throw std::invalid_argument(
        fmt::format("{}: expected a directory of recordings, got '{}', which is not a directory",
                    option, dir.string()));
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".csv") {
      files.push_back(entry.path());
    }
  }
  if (files.empty()) {
    throw std::invalid_argument(fmt::format(
        "{}: expected at least one *.csv recording in '{}', got none", option, dir.string()));
  }
  std::sort(files.begin(), files.end());
  std::vector<Trial> trials;
  trials.reserve(files.size());
  for (const fs::path& f : files) {
    Trial t{f.string(), ipc::read_recording(f)};
    check_rows(t);
    trials.push_back(std::move(t));
  }
  return trials;
}

// ---- Safety per trial (docs/evaluation.md) ----

TrialSafety trial_safety(const std::vector<ipc::RecordingRow>& rows, bool finished,
                         std::string operator_header) {
  TrialSafety t;
  t.operator_header = std::move(operator_header);
  t.finished = finished;
  auto norm = [](const ipc::RecordedVec3& v) { return std::hypot(v[0], v[1], v[2]); };
  bool stopped = false;
  for (const auto& r : rows) {
    t.max_environment_force_n = std::max(t.max_environment_force_n, norm(r.environment_force_n));
    t.max_slave_speed_m_per_s = std::max(t.max_slave_speed_m_per_s, norm(r.slave_velocity_m_per_s));
    t.max_commanded_speed_m_per_s =
        std::max({t.max_commanded_speed_m_per_s, norm(r.master_command_velocity_m_per_s),
                  norm(r.slave_command_velocity_m_per_s)});
    t.min_scaled_network_energy_j =
        std::min(t.min_scaled_network_energy_j, r.scaled_network_energy_j);
    t.min_network_energy_j = std::min(t.min_network_energy_j, r.network_energy_j);
    t.min_master_port_energy_j = std::min(t.min_master_port_energy_j, r.master_port_energy_j);
    if (r.safe_stop && !stopped) {
      if (t.safe_stops == 0) t.causes = rt_core::describe_causes(r.safety_causes);
      ++t.safe_stops;
    }
    stopped = r.safe_stop;
  }
  return t;
}

std::size_t GroupSafety::finished() const noexcept {
  return static_cast<std::size_t>(
      std::count_if(trials.begin(), trials.end(), [](const TrialSafety& t) { return t.finished; }));
}

std::size_t GroupSafety::trials_with_safe_stop() const noexcept {
  return static_cast<std::size_t>(std::count_if(
      trials.begin(), trials.end(), [](const TrialSafety& t) { return t.safe_stops > 0; }));
}

}  // namespace teleassist::hil_mocks
