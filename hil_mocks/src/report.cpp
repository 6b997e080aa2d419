// The evaluation report: report.json, report.md, the plot data and the plots (docs/evaluation.md).

#include "teleassist/hil_mocks/report.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>
#include <utility>
#include <variant>

extern char** environ;  // NOLINT(readability-redundant-declaration): posix_spawn's environment

namespace teleassist::hil_mocks {

namespace {

namespace fs = std::filesystem;

// ---- A small JSON document model: enough for report.json, printed with indentation. ----
struct Json;
using JsonArray = std::vector<Json>;
using JsonObject = std::vector<std::pair<std::string, Json>>;
struct Json {
  std::variant<std::nullptr_t, bool, double, std::size_t, std::string, JsonArray, JsonObject> v;
};

Json jnum(const std::optional<double>& x) {
  if (!x || !std::isfinite(*x)) return {nullptr};
  return {*x};
}
Json jbool(const std::optional<bool>& b) {
  if (!b) return {nullptr};
  return {*b};
}

std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += fmt::format("\\u{:04x}", static_cast<unsigned>(static_cast<unsigned char>(c)));
        } else {
          out += c;
        }
    }
  }
  return out;
}

void dump(const Json& j, std::string& out, int indent) {
  const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
  const std::string close(static_cast<std::size_t>(indent), ' ');
  if (std::holds_alternative<std::nullptr_t>(j.v)) {
    out += "null";
  } else if (const bool* b = std::get_if<bool>(&j.v)) {
    out += *b ? "true" : "false";
  } else if (const double* d = std::get_if<double>(&j.v)) {
    out += fmt::format("{:.10g}", *d);
  } else if (const std::size_t* n = std::get_if<std::size_t>(&j.v)) {
    out += fmt::format("{}", *n);
  } else if (const std::string* s = std::get_if<std::string>(&j.v)) {
    out += '"' + escape(*s) + '"';
  } else if (const JsonArray* a = std::get_if<JsonArray>(&j.v)) {
    if (a->empty()) {
      out += "[]";
      return;
    }
    out += "[\n";
    for (std::size_t i = 0; i < a->size(); ++i) {
      out += pad;
      dump((*a)[i], out, indent + 2);
      out += i + 1 < a->size() ? ",\n" : "\n";
    }
    out += close + "]";
  } else if (const JsonObject* o = std::get_if<JsonObject>(&j.v)) {
    if (o->empty()) {
      out += "{}";
      return;
    }
    out += "{\n";
    for (std::size_t i = 0; i < o->size(); ++i) {
      out += pad + '"' + escape((*o)[i].first) + "\": ";
      dump((*o)[i].second, out, indent + 2);
      out += i + 1 < o->size() ? ",\n" : "\n";
    }
    out += close + "}";
  }
}

// ---- report.json ----
constexpr std::array<Rate, 5> kTableRates = {Rate::transportation, Rate::positioning,
                                             Rate::carrying, Rate::all,
                                             Rate::carrying_during_constrained};
constexpr std::array<ipc::TaskId, 3> kTaskIds = {ipc::TaskId::transportation,
                                                 ipc::TaskId::positioning, ipc::TaskId::carrying};

std::size_t id(ipc::TaskId t) noexcept {
  return static_cast<std::size_t>(t);
}

std::string task_key(std::size_t task) {
  return std::string(ipc::task_name(static_cast<std::uint8_t>(task)));
}

Json jstat(const Statistic& s) {
  return {JsonObject{{"mean", jnum(s.mean)}, {"std", jnum(s.std)}, {"count", {s.count}}}};
}

Json jperformance(const PerformanceStatistics& p) {
  return {
      JsonObject{{"tct_s", jstat(p.tct_s)}, {"mfh_n", jstat(p.mfh_n)}, {"mfe_n", jstat(p.mfe_n)}}};
}

Json jintention(const IntentionCounts& c) {
  return {JsonObject{{"rate_pct", jnum(c.rate_pct())},
                     {"correct", {c.correct}},
                     {"segments", {c.segments}},
                     {"skipped", {c.skipped}}}};
}

std::vector<std::size_t> reported_tasks(const EvaluationOptions& options) {
  std::vector<std::size_t> t;
  if (options.include_idle) t.push_back(id(ipc::TaskId::idle));
  for (const auto task : kTaskIds) t.push_back(id(task));
  return t;
}

