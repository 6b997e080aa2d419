#pragma once
// The evaluation report [DESIGN §10]: report.json, report.md (our numbers next to AGR Table 1,
// THMS and OIR, goals marked ✔/✘) and PNG plots drawn by scripts/plot_report.py with
// matplotlib (a timeline like AGR Fig. 5 and bar charts of the rates). Used by
// `teleassist report` and `teleassist eval`; formats in docs/evaluation.md. Non-RT code.

#include <filesystem>
#include <iosfwd>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleassist/hil_mocks/evaluation.hpp"
#include "teleassist/ipc/recording.hpp"

namespace teleassist::hil_mocks {

// The plots could not be drawn (no python3 with matplotlib, script missing or failing).
// report.json and report.md are written before this is thrown.
class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ReportOptions {
  bool plots = true;
  // The trial drawn as the timeline (AGR Fig. 5); empty: no timeline.
  std::span<const ipc::RecordingRow> timeline;
  std::string timeline_name;
  // plot_report.py; empty: find_plot_script().
  std::filesystem::path plot_script;
};

struct ReportFiles {
  std::filesystem::path json;
  std::filesystem::path markdown;
  std::optional<std::filesystem::path> timeline_csv;  // the data of the timeline plot
  std::vector<std::filesystem::path> plots;           // PNG files written
};

// report.json text (format teleassist-report/1; keys in docs/evaluation.md).
[[nodiscard]] std::string report_json(const EvaluationResult& result);
// report.md text; `plots` are the PNG file names to embed (relative to the report).
[[nodiscard]] std::string report_markdown(const EvaluationResult& result,
                                          const std::vector<std::string>& plots = {});
// The short rates table `teleassist report` prints.
[[nodiscard]] std::string report_summary(const EvaluationResult& result);
// One line per group of result.safety: "correction: 9 of 10 trials finished / 1 safe stops"
// (safe stops = trials that reached one).
[[nodiscard]] std::string safety_summary(const EvaluationResult& result);

// The timeline plot's data: time_s, ground truth, raw and corrected label (T1…T4 as 1…4, nan
// for unknown), dc, f_i_z_n, |a_i| and the active assistance, one line per sample.
void write_timeline_csv(std::span<const ipc::RecordingRow> rows, std::ostream& out);

// Writes report.json, report.md and (with options.plots) timeline.csv and the PNG plots into
// `out_dir` (created if needed). Throws PlotError after writing report.json and report.md
// when the plots fail, std::runtime_error when a file cannot be written.
ReportFiles write_report(const EvaluationResult& result, const std::filesystem::path& out_dir,
                         const ReportOptions& options = {});

// plot_report.py: $TELEASSIST_PLOT_SCRIPT, else <prefix>/share/teleassist/plot_report.py next
// to the installed program, else the source tree's scripts/plot_report.py. Throws PlotError
// naming every place looked at.
[[nodiscard]] std::filesystem::path find_plot_script();
// The first of $TELEASSIST_PYTHON (when set, the only candidate), python3 on PATH,
// /usr/bin/python3 that can import matplotlib; nullopt when none can.
[[nodiscard]] std::optional<std::string> find_python_with_matplotlib();

}  // namespace teleassist::hil_mocks
