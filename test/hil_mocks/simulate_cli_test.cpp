// `teleassist simulate` as a user runs it (docs/cli.md): N readable recordings and a summary on
// stdout; every bad option value exits 2 with a message naming the option.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "cli_fixture.hpp"
#include "teleassist/ipc/recording.hpp"
#include "text_files.hpp"

namespace teleassist::hil_mocks {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using Result = test::CliResult;

class SimulateCli : public test::CliTest {
 protected:
  SimulateCli() : CliTest(std::string(TELEASSIST_CLI) + " simulate") {}
  [[nodiscard]] std::string config() const {
    return std::string(TELEASSIST_SOURCE_DIR) + "/config/sliding_object_1dof.yaml";
  }
  // A command line, valid with the defaults; each option given once.
  [[nodiscard]] std::string line(const std::string& extra = "", const std::string& trials = "2",
                                 const std::string& seed = "9",
                                 const std::string& max_duration = "2") const {
    return "--config " + config() + " --trials " + trials + " --seed " + seed + " --max-duration " +
           max_duration + " --out " + (dir_ / "out").string() + " " + extra;
  }
};

TEST_F(SimulateCli, WritesOneReadableRecordingPerTrialAndASummary) {
  const Result r = run(line("--assistance positioning --correction off"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"trial_000.csv", "trial_001.csv"}) {
    const auto rows = ipc::read_recording(dir_ / "out" / name);
    EXPECT_GT(rows.size(), 1000U) << name;
  }
  EXPECT_FALSE(fs::exists(dir_ / "out" / "trial_002.csv"));
  const auto lines = test::lines_of(r.out);
  ASSERT_EQ(lines.size(), 4U) << r.out;
  EXPECT_EQ(lines[0],
            "trial,seed,file,finished,simulated_s,wall_s,labels_accepted,labels_rejected,events,"
            "safe_stops,first_cause,max_environment_force_n,max_slave_speed_m_per_s,max_commanded_"
            "speed_m_per_s,min_network_energy_j,min_scaled_network_energy_j,operator");
  EXPECT_THAT(lines[1], ::testing::StartsWith("0,9,trial_000.csv,no,2.000,"));
  EXPECT_THAT(lines[2], ::testing::StartsWith("1,10,trial_001.csv,no,2.000,"));
  EXPECT_THAT(lines[3], HasSubstr("# 2 trials (0 finished), 4.0 s simulated"));
  EXPECT_THAT(lines[3], HasSubstr("x real time"));
  EXPECT_THAT(r.err, HasSubstr("trial 2/2: 2.0 s simulated"));  // progress, not a terminal
}

TEST_F(SimulateCli, BadOptionValuesExitTwoNamingTheOption) {
  const struct {
    std::string args;
    std::string message;
  } cases[] = {
      {line("--assistance friction"),
       "--assistance: expected one of auto, none, transportation, positioning, carrying, got "
       "'friction'"},
      {line("--correction maybe"), "--correction: expected on or off, got 'maybe'"},
      {line("", "0"), "--trials: Value 0 not in range"},
      {line("", "two"), "--trials"},
      {line("", "2", "x"), "--seed: expected a whole number in [0, 2^64), got 'x'"},
      {line("", "2", "-1"), "--seed: expected a whole number in [0, 2^64), got '-1'"},
      {line("", "2", "9", "-1"), "--max-duration: expected a number of seconds in (0, 1e6]"},
      {line("", "2", "9", "0"), "--max-duration: expected a number of seconds in (0, 1e6]"},
      {line("--operator sleepy"), "operator profile 'sleepy'"},
      {line("--population 2"), "--trials excludes --population"},
      {"--config " + config() + " --population 2 --operator firm --seed 1 --out " +
           (dir_ / "o").string(),
       "--operator excludes --population"},
      {"--config " + config() + " --population 0 --seed 1 --out " + (dir_ / "o").string(),
       "--population: Value 0 not in range"},
      {"--config " + config() + " --population 1 --population-seed x --seed 1 --out " +
           (dir_ / "o").string(),
       "--population-seed: expected a whole number in [0, 2^64), got 'x'"},
      {line("--population-seed 3"), "--population-seed: expected --population N with it"},
      {line("--models " + (dir_ / "missing.yaml").string()), "missing.yaml"},
      {"--trials 1 --seed 1 --out " + (dir_ / "o").string(), "--config is required"},
      {"--config " + config() + " --seed 1 --out " + (dir_ / "o").string(),
       "--trials is required (or --population N)"},
      {"--config " + config() + " --trials 1 --out " + (dir_ / "o").string(), "--seed is required"},
      {"--config " + config() + " --trials 1 --seed 1", "--out is required"},
      {"--config " + (dir_ / "nope.yaml").string() + " --trials 1 --seed 1 --out " +
           (dir_ / "o").string(),
       "nope.yaml"},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.args);
    const Result r = run(k.args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr(k.message));
  }
  EXPECT_FALSE(fs::exists(dir_ / "out" / "trial_000.csv"));
}

// --population N: N trials, trial i with operator i of the population, in the summary and in
// each recording's header.
TEST_F(SimulateCli, PopulationRunsOneDrawnOperatorPerTrial) {
  const Result r = run("--config " + config() +
                       " --population 2 --population-seed 5 --seed 9 --max-duration 1 --out " +
                       (dir_ / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = test::lines_of(r.out);
  ASSERT_EQ(lines.size(), 4U) << r.out;
  EXPECT_THAT(lines[0],
              ::testing::EndsWith(",first_cause,max_environment_force_n,max_slave_speed_m_per_s,"
                                  "max_commanded_speed_m_per_s,min_network_energy_j,"
                                  "min_scaled_network_energy_j,operator"));
  EXPECT_THAT(lines[1], ::testing::EndsWith(",population-0"));
  EXPECT_THAT(lines[2], ::testing::EndsWith(",population-1"));
  const auto header = ipc::read_recording_header_lines(dir_ / "out" / "trial_001.csv");
  ASSERT_EQ(header.size(), 3U);
  EXPECT_THAT(header[0], ::testing::StartsWith("operator population-1 stiffness_n_per_m="));
  EXPECT_EQ(header[1], "seed 10");
  EXPECT_EQ(header[2], "population_seed 5");
}

TEST_F(SimulateCli, HelpNamesEveryOption) {
  const Result r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* option :
       {"--config", "--trials", "--seed", "--assistance", "--correction", "--models", "--operator",
        "--max-duration", "--population", "--population-seed", "--out"}) {
    EXPECT_THAT(r.out, HasSubstr(option));
  }
}

}  // namespace
}  // namespace teleassist::hil_mocks