std::vector<Rate> reported_rates(const EvaluationOptions& options) {
  std::vector<Rate> r = {Rate::transportation, Rate::positioning, Rate::carrying};
  if (options.include_idle) r.push_back(Rate::idle);
  r.push_back(Rate::all);
  r.push_back(Rate::carrying_during_constrained);
  return r;
}

Json jtrial(const TrialMetrics& m, const EvaluationOptions& options) {
  JsonObject o{
      {"name", {m.name}}, {"samples", {m.samples}}, {"excluded_samples", {m.excluded_samples}}};
  for (const Rate r : reported_rates(options)) {
    o.emplace_back(std::string(rate_key(r)), jnum(m.rate_pct[static_cast<std::size_t>(r)]));
  }
  o.emplace_back("tct_s", jnum(m.performance.tct_s));
  o.emplace_back("mfh_n", jnum(m.performance.mfh_n));
  o.emplace_back("mfe_n", jnum(m.performance.mfe_n));
  o.emplace_back("intention_pct", jnum(m.intentions_overall.rate_pct()));
  return {std::move(o)};
}

Json jgroup(const std::optional<GroupResult>& g, const EvaluationOptions& options) {
  if (!g) return {nullptr};
  JsonObject o{{"trials", {g->trials.size()}}, {"label", {std::string(to_string(g->label))}}};
  for (const Rate r : reported_rates(options)) {
    o.emplace_back(std::string(rate_key(r)), jstat(g->rates[static_cast<std::size_t>(r)]));
  }
  o.emplace_back("tct_s", jstat(g->performance.tct_s));
  o.emplace_back("mfh_n", jstat(g->performance.mfh_n));
  o.emplace_back("mfe_n", jstat(g->performance.mfe_n));
  JsonObject per_task;
  for (const auto task : kTaskIds)
    per_task.emplace_back(task_key(id(task)), jperformance(g->per_task[id(task)]));
  o.emplace_back("per_task", Json{std::move(per_task)});
  JsonObject intention;
  Json overall = jintention(g->intentions_overall);
  std::get<JsonObject>(overall.v).emplace_back("per_trial", jstat(g->intention_rate_pct));
  intention.emplace_back("overall", std::move(overall));
  for (const std::size_t t : reported_tasks(options))
    intention.emplace_back(task_key(t), jintention(g->intentions[t]));
  o.emplace_back("intention", Json{std::move(intention)});
  JsonArray trials;
  for (const TrialMetrics& m : g->trials) trials.push_back(jtrial(m, options));
  o.emplace_back("per_trial", Json{std::move(trials)});
  return {std::move(o)};
}

// ---- Recognition metrics (recognition_metrics.hpp): their own block of report.json ----
Json jdurations(const DurationSummary& d) {
  return {JsonObject{{"count", {d.count}},
                     {"median_s", jnum(d.median_s)},
                     {"p90_s", jnum(d.p90_s)},
                     {"mean_s", jnum(d.mean_s)},
                     {"max_s", jnum(d.max_s)}}};
}

std::string confusion_column_key(std::size_t column) {
  return column < kTasks ? task_key(column) : std::string("none");
}

Json jrecognition(const RecognitionMetrics& m) {
  const CorrectionEpisodes& e = m.episodes;
  JsonObject episodes{{"count", {e.count}},
                      {"right", {e.right}},
                      {"wrong", {e.wrong}},
                      {"neither", {e.neither}},
                      {"durations", jdurations(e.durations)},
                      {"right_durations", jdurations(e.right_durations)},
                      {"wrong_durations", jdurations(e.wrong_durations)}};
  JsonObject confusion;
  for (std::size_t truth = 0; truth < kTasks; ++truth) {
    JsonObject row;
    for (std::size_t c = 0; c < kConfusionColumns; ++c)
      row.emplace_back(confusion_column_key(c), Json{m.confusion[truth][c]});
    confusion.emplace_back(task_key(truth), Json{std::move(row)});
  }
  JsonArray delays;
  for (const TransitionDelay& d : m.delays) {
    delays.push_back({JsonObject{{"from", {task_key(d.from)}},
                                 {"to", {task_key(d.to)}},
                                 {"transitions", {d.transitions}},
                                 {"missed", {d.missed}},
                                 {"delay", jdurations(d.delay)}}});
  }
  return {JsonObject{{"correction_episodes", Json{std::move(episodes)}},
                     {"confusion", Json{std::move(confusion)}},
                     {"label_delay", Json{std::move(delays)}}}};
}

