// `teleassist report --classical DIR --correction DIR [--assisted DIR --unassisted DIR]
// --out DIR [--timeline FILE.csv]`: reads the recordings (sorted *.csv, one trial each), writes
// report.json, report.md and the plots and prints the rates table (docs/cli.md).
#include "teleassist/hil_mocks/report.hpp"

#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "teleassist/hil_mocks/evaluation.hpp"
#include "teleassist/ipc/recording.hpp"

namespace teleassist::app {
namespace {

struct ReportArgs {
  std::string classical;
  std::string correction;
  std::string assisted;
  std::string unassisted;
  std::string out;
  std::string timeline;
  hil_mocks::EvaluationOptions options;
  bool no_plots = false;
};

std::vector<hil_mocks::Trial> group(const std::string& dir, const char* option) {
  if (dir.empty()) return {};
  return hil_mocks::read_trials(dir, option);
}

int run_report(const ReportArgs& a) {
  if (a.classical.empty() && a.correction.empty() && a.assisted.empty() && a.unassisted.empty()) {
    throw std::invalid_argument(
        "expected at least one of --classical, --correction, --assisted, --unassisted, got none");
  }
  hil_mocks::EvaluationInput input;
  input.classical = group(a.classical, "--classical");
  input.correction = group(a.correction, "--correction");
  input.assisted = group(a.assisted, "--assisted");
  input.unassisted = group(a.unassisted, "--unassisted");
  const hil_mocks::EvaluationResult result = hil_mocks::evaluate(input, a.options);

  // The timeline (AGR Fig. 5): --timeline, else the first trial of the first group given,
  // correction first because it shows the correction at work.
  hil_mocks::Trial timeline;
  if (!a.timeline.empty()) {
    timeline = {a.timeline, ipc::read_recording(a.timeline)};
  } else {
    for (const auto* g :
         {&input.correction, &input.classical, &input.assisted, &input.unassisted}) {
      if (!g->empty()) {
        timeline = g->front();
        break;
      }
    }
  }
  hil_mocks::ReportOptions options;
  options.plots = !a.no_plots;
  options.timeline = timeline.rows;
  options.timeline_name = std::filesystem::path(timeline.name).filename().string();

  std::cout << hil_mocks::report_summary(result);
  const hil_mocks::ReportFiles files = hil_mocks::write_report(result, a.out, options);
  std::cout << "wrote " << files.json.string() << ", " << files.markdown.string();
  for (const auto& p : files.plots) std::cout << ", " << p.string();
  std::cout << '\n';
  return 0;
}

}  // namespace

void add_report_command(CLI::App& app, std::function<int()>& run) {
  auto args = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand(
      "report",
      "Evaluate recorded trials (classification rates, task performance, per-intention rates) "
      "and write report.json, report.md and PNG plots");
  cmd->add_option("--classical", args->classical,
                  "directory of recordings without correction (judged by raw_label)");
  cmd->add_option("--correction", args->correction,
                  "directory of recordings with correction (judged by corrected_label)");
  cmd->add_option("--assisted", args->assisted, "directory of assisted recordings (TCT/MFH/MFE)");
  cmd->add_option("--unassisted", args->unassisted,
                  "directory of unassisted recordings (TCT/MFH/MFE)");
  cmd->add_option("--out", args->out, "report directory (created if needed)")->required();
  cmd->add_option("--timeline", args->timeline,
                  "recording drawn as the timeline plot (default: the first correction trial)");
  cmd->add_option("--exclusion", args->options.exclusion_s,
                  "seconds left out before and after every ground-truth change")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--settle", args->options.intention_settle_s,
                  "seconds at the start of a segment not used for its intention verdict")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--include-idle", args->options.include_idle,
                "count idle samples and segments (idle is decided by grasp)");
  cmd->add_flag("--no-plots", args->no_plots, "write report.json and report.md only");
  cmd->callback([&run, args] { run = [args] { return run_report(*args); }; });
}

}  // namespace teleassist::app
