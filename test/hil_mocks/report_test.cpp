// report.json (parsed back), report.md (paper numbers, honest goal marks), the timeline data and
// the PNG plots of scripts/plot_report.py (docs/evaluation.md).

#include "teleassist/hil_mocks/report.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "text_files.hpp"
#include "trial_builder.hpp"

namespace teleassist::hil_mocks {
namespace {

using ipc::TaskId;
using test::TrialBuilder;
using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

constexpr std::uint8_t kCT = TrialBuilder::id(TaskId::transportation);
constexpr std::uint8_t kCA = TrialBuilder::id(TaskId::carrying);

// Transportation 4 s then carrying 4 s; raw T(1) picks carrying during [1, 1 + wrong_s) of the
// transportation, the correction repairs the last quarter of that.
Trial scenario_trial(double wrong_s, std::string name) {
  TrialBuilder b;
  b.phase(TaskId::transportation, 4.0, {0.0, 0.0, 8.0}, {0.0, 0.0, 3.0});
  b.phase(TaskId::carrying, 4.0, {0.0, 6.0, 0.0});
  b.raw(1.0, 1.0 + wrong_s, kCA).corrected(1.0, 1.0 + wrong_s * 0.75, kCA);
  b.for_range(1.0, 1.0 + wrong_s, [](ipc::RecordingRow& r) {
    r.disagreement = true;
    r.interactive_force_n = {0.0, 0.0, -20.0};
    r.interactive_acceleration_m_per_s2 = {0.0, 3.0, 4.0};
  });
  return b.trial(std::move(name));
}

EvaluationInput full_input() {
  EvaluationInput in;
  in.classical = {scenario_trial(1.0, "c1.csv"), scenario_trial(2.0, "c2.csv")};
  in.correction = {scenario_trial(1.0, "n1.csv"), scenario_trial(2.0, "n2.csv")};
  in.assisted = {scenario_trial(0.0, "a1.csv")};
  return in;
}

TEST(Report, JsonHasTheDesignKeysWithTheComputedValues) {
  const EvaluationResult r = evaluate(full_input());
  const YAML::Node j = YAML::Load(report_json(r));  // JSON is YAML 1.2
  EXPECT_EQ(j["format"].as<std::string>(), "teleassist-report/1");
  EXPECT_EQ(j["trials"].as<int>(), 2);
  EXPECT_DOUBLE_EQ(j["options"]["exclusion_s"].as<double>(), 0.5);
  EXPECT_FALSE(j["options"]["include_idle"].as<bool>());
  for (const char* group : {"classical", "correction"}) {
    const YAML::Node g = j[group];
    ASSERT_TRUE(g.IsMap()) << group;
    for (const char* key : {"transportation", "positioning", "carrying", "all",
                            "carrying_during_constrained", "tct_s", "mfh_n", "mfe_n"}) {
      EXPECT_TRUE(g[key]["mean"]) << group << "." << key;
      EXPECT_TRUE(g[key]["std"]) << group << "." << key;
    }
    EXPECT_FALSE(g["idle"]) << "idle is only reported with include_idle";
  }
  // Classical: CT samples [0, 3.5) = 3500, wrong 1000 / 2000 → 71.43 % and 42.86 %.
  const YAML::Node ct = j["classical"]["transportation"];
  const double c1 = 100.0 * 2500.0 / 3500.0;
  const double c2 = 100.0 * 1500.0 / 3500.0;
  EXPECT_NEAR(ct["mean"].as<double>(), (c1 + c2) / 2.0, 1e-6);
  EXPECT_NEAR(ct["std"].as<double>(), std::abs(c1 - c2) / std::sqrt(2.0), 1e-6);
  EXPECT_EQ(ct["count"].as<int>(), 2);
  EXPECT_EQ(j["classical"]["label"].as<std::string>(), "raw");
  EXPECT_EQ(j["correction"]["label"].as<std::string>(), "corrected");
  EXPECT_NEAR(j["correction"]["carrying_during_constrained"]["mean"].as<double>(),
              (100.0 * 2750.0 / 3500.0 + 100.0 * 2000.0 / 3500.0) / 2.0, 1e-6);
  EXPECT_TRUE(j["classical"]["positioning"]["mean"].IsNull());
  EXPECT_EQ(j["classical"]["positioning"]["count"].as<int>(), 0);
  // Task performance: 8 s of task, MFH (4000·8 + 4000·6)/8000 = 7 N, MFE 1.5 N.
  EXPECT_NEAR(j["assisted"]["tct_s"]["mean"].as<double>(), 8.0, 1e-6);
  EXPECT_TRUE(j["assisted"]["tct_s"]["std"].IsNull());  // one trial: no sample std
  EXPECT_NEAR(j["assisted"]["mfh_n"]["mean"].as<double>(), 7.0, 1e-6);
  EXPECT_NEAR(j["assisted"]["mfe_n"]["mean"].as<double>(), 1.5, 1e-6);
  EXPECT_NEAR(j["assisted"]["per_task"]["transportation"]["mfh_n"]["mean"].as<double>(), 8.0, 1e-6);
  EXPECT_TRUE(j["unassisted"].IsNull());
  // Intentions: c2's transportation, judged over [0.5, 4), has 2000 carrying vs 1500 samples.
  EXPECT_EQ(j["classical"]["intention"]["overall"]["segments"].as<int>(), 4);
  EXPECT_EQ(j["classical"]["intention"]["overall"]["correct"].as<int>(), 3);
  EXPECT_NEAR(j["classical"]["intention"]["overall"]["rate_pct"].as<double>(), 75.0, 1e-9);
  EXPECT_NEAR(j["classical"]["intention"]["transportation"]["rate_pct"].as<double>(), 50.0, 1e-9);
  EXPECT_NEAR(j["classical"]["intention"]["carrying"]["rate_pct"].as<double>(), 100.0, 1e-9);
  ASSERT_EQ(j["classical"]["per_trial"].size(), 2U);
  EXPECT_EQ(j["classical"]["per_trial"][1]["name"].as<std::string>(), "c2.csv");
  EXPECT_NEAR(j["classical"]["per_trial"][1]["transportation"].as<double>(), c2, 1e-6);
  // Goals: booleans where both groups exist, null otherwise.
  const YAML::Node goals = j["goals"];
  EXPECT_TRUE(goals["correction_beats_classical_all"].as<bool>());
  EXPECT_TRUE(goals["correction_beats_classical_carrying_during_constrained"].as<bool>());
  EXPECT_EQ(goals["correction_all_at_least_87_74"].as<bool>(),
            r.correction->rates[static_cast<std::size_t>(Rate::all)].mean.value() >= 87.74);
  EXPECT_TRUE(goals["correction_carrying_during_constrained_at_least_94_42"].IsDefined());
  EXPECT_TRUE(goals["assisted_mfh_below_unassisted"].IsNull());
  // The reference values travel with the numbers.
  EXPECT_DOUBLE_EQ(j["paper"]["agr_table1"]["classical"]["transportation"]["mean"].as<double>(),
                   61.36);
  EXPECT_DOUBLE_EQ(
      j["paper"]["agr_table1"]["correction"]["carrying_during_constrained"]["mean"].as<double>(),
      94.42);
  EXPECT_DOUBLE_EQ(j["paper"]["oir_intention_pct"]["overall"].as<double>(), 70.73);
}

TEST(Report, EmptyInputGivesNullGroupsAndNullGoals) {
  const YAML::Node j = YAML::Load(report_json(evaluate({})));
  EXPECT_EQ(j["trials"].as<int>(), 0);
  for (const char* g : {"classical", "correction", "assisted", "unassisted"}) {
    EXPECT_TRUE(j[g].IsNull()) << g;
  }
  EXPECT_TRUE(j["goals"]["correction_beats_classical_all"].IsNull());
}

TEST(Report, IdleRateAppearsWithIncludeIdle) {
  EvaluationInput in;
  TrialBuilder b;
  b.phase(TaskId::idle, 2.0).phase(TaskId::carrying, 2.0);
  in.classical = {b.trial()};
  EvaluationOptions o;
  o.include_idle = true;
  const YAML::Node j = YAML::Load(report_json(evaluate(in, o)));
  EXPECT_NEAR(j["classical"]["idle"]["mean"].as<double>(), 100.0, 1e-9);
  EXPECT_TRUE(j["classical"]["intention"]["idle"]);
}

TEST(Report, MarkdownShowsOurNumbersNextToThePapersAndHonestGoals) {
  const EvaluationResult r = evaluate(full_input());
  const std::string md = report_markdown(r, {"rates.png"});
  for (const char* paper : {"61.36", "84.80", "94.90", "77.21", "84.04", "83.42", "92.72", "92.05",
                            "87.74", "94.42", "16.01", "7.71", "70.73", "59.60", "96.35", "65 %"}) {
    EXPECT_THAT(md, HasSubstr(paper)) << paper;
  }
  const double ct = r.classical->rates[static_cast<std::size_t>(Rate::transportation)].mean.value();
  char cell[32];
  std::snprintf(cell, sizeof cell, "%.2f ±", ct);
  EXPECT_THAT(md, HasSubstr(cell));
  EXPECT_THAT(md, HasSubstr("✔ correction beats classical on all"));
  // Correction "all" is about 84 % here: below the paper's 87.74 %, and the report says so.
  ASSERT_LT(r.correction->rates[static_cast<std::size_t>(Rate::all)].mean.value(), 87.74);
  EXPECT_THAT(md, HasSubstr("✘ correction all ≥ 87.74 % (AGR)"));
  EXPECT_THAT(md, HasSubstr("n/a assisted MFH below unassisted"));
  EXPECT_THAT(md, HasSubstr("![rates](rates.png)"));
  EXPECT_THAT(md, HasSubstr("| classical | c2.csv |"));
  EXPECT_THAT(report_markdown(r), Not(HasSubstr("## Plots")));
}

TEST(Report, SummaryIsARatesTable) {
  const std::string s = report_summary(evaluate(full_input()));
  EXPECT_THAT(s, HasSubstr("carrying_during_constrained"));
  EXPECT_THAT(s, HasSubstr("94.42"));
  EXPECT_THAT(s, HasSubstr("intention (OIR)"));
  EXPECT_EQ(test::lines_of(s).size(), 7U);  // header, five rates, intentions
}

TEST(Report, TimelineCsvHasTheFig5Signals) {
  const Trial t = scenario_trial(1.0, "t");
  std::ostringstream out;
  write_timeline_csv(std::span(t.rows).subspan(999, 2), out);
  const auto lines = test::lines_of(out.str());
  ASSERT_EQ(lines.size(), 3U);
  EXPECT_EQ(
      lines[0],
      "time_s,ground_truth,raw_label,corrected_label,dc,f_i_z_n,a_i_norm_m_per_s2,assistance");
  EXPECT_EQ(lines[1], "0.999000,2,2,2,0,0,0,none");
  EXPECT_EQ(lines[2], "1.000000,2,4,4,1,-20,5,none");
  std::vector<ipc::RecordingRow> unknown(1);
  std::ostringstream u;
  write_timeline_csv(unknown, u);
  EXPECT_THAT(u.str(), HasSubstr("0.000000,nan,nan,nan,0"));
}

class ReportFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("teleassist_report_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
  }
  void TearDown() override {
    fs::remove_all(dir_);
    unsetenv("TELEASSIST_PYTHON");  // NOLINT(concurrency-mt-unsafe): one thread
  }
  fs::path dir_;
};

TEST_F(ReportFilesTest, WritesJsonAndMarkdownWithoutPlots) {
  ReportOptions o;
  o.plots = false;
  const ReportFiles f = write_report(evaluate(full_input()), dir_ / "sub", o);
  EXPECT_EQ(f.json, dir_ / "sub" / "report.json");
  EXPECT_TRUE(YAML::LoadFile(f.json.string())["classical"].IsMap());
  EXPECT_THAT(test::slurp(f.markdown), HasSubstr("# teleassist evaluation report"));
  EXPECT_TRUE(f.plots.empty());
  EXPECT_FALSE(f.timeline_csv.has_value());
}

bool is_png(const fs::path& p) {
  const std::string bytes = test::slurp(p);
  return bytes.size() > 1000 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}

TEST_F(ReportFilesTest, PlotScriptDrawsNonEmptyPngs) {
  if (!find_python_with_matplotlib()) {
    GTEST_SKIP() << "no python3 with matplotlib (apt-get install python3-matplotlib)";
  }
  EvaluationInput in = full_input();
  in.unassisted = {scenario_trial(0.5, "u1.csv"), scenario_trial(0.0, "u2.csv")};
  const Trial timeline = in.correction.front();
  ReportOptions o;
  o.timeline = timeline.rows;
  o.timeline_name = timeline.name;
  const ReportFiles f = write_report(evaluate(in), dir_, o);
  ASSERT_EQ(f.plots.size(), 5U);
  for (const char* name :
       {"rates.png", "intentions.png", "task_performance.png", "timeline.png", "confusion.png"}) {
    EXPECT_TRUE(is_png(dir_ / name)) << name;
  }
  ASSERT_TRUE(f.timeline_csv.has_value());
  EXPECT_EQ(test::lines_of(test::slurp(*f.timeline_csv)).size(), timeline.rows.size() + 1);
  EXPECT_THAT(test::slurp(f.markdown), HasSubstr("![timeline](timeline.png)"));
}

TEST_F(ReportFilesTest, MissingPythonIsAPlotErrorAfterTheTextReports) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "rates.png") << "an old plot";
  // NOLINTNEXTLINE(concurrency-mt-unsafe): the tests run on one thread
  setenv("TELEASSIST_PYTHON", (dir_ / "no-such-python").c_str(), 1);
  try {
    (void)write_report(evaluate(full_input()), dir_);
    FAIL() << "no PlotError";
  } catch (const PlotError& e) {
    EXPECT_THAT(e.what(), HasSubstr("python3 with matplotlib"));
    EXPECT_THAT(e.what(), HasSubstr("apt-get install python3-matplotlib"));
  }
  EXPECT_TRUE(fs::is_regular_file(dir_ / "report.json"));
  EXPECT_THAT(test::slurp(dir_ / "report.md"), Not(HasSubstr("## Plots")));
  EXPECT_FALSE(fs::exists(dir_ / "rates.png")) << "a stale plot passed for this report";
}