Json jrecognition(const std::optional<GroupResult>& g) {
  if (!g || !g->recognition) return {nullptr};
  return jrecognition(*g->recognition);
}

Json jpaper() {
  const auto table = [](const std::array<PaperRate, 5>& rates) {
    JsonObject o;
    for (std::size_t i = 0; i < kTableRates.size(); ++i) {
      o.emplace_back(std::string(rate_key(kTableRates[i])),
                     Json{JsonObject{{"mean", {rates[i].mean_pct}}, {"std", {rates[i].std_pct}}}});
    }
    return Json{std::move(o)};
  };
  return {JsonObject{{"agr_table1",
                      {JsonObject{{"classical", table(PaperReference::kAgrClassical)},
                                  {"correction", table(PaperReference::kAgrCorrection)}}}},
                     {"thms_overall_pct", {PaperReference::kThmsOverallPct}},
                     {"oir_intention_pct",
                      {JsonObject{{"overall", {PaperReference::kOirOverallPct}},
                                  {"transportation", {PaperReference::kOirTransportationPct}},
                                  {"positioning", {PaperReference::kOirPositioningPct}}}}}}};
}

// ---- report.md ----
std::string pct(const Statistic& s) {
  if (!s.mean) return "—";
  if (!s.std) return fmt::format("{:.2f} (n={})", *s.mean, s.count);
  return fmt::format("{:.2f} ± {:.2f} (n={})", *s.mean, *s.std, s.count);
}

std::string value(const Statistic& s, int digits) {
  if (!s.mean) return "—";
  if (!s.std) return fmt::format("{:.{}f} (n={})", *s.mean, digits, s.count);
  return fmt::format("{:.{}f} ± {:.{}f} (n={})", *s.mean, digits, *s.std, digits, s.count);
}

std::string intention_cell(const std::optional<GroupResult>& g, std::optional<std::size_t> task) {
  if (!g) return "—";
  const IntentionCounts& c = task ? g->intentions[*task] : g->intentions_overall;
  const auto r = c.rate_pct();
  if (!r) return "—";
  return fmt::format("{:.2f} ({}/{})", *r, c.correct, c.segments);
}

const char* rate_title(Rate r) {
  switch (r) {
    case Rate::transportation:
      return "Transportation (CT)";
    case Rate::positioning:
      return "Positioning (CP)";
    case Rate::carrying:
      return "Carrying (CA)";
    case Rate::idle:
      return "Idle (grasp)";
    case Rate::all:
      return "All";
    case Rate::carrying_during_constrained:
      return "T4 not chosen during T2 or T3";
  }
  return "";
}

std::string paper_cell(Rate r, const std::array<PaperRate, 5>& table) {
  for (std::size_t i = 0; i < kTableRates.size(); ++i) {
    if (kTableRates[i] == r)
      return fmt::format("{:.2f} ± {:.2f}", table[i].mean_pct, table[i].std_pct);
  }
  return "—";
}

std::string mean_of(const std::optional<GroupResult>& g, Rate r) {
  if (!g || !g->rates[static_cast<std::size_t>(r)].mean) return "—";
  return fmt::format("{:.2f} %", *g->rates[static_cast<std::size_t>(r)].mean);
}

std::string goal_line(const std::optional<bool>& met, const std::string& text,
                      const std::string& numbers, const std::string& missing) {
  if (!met) return fmt::format("- n/a {} — {}\n", text, missing);
  return fmt::format("- {} {} — {}\n", *met ? "✔" : "✘", text, numbers);
}

std::string group_count(const std::optional<GroupResult>& g) {
  return g ? fmt::format("{}", g->trials.size()) : std::string("none");
}

// ---- Safety per trial (own block: docs/evaluation.md "Safety per trial") ----
Json jsafety(const std::vector<GroupSafety>& groups) {
  if (groups.empty()) return {nullptr};
  JsonObject o;
  for (const GroupSafety& g : groups) {
    JsonArray trials;
    for (const TrialSafety& t : g.trials) {
      trials.push_back({JsonObject{{"operator", {t.operator_header}},
                                   {"finished", {t.finished}},
                                   {"max_environment_force_n", {t.max_environment_force_n}},
                                   {"max_slave_speed_m_per_s", {t.max_slave_speed_m_per_s}},
                                   {"max_commanded_speed_m_per_s", {t.max_commanded_speed_m_per_s}},
                                   {"min_scaled_network_energy_j", {t.min_scaled_network_energy_j}},
                                   {"min_network_energy_j", {t.min_network_energy_j}},
                                   {"min_master_port_energy_j", {t.min_master_port_energy_j}},
                                   {"safe_stops", {static_cast<std::size_t>(t.safe_stops)}},
                                   {"causes", {t.causes}}}});
    }
    o.emplace_back(g.group, Json{JsonObject{{"trials", {g.trials.size()}},
                                            {"finished", {g.finished()}},
                                            {"trials_with_safe_stop", {g.trials_with_safe_stop()}},
                                            {"per_trial", {std::move(trials)}}}});
  }
  return {std::move(o)};
}

