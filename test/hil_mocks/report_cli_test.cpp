// `teleassist report` as a user runs it (docs/cli.md): recordings directories in, report.json,
// report.md, plots and a rates table out; exit 2 with a message naming the problem for bad input.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_fixture.hpp"
#include "teleassist/hil_mocks/report.hpp"
#include "text_files.hpp"
#include "trial_builder.hpp"

namespace teleassist::hil_mocks {
namespace {

using ipc::TaskId;
using test::TrialBuilder;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

using Result = test::CliResult;

class ReportCli : public test::CliTest {
 protected:
  ReportCli() : CliTest(std::string(TELEASSIST_CLI) + " report") {}

  // A directory of `n` recordings: transportation 3 s, carrying 3 s, raw wrong for 0.5 s·k.
  fs::path recordings(const std::string& name, int n) const {
    fs::path d = dir_ / name;
    fs::create_directories(d);
    for (int k = 0; k < n; ++k) {
      TrialBuilder b;
      b.phase(TaskId::transportation, 3.0).phase(TaskId::carrying, 3.0);
      b.raw(0.5, 0.5 + 0.5 * k, TrialBuilder::id(TaskId::carrying));
      b.write(d / ("trial_" + std::to_string(k) + ".csv"));
    }
    return d;
  }
};

TEST_F(ReportCli, WritesTheReportAndPrintsTheRatesTable) {
  const fs::path classical = recordings("classical", 3);
  const fs::path correction = recordings("correction", 3);
  const Result r =
      run("--classical " + classical.string() + " --correction " + correction.string() +
          " --assisted " + correction.string() + " --unassisted " + classical.string() + " --out " +
          (dir_ / "out").string() + " --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("carrying_during_constrained"));
  EXPECT_THAT(r.out, HasSubstr("wrote " + (dir_ / "out" / "report.json").string()));
  const YAML::Node j = YAML::LoadFile((dir_ / "out" / "report.json").string());
  EXPECT_EQ(j["trials"].as<int>(), 3);
  // CT samples [0, 2.5): trial k has 500·k carrying labels → 100, 80, 60 %.
  EXPECT_NEAR(j["classical"]["transportation"]["mean"].as<double>(), 80.0, 1e-6);
  EXPECT_NEAR(j["classical"]["transportation"]["std"].as<double>(), 20.0, 1e-6);
  EXPECT_EQ(j["classical"]["per_trial"][0]["name"].as<std::string>(),
            (classical / "trial_0.csv").string());
  EXPECT_TRUE(j["unassisted"]["mfh_n"]["mean"].IsDefined());
  EXPECT_THAT(test::slurp(dir_ / "out" / "report.md"), HasSubstr("AGR Table 1"));
}

TEST_F(ReportCli, DrawsThePlotsWithTheTimelineGiven) {
  if (!find_python_with_matplotlib()) {
    GTEST_SKIP() << "no python3 with matplotlib (apt-get install python3-matplotlib)";
  }
  const fs::path correction = recordings("correction", 2);
  const Result r = run("--correction " + correction.string() + " --timeline " +
                       (correction / "trial_1.csv").string() + " --out " + (dir_ / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* png : {"rates.png", "intentions.png", "timeline.png"}) {
    EXPECT_GT(fs::file_size(dir_ / "out" / png), 1000U) << png;
    EXPECT_THAT(r.out, HasSubstr(png));
  }
  EXPECT_FALSE(fs::exists(dir_ / "out" / "task_performance.png"));  // no assisted group
}

TEST_F(ReportCli, BadInputExitsTwoNamingTheProblem) {
  const std::string out = " --out " + (dir_ / "out").string();
  Result r = run("--classical " + (dir_ / "missing").string() + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--classical: expected a directory of recordings"));
  EXPECT_THAT(r.err, HasSubstr("does not exist"));

  fs::create_directories(dir_ / "empty");
  r = run("--correction " + (dir_ / "empty").string() + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--correction: expected at least one *.csv recording"));

  const fs::path bad = recordings("bad", 1);
  std::ofstream(bad / "z_bad.csv") << "# teleassist-recording/1\nnot,the,header\n";
  r = run("--classical " + bad.string() + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr((bad / "z_bad.csv").string() + ":2:"));

  r = run("--no-plots" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("expected at least one of --classical, --correction"));

  r = run("--classical " + bad.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--out"));

  const fs::path good = recordings("good", 1);
  r = run("--classical " + good.string() + " --exclusion -1" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--exclusion"));

  r = run("--classical " + good.string() + " --timeline " + (dir_ / "nope.csv").string() + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("nope.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "out" / "report.json")) << "bad input wrote a report";
}

TEST_F(ReportCli, MissingMatplotlibExitsOneAfterTheTextReports) {
  const fs::path good = recordings("good", 1);
  const std::string cmd_env = "TELEASSIST_PYTHON=" + (dir_ / "no-python").string() + " ";
  const fs::path out = dir_ / "stdout.txt";
  const fs::path err = dir_ / "stderr.txt";
  const std::string cmd = cmd_env + TELEASSIST_CLI + " report --classical " + good.string() +
                          " --out " + (dir_ / "out").string() + " >" + out.string() + " 2>" +
                          err.string();
  const int status = std::system(cmd.c_str());  // NOLINT(concurrency-mt-unsafe)
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_THAT(test::slurp(err), HasSubstr("python3 with matplotlib"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "out" / "report.json"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "out" / "report.md"));
}

}  // namespace
}  // namespace teleassist::hil_mocks