TEST_F(ReportFilesTest, FailingScriptIsAPlotError) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "fails.py") << "import sys\nsys.exit(5)\n";
  ReportOptions o;
  o.plot_script = dir_ / "fails.py";
  if (!find_python_with_matplotlib()) {
    GTEST_SKIP() << "no python3 with matplotlib (apt-get install python3-matplotlib)";
  }
  try {
    (void)write_report(evaluate(full_input()), dir_, o);
    FAIL() << "no PlotError";
  } catch (const PlotError& e) {
    EXPECT_THAT(e.what(), HasSubstr("fails.py failed with exit status 5"));
  }
}

TEST_F(ReportFilesTest, PlotScriptIsFoundInTheSourceTreeOrByEnvironment) {
  EXPECT_EQ(find_plot_script(), fs::path(TELEASSIST_SOURCE_DIR) / "scripts" / "plot_report.py");
  // NOLINTNEXTLINE(concurrency-mt-unsafe): the tests run on one thread
  setenv("TELEASSIST_PLOT_SCRIPT", "/nonexistent/plot.py", 1);
  try {
    (void)find_plot_script();
    ADD_FAILURE() << "no PlotError";
  } catch (const PlotError& e) {
    EXPECT_THAT(e.what(), HasSubstr("TELEASSIST_PLOT_SCRIPT"));
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/plot.py"));
  }
  unsetenv("TELEASSIST_PLOT_SCRIPT");  // NOLINT(concurrency-mt-unsafe): one thread
}

}  // namespace
}  // namespace teleassist::hil_mocks