std::string safety_markdown(const std::vector<GroupSafety>& groups) {
  if (groups.empty()) return {};
  std::string md =
      "\n## Safety per trial\n\nThe largest contact force, measured slave speed and commanded "
      "speed of each trial, the passivity observer's minimum energy (min E_obs: the scale-aware "
      "network energy, which maps the slave port back through the assistance's force and "
      "velocity scales; ≥ 0 is passive, docs/control.md \"Passivity observer\") "
      "and the safe stops it reached (the supervisor's limits are the last line of defence: "
      "normal operation never reaches them).\n\n| Group | trial | finished | max \\|f_e\\| [N] | "
      "max \\|v_s\\| [m/s] | max \\|v_cmd\\| [m/s] | min E_obs scaled [J] | safe stops | causes | "
      "operator |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const GroupSafety& g : groups) {
    for (std::size_t i = 0; i < g.trials.size(); ++i) {
      const TrialSafety& t = g.trials[i];
      md += fmt::format("| {} | {} | {} | {:.1f} | {:.3f} | {:.3f} | {:.3f} | {} | {} | {} |\n",
                        g.group, i, t.finished ? "yes" : "no", t.max_environment_force_n,
                        t.max_slave_speed_m_per_s, t.max_commanded_speed_m_per_s,
                        t.min_scaled_network_energy_j, t.safe_stops,
                        t.causes.empty() ? "—" : t.causes, t.operator_header);
    }
  }
  return md;
}

std::string seconds(const std::optional<double>& v) {
  return v ? fmt::format("{:.2f}", *v) : std::string("—");
}

// report.md's recognition section: correction episodes, confusion matrices, label delays.
std::string recognition_markdown(const EvaluationResult& r) {
  std::string md;
  const std::array<std::pair<const char*, const std::optional<GroupResult>*>, 2> groups = {
      {{"classical", &r.classical}, {"correction", &r.correction}}};
  md += "## Correction episodes (runs of corrected ≠ raw label)\n\n";
  md +=
      "| group | episodes | right (T(1) wrong, T(2) = truth) | wrong (T(1) was right) | "
      "neither | duration median / p90 / max [s] |\n|---|---|---|---|---|---|\n";
  for (const auto& [name, g] : groups) {
    if (!*g || !(*g)->recognition) continue;
    const CorrectionEpisodes& e = (*g)->recognition->episodes;
    md += fmt::format("| {} | {} | {} | {} | {} | {} / {} / {} |\n", name, e.count, e.right,
                      e.wrong, e.neither, seconds(e.durations.median_s), seconds(e.durations.p90_s),
                      seconds(e.durations.max_s));
  }
  for (const auto& [name, g] : groups) {
    if (!*g || !(*g)->recognition) continue;
    const RecognitionMetrics& m = *(*g)->recognition;
    md += fmt::format(
        "\n## Confusion matrix, {} (samples outside the exclusion windows; rows ground truth, "
        "columns label)\n\n| truth \\ label |",
        name);
    for (std::size_t c = 0; c < kConfusionColumns; ++c)
      md += fmt::format(" {} |", confusion_column_key(c));
    md += "\n|---|";
    for (std::size_t c = 0; c < kConfusionColumns; ++c) md += "---|";
    md += "\n";
    for (std::size_t truth = 0; truth < kTasks; ++truth) {
      std::size_t total = 0;
      for (const std::size_t n : m.confusion[truth]) total += n;
      if (total == 0) continue;
      md += fmt::format("| {} |", task_key(truth));
      for (const std::size_t n : m.confusion[truth]) {
        md += fmt::format(" {} ({:.1f} %) |", n,
                          100.0 * static_cast<double>(n) / static_cast<double>(total));
      }
      md += "\n";
    }
    md += fmt::format("\n## Label delay, {} (ground-truth change → first correct label)\n\n", name);
    md += "| transition | changes | missed | median [s] | p90 [s] |\n|---|---|---|---|---|\n";
    for (const TransitionDelay& d : m.delays) {
      md += fmt::format("| {} → {} | {} | {} | {} | {} |\n", task_key(d.from), task_key(d.to),
                        d.transitions, d.missed, seconds(d.delay.median_s), seconds(d.delay.p90_s));
    }
  }
  return md + "\n";
}

}  // namespace

std::string report_json(const EvaluationResult& r) {
  const EvaluationOptions& o = r.options;
  const Json doc{JsonObject{
      {"format", {std::string("teleassist-report/1")}},
      {"trials", {r.trials()}},
      {"options",
       {JsonObject{{"exclusion_s", {o.exclusion_s}},
                   {"intention_settle_s", {o.intention_settle_s}},
                   {"include_idle", {o.include_idle}}}}},
      {"classical", jgroup(r.classical, o)},
      {"correction", jgroup(r.correction, o)},
      {"assisted", jgroup(r.assisted, o)},
      {"unassisted", jgroup(r.unassisted, o)},
      {"recognition",
       {JsonObject{{"classical", jrecognition(r.classical)},
                   {"correction", jrecognition(r.correction)}}}},
      {"goals",
       {JsonObject{
           {"correction_beats_classical_all", jbool(r.goals.correction_beats_classical_all)},
           {"correction_beats_classical_carrying_during_constrained",
            jbool(r.goals.correction_beats_classical_carrying_during_constrained)},
           {"correction_all_at_least_87_74", jbool(r.goals.correction_all_at_least_paper)},
           {"correction_carrying_during_constrained_at_least_94_42",
            jbool(r.goals.correction_carrying_during_constrained_at_least_paper)},
           {"assisted_mfh_below_unassisted", jbool(r.goals.assisted_mfh_below_unassisted)},
           {"assisted_mfe_below_unassisted", jbool(r.goals.assisted_mfe_below_unassisted)}}}},
      {"paper", jpaper()},
      {"safety", jsafety(r.safety)}}};
  std::string out;
  dump(doc, out, 0);
  out += '\n';
  return out;
}

std::string report_markdown(const EvaluationResult& r, const std::vector<std::string>& plots) {
  const EvaluationOptions& o = r.options;
  std::string md = "# teleassist evaluation report\n\n";
  md += fmt::format(
      "Trials: classical {}, correction {}, assisted {}, unassisted {}. Classification samples "
      "exclude ±{} s around every ground-truth change; classical trials are judged by "
      "`raw_label` (T(1)), correction trials by `corrected_label`; idle samples are {}. "
      "Definitions: docs/evaluation.md.\n\n",
      group_count(r.classical), group_count(r.correction), group_count(r.assisted),
      group_count(r.unassisted), o.exclusion_s,
      o.include_idle ? "included" : "left out (idle is decided by grasp)");

  md += "## Classification rate CR = 100·CC/L [%] (AGR Table 1)\n\n";
  md += "| Rate | classical (ours) | classical (AGR) | correction (ours) | correction (AGR) |\n";
  md += "|---|---|---|---|---|\n";
  for (const Rate rate : reported_rates(o)) {
    const auto i = static_cast<std::size_t>(rate);
    md += fmt::format("| {} | {} | {} | {} | {} |\n", rate_title(rate),
                      r.classical ? pct(r.classical->rates[i]) : "—",
                      paper_cell(rate, PaperReference::kAgrClassical),
                      r.correction ? pct(r.correction->rates[i]) : "—",
                      paper_cell(rate, PaperReference::kAgrCorrection));
  }
  md += fmt::format(
      "\nμ ± σ over trials (sample standard deviation), n = trials with samples of that kind. "
      "THMS reports an overall action recognition rate of about {:.0f} % (no correction).\n\n",
      PaperReference::kThmsOverallPct);

  md += "## Goals\n\n";
  const std::string no_pair = "needs classical and correction trials";
  const std::string no_correction = "needs correction trials";
  md += goal_line(
      r.goals.correction_beats_classical_all, "correction beats classical on all",
      fmt::format("{} vs {}", mean_of(r.correction, Rate::all), mean_of(r.classical, Rate::all)),
      no_pair);
  md += goal_line(r.goals.correction_beats_classical_carrying_during_constrained,
                  "correction beats classical on T4-not-during-T2/T3",
                  fmt::format("{} vs {}", mean_of(r.correction, Rate::carrying_during_constrained),
                              mean_of(r.classical, Rate::carrying_during_constrained)),
                  no_pair);
  md += goal_line(r.goals.correction_all_at_least_paper, "correction all ≥ 87.74 % (AGR)",
                  mean_of(r.correction, Rate::all), no_correction);
  md += goal_line(r.goals.correction_carrying_during_constrained_at_least_paper,
                  "correction T4-not-during-T2/T3 ≥ 94.42 % (AGR)",
                  mean_of(r.correction, Rate::carrying_during_constrained), no_correction);
  const auto perf = [&](const std::optional<GroupResult>& g, bool human) {
    if (!g) return std::string("—");
    return value(human ? g->performance.mfh_n : g->performance.mfe_n, 2) + " N";
  };
  md +=
      goal_line(r.goals.assisted_mfh_below_unassisted, "assisted MFH below unassisted (THMS §VI-E)",
                fmt::format("{} vs {}", perf(r.assisted, true), perf(r.unassisted, true)),
                "needs assisted and unassisted trials");
  md +=
      goal_line(r.goals.assisted_mfe_below_unassisted, "assisted MFE below unassisted (THMS §VI-E)",
                fmt::format("{} vs {}", perf(r.assisted, false), perf(r.unassisted, false)),
                "needs assisted and unassisted trials");

  md += fmt::format(
      "\n## Per-intention recognition rate [%] (OIR §3)\n\nOne verdict per ground-truth "
      "segment: the majority label of its samples after the first {} s; pooled over trials.\n\n",
      o.intention_settle_s);
  md += "| Intention | classical (ours) | correction (ours) | OIR |\n|---|---|---|---|\n";
  for (const std::size_t t : reported_tasks(o)) {
    std::string paper = "—";
    if (t == id(ipc::TaskId::transportation))
      paper = fmt::format("{:.2f}", PaperReference::kOirTransportationPct);
    if (t == id(ipc::TaskId::positioning))
      paper = fmt::format("{:.2f}", PaperReference::kOirPositioningPct);
    md += fmt::format("| {} | {} | {} | {} |\n", task_key(t), intention_cell(r.classical, t),
                      intention_cell(r.correction, t), paper);
  }
  md += fmt::format("| overall | {} | {} | {:.2f} |\n", intention_cell(r.classical, std::nullopt),
                    intention_cell(r.correction, std::nullopt), PaperReference::kOirOverallPct);

  md += "\n## Task performance (THMS §VI)\n\n";
  md += "| Task | measure | assisted | unassisted |\n|---|---|---|---|\n";
  const auto row = [&](const std::string& task, const char* measure, auto pick, int digits) {
    const auto cell = [&](const std::optional<GroupResult>& g) {
      return g ? value(pick(*g), digits) : std::string("—");
    };
    md +=
        fmt::format("| {} | {} | {} | {} |\n", task, measure, cell(r.assisted), cell(r.unassisted));
  };
  row(
      "whole task", "TCT [s]", [](const GroupResult& g) { return g.performance.tct_s; }, 2);
  row(
      "whole task", "MFH [N]", [](const GroupResult& g) { return g.performance.mfh_n; }, 2);
  row(
      "whole task", "MFE [N]", [](const GroupResult& g) { return g.performance.mfe_n; }, 2);
  for (const auto task : kTaskIds) {
    const std::size_t t = id(task);
    row(
        task_key(t), "TCT [s]", [t](const GroupResult& g) { return g.per_task[t].tct_s; }, 2);
    row(
        task_key(t), "MFH [N]", [t](const GroupResult& g) { return g.per_task[t].mfh_n; }, 2);
    row(
        task_key(t), "MFE [N]", [t](const GroupResult& g) { return g.per_task[t].mfe_n; }, 2);
  }
  md +=
      "\nTHMS §VI-E reports these as figures only (no table): with automatic recognition, MFH "
      "was significantly smaller and MFE smaller for the assisted system; TCT did not differ "
      "significantly.\n";

  md +=
      "\n## Trials\n\n| Group | trial | CT | CP | CA | all | T4 not in T2/T3 | intentions |\n"
      "|---|---|---|---|---|---|---|---|\n";
  const auto cell = [](const std::optional<double>& v) {
    return v ? fmt::format("{:.2f}", *v) : std::string("—");
  };
  for (const auto& [name, g] :
       {std::pair{"classical", &r.classical}, std::pair{"correction", &r.correction},
        std::pair{"assisted", &r.assisted}, std::pair{"unassisted", &r.unassisted}}) {
    if (!*g) continue;
    for (const TrialMetrics& m : (*g)->trials) {
      md += fmt::format(
          "| {} | {} | {} | {} | {} | {} | {} | {} |\n", name, fs::path(m.name).filename().string(),
          cell(m.rate_pct[static_cast<std::size_t>(Rate::transportation)]),
          cell(m.rate_pct[static_cast<std::size_t>(Rate::positioning)]),
          cell(m.rate_pct[static_cast<std::size_t>(Rate::carrying)]),
          cell(m.rate_pct[static_cast<std::size_t>(Rate::all)]),
          cell(m.rate_pct[static_cast<std::size_t>(Rate::carrying_during_constrained)]),
          cell(m.intentions_overall.rate_pct()));
    }
  }
  md += safety_markdown(r.safety);
  md += '\n';
  md += recognition_markdown(r);
  if (!plots.empty()) {
    md += "\n## Plots\n\n";
    for (const std::string& p : plots)
      md += fmt::format("![{}]({})\n\n", fs::path(p).stem().string(), p);
  }
  return md;
}

std::string report_summary(const EvaluationResult& r) {
  std::string s = fmt::format("{:<32} {:>22} {:>22} {:>10} {:>10}\n", "rate [%]", "classical",
                              "correction", "AGR class", "AGR new");
  for (const Rate rate : reported_rates(r.options)) {
    const auto i = static_cast<std::size_t>(rate);
    std::string pc = "—";
    std::string pn = "—";
    for (std::size_t k = 0; k < kTableRates.size(); ++k) {
      if (kTableRates[k] != rate) continue;
      pc = fmt::format("{:.2f}", PaperReference::kAgrClassical[k].mean_pct);
      pn = fmt::format("{:.2f}", PaperReference::kAgrCorrection[k].mean_pct);
    }
    const auto stat = [&](const std::optional<GroupResult>& g) {
      if (!g || !g->rates[i].mean) return std::string("-");
      if (!g->rates[i].std) return fmt::format("{:.2f}", *g->rates[i].mean);
      return fmt::format("{:.2f} ± {:.2f}", *g->rates[i].mean, *g->rates[i].std);
    };
    s += fmt::format("{:<32} {:>22} {:>22} {:>10} {:>10}\n", rate_key(rate), stat(r.classical),
                     stat(r.correction), pc, pn);
  }
  const auto intention = [](const std::optional<GroupResult>& g) {
    const auto v = g ? g->intentions_overall.rate_pct() : std::nullopt;
    return v ? fmt::format("{:.2f}", *v) : std::string("-");
  };
  s += fmt::format("{:<32} {:>22} {:>22} {:>10} {:>10.2f}\n", "intention (OIR)",
                   intention(r.classical), intention(r.correction), "—",
                   PaperReference::kOirOverallPct);
  return s;
}

std::string safety_summary(const EvaluationResult& r) {
  std::string s;
  for (const GroupSafety& g : r.safety) {
    s += fmt::format("{}: {} of {} trials finished / {} safe stops\n", g.group, g.finished(),
                     g.trials.size(), g.trials_with_safe_stop());
  }
  return s;
}

void write_timeline_csv(std::span<const ipc::RecordingRow> rows, std::ostream& out) {
  // T1…T4 as in the papers' plots; nan leaves a gap where the label is unknown.
  const auto t = [](std::uint8_t task) {
    return task < ipc::kTaskCount ? fmt::format("{}", task + 1) : std::string("nan");
  };
  out << "time_s,ground_truth,raw_label,corrected_label,dc,f_i_z_n,a_i_norm_m_per_s2,assistance\n";
  for (const ipc::RecordingRow& r : rows) {
    const auto& a = r.interactive_acceleration_m_per_s2;
    out << fmt::format("{:.6f},{},{},{},{},{:.9g},{:.9g},{}\n", r.time_s, t(r.ground_truth),
                       t(r.raw_label), t(r.corrected_label), r.disagreement ? 1 : 0,
                       r.interactive_force_n[2], std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]),
                       config::to_string(r.assistance));
  }
}

namespace {

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(fmt::format("{}: cannot write the file", path.string()));
}

// Runs argv[0] (looked up on PATH) and returns its exit status, 127 when it cannot be started.
// `quiet` sends its output to /dev/null.
int run_process(const std::vector<std::string>& args, bool quiet) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  // posix_spawn takes char* const[] for C compatibility and does not write through it.
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  }
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return 127;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 127;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status)
                           : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

std::optional<fs::path> installed_script() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return std::nullopt;
  // <prefix>/bin/teleassist → <prefix>/share/teleassist/plot_report.py
  return exe.parent_path().parent_path() / TELEASSIST_PLOT_SCRIPT_INSTALL_RELATIVE;
}

}  // namespace

fs::path find_plot_script() {
  std::vector<std::string> looked;
  // Nothing sets the environment concurrently: the report is written from one thread.
  // NOLINTNEXTLINE(concurrency-mt-unsafe)
  if (const char* env = std::getenv("TELEASSIST_PLOT_SCRIPT"); env != nullptr && *env != '\0') {
    if (fs::is_regular_file(env)) return env;
    throw PlotError(
        fmt::format("TELEASSIST_PLOT_SCRIPT: expected the path of plot_report.py, "
                    "got '{}', which is not a file",
                    env));
  }
  if (const auto p = installed_script()) {
    if (fs::is_regular_file(*p)) return *p;
    looked.push_back(p->string());
  }
  fs::path source = TELEASSIST_PLOT_SCRIPT_SOURCE;
  if (fs::is_regular_file(source)) return source;
  looked.push_back(source.string());
  std::string where;
  for (const std::string& l : looked) where += (where.empty() ? "" : ", ") + l;
  throw PlotError(fmt::format(
      "plot_report.py not found (looked at {}); set TELEASSIST_PLOT_SCRIPT to its path", where));
}

std::optional<std::string> find_python_with_matplotlib() {
  std::vector<std::string> candidates;
  // NOLINTNEXTLINE(concurrency-mt-unsafe): see find_plot_script()
  if (const char* env = std::getenv("TELEASSIST_PYTHON"); env != nullptr && *env != '\0') {
    candidates.emplace_back(env);
  } else {
    candidates = {"python3", "/usr/bin/python3"};
  }
  for (const std::string& py : candidates) {
    if (run_process({py, "-c", "import matplotlib"}, true) == 0) return py;
  }
  return std::nullopt;
}

ReportFiles write_report(const EvaluationResult& result, const fs::path& out_dir,
                         const ReportOptions& options) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    throw std::runtime_error(
        fmt::format("{}: cannot create the report directory: {}", out_dir.string(), ec.message()));
  }
  ReportFiles files;
  files.json = out_dir / "report.json";
  files.markdown = out_dir / "report.md";
  write_file(files.json, report_json(result));

  std::optional<PlotError> plot_error;
  std::vector<std::string> plot_names;
  constexpr std::array<const char*, 5> kPlots = {
      "rates.png", "intentions.png", "task_performance.png", "timeline.png", "confusion.png"};
  if (options.plots) {
    // A previous report's plots must not pass for this one's.
    for (const char* name : kPlots) fs::remove(out_dir / name, ec);
    if (!options.timeline.empty()) {
      files.timeline_csv = out_dir / "timeline.csv";
      std::ostringstream csv;
      write_timeline_csv(options.timeline, csv);
      write_file(*files.timeline_csv, csv.str());
    }
    try {
      const fs::path script =
          options.plot_script.empty() ? find_plot_script() : options.plot_script;
      const auto python = find_python_with_matplotlib();
      if (!python) {
        throw PlotError(
            "the plots need python3 with matplotlib: none of $TELEASSIST_PYTHON, python3 on "
            "PATH, /usr/bin/python3 can import matplotlib (Debian: apt-get install "
            "python3-matplotlib)");
      }
      std::vector<std::string> args = {*python, script.string(), "--report", files.json.string(),
                                       "--out", out_dir.string()};
      if (files.timeline_csv) {
        args.insert(args.end(), {"--timeline", files.timeline_csv->string(), "--timeline-name",
                                 options.timeline_name});
      }
      const int rc = run_process(args, false);
      if (rc != 0) {
        throw PlotError(
            fmt::format("{} {} failed with exit status {}", *python, script.string(), rc));
      }
      for (const char* name : kPlots) {
        if (fs::is_regular_file(out_dir / name)) {
          files.plots.push_back(out_dir / name);
          plot_names.emplace_back(name);
        }
      }
    } catch (const PlotError& e) {
      plot_error = e;
    }
  }
  write_file(files.markdown, report_markdown(result, plot_names));
  if (plot_error) throw *plot_error;
  return files;
}

}  // namespace teleassist::hil_mocks
