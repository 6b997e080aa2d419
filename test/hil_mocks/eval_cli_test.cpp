// `teleassist eval` as a user runs it (docs/cli.md): three groups of lock-step trials on the
// same seeds, their recordings, report.json and report.md; every bad input exits 2 naming the
// option or the file/key.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>

#include "cli_fixture.hpp"
#include "teleassist/ipc/recording.hpp"
#include "text_files.hpp"

namespace teleassist::hil_mocks {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using Result = test::CliResult;

class EvalCli : public test::CliTest {
 protected:
  EvalCli() : CliTest(std::string(TELEASSIST_CLI) + " eval") {}
  static std::string shipped(const std::string& file) {
    return std::string(TELEASSIST_SOURCE_DIR) + "/config/" + file;
  }
  // The 1-DOF scenario (fast in lock-step), capped at 6 simulated seconds per trial.
  [[nodiscard]] std::string line(const std::string& extra = "") const {
    return "--config " + shipped("sliding_object_1dof.yaml") + " --models " +
           shipped("models/sliding_object_1dof.yaml") + " --trials 2 --seed 3 --jobs 2" +
           " --max-duration 6 --no-plots --out " + (dir_ / "out").string() + " " + extra;
  }
  // Every case exits 2 with its message on stderr and writes no report.
  struct BadInput {
    std::string args;
    std::string message;
  };
  void expect_bad_input(std::span<const BadInput> cases) {
    for (const auto& c : cases) {
      SCOPED_TRACE(c.args);
      const Result r = run(c.args);
      EXPECT_EQ(r.exit_code, 2) << r.err;
      EXPECT_THAT(r.err, HasSubstr(c.message));
    }
    EXPECT_FALSE(fs::exists(dir_ / "o" / "report.json"));
  }
};

TEST_F(EvalCli, RunsTheThreeGroupsOnTheSameSeedsAndWritesTheReport) {
  const Result r = run(line());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* group : {"classical", "correction", "unassisted"}) {
    for (const char* trial : {"trial_000.csv", "trial_001.csv"}) {
      const fs::path file = dir_ / "out" / "recordings" / group / trial;
      ASSERT_TRUE(fs::exists(file)) << file;
      const auto rows = ipc::read_recording(file);
      EXPECT_GT(rows.size(), 1000U) << file;
    }
  }
  // The same seed gives the same operator: the unassisted and classical trials share their
  // ground truth sample by sample until the assistance makes the motions differ (start-up).
  const auto classical = ipc::read_recording(dir_ / "out/recordings/classical/trial_000.csv");
  const auto unassisted = ipc::read_recording(dir_ / "out/recordings/unassisted/trial_000.csv");
  ASSERT_FALSE(classical.empty());
  EXPECT_EQ(classical.front().ground_truth, unassisted.front().ground_truth);
  // Unassisted means no assistance at all.
  for (const auto& row : unassisted) ASSERT_EQ(row.assistance, config::AssistanceLaw::none);

  const YAML::Node report = YAML::LoadFile((dir_ / "out" / "report.json").string());
  EXPECT_EQ(report["trials"].as<int>(), 2);
  for (const char* group : {"classical", "correction"}) {
    const YAML::Node all = report[group]["all"];
    ASSERT_TRUE(all.IsMap()) << group;
    const double mean = all["mean"].as<double>();
    EXPECT_GE(mean, 0.0);
    EXPECT_LE(mean, 100.0);
  }
  EXPECT_TRUE(report["assisted"].IsMap());
  EXPECT_TRUE(report["unassisted"].IsMap());
  EXPECT_TRUE(fs::exists(dir_ / "out" / "report.md"));
  EXPECT_THAT(r.out, HasSubstr("carrying_during_constrained"));
  // One progress line per trial on stderr (3 groups × 2 trials).
  EXPECT_THAT(r.err, HasSubstr("[6/6]"));
}

// --population N: N trials per group, trial i with operator i of the population in every group;
// the operator in each recording's header and in report.json, one summary line per group.
TEST_F(EvalCli, PopulationGivesEveryGroupTheSameDrawnOperatorsAndASafetySummary) {
  const Result r = run("--config " + shipped("sliding_object_1dof.yaml") + " --models " +
                       shipped("models/sliding_object_1dof.yaml") +
                       " --population 2 --population-seed 41 --seed 3 --jobs 2 --max-duration 4 "
                       "--no-plots --out " +
                       (dir_ / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const YAML::Node report = YAML::LoadFile((dir_ / "out" / "report.json").string());
  EXPECT_EQ(report["trials"].as<int>(), 2);
  for (const char* trial : {"trial_000.csv", "trial_001.csv"}) {
    const auto classical =
        ipc::read_recording_header_lines(dir_ / "out" / "recordings" / "classical" / trial);
    ASSERT_EQ(classical.size(), 2U) << trial;
    EXPECT_THAT(classical[0], ::testing::StartsWith("operator population-"));
    EXPECT_THAT(classical[1], ::testing::StartsWith("seed "));
    for (const char* group : {"correction", "unassisted"}) {
      EXPECT_EQ(ipc::read_recording_header_lines(dir_ / "out" / "recordings" / group / trial),
                classical)
          << group << " " << trial;
    }
  }
  for (const char* group : {"classical", "correction", "unassisted"}) {
    SCOPED_TRACE(group);
    const YAML::Node g = report["safety"][group];
    ASSERT_TRUE(g.IsMap());
    EXPECT_EQ(g["trials"].as<int>(), 2);
    ASSERT_EQ(g["per_trial"].size(), 2U);
    EXPECT_THAT(g["per_trial"][1]["operator"].as<std::string>(),
                ::testing::StartsWith("operator population-1 "));
    EXPECT_GE(g["per_trial"][0]["max_environment_force_n"].as<double>(), 0.0);
    EXPECT_GT(g["per_trial"][0]["max_slave_speed_m_per_s"].as<double>(), 0.0);
    // 4 s capped trials do not finish; none of these reached a stop.
    EXPECT_THAT(r.out, HasSubstr(std::string(group) + ": 0 of 2 trials finished / " +
                                 g["trials_with_safe_stop"].as<std::string>() + " safe stops"));
  }
  EXPECT_THAT(test::slurp(dir_ / "out" / "report.md"), HasSubstr("## Safety per trial"));
}

TEST_F(EvalCli, BadInputExitsTwoNamingTheProblem) {
  const std::string models = shipped("models/sliding_object_1dof.yaml");
  // A configuration without a simulation section cannot be simulated: drop the section (its
  // header line and every following indented or comment line).
  const std::string text = test::slurp(shipped("sliding_object_1dof.yaml"));
  const std::size_t begin = text.find("\nsimulation:");
  ASSERT_NE(begin, std::string::npos);
  std::size_t end = text.find('\n', begin + 1);
  while (end != std::string::npos && end + 1 < text.size() &&
         (text[end + 1] == ' ' || text[end + 1] == '#' || text[end + 1] == '\n')) {
    end = text.find('\n', end + 1);
  }
  std::string without =
      text.substr(0, begin) + (end == std::string::npos ? "\n" : text.substr(end));
  without = test::replace_all(without, "profile: dds/", "profile: " + shipped("dds/"));
  without = test::replace_all(without, "models: models/", "models: " + shipped("models/"));
  std::ofstream(dir_ / "nosim.yaml") << without;

  const BadInput cases[] = {
      {"--config " + (dir_ / "nosim.yaml").string() + " --models " + models + " --out " +
           (dir_ / "o").string(),
       "simulation: expected a simulation section"},
      {line("--score loud"), "--score: expected per_symbol or raw, got 'loud'"},
      {"--config " + shipped("sliding_object_1dof.yaml") + " --models " + models +
           " --trials 0 --out " + (dir_ / "o").string(),
       "--trials"},
      {"--config " + shipped("sliding_object_1dof.yaml") + " --models " +
           (dir_ / "missing.yaml").string() + " --out " + (dir_ / "o").string(),
       "missing.yaml"},
      {"--models " + models + " --out " + (dir_ / "o").string(), "--config is required"},
      {"--config " + shipped("sliding_object_1dof.yaml") + " --out " + (dir_ / "o").string(),
       "--models is required"},
      {line("--population 2"), "--trials excludes --population"},
      {"--config " + shipped("sliding_object_1dof.yaml") + " --models " + models +
           " --population 2 --operator firm --out " + (dir_ / "o").string(),
       "--operator excludes --population"},
      {"--config " + shipped("sliding_object_1dof.yaml") + " --models " + models +
           " --population 0 --out " + (dir_ / "o").string(),
       "--population: Value 0 not in range"},
      {"--config " + shipped("sliding_object_1dof.yaml") + " --models " + models +
           " --population-seed 4 --out " + (dir_ / "o").string(),
       "--population-seed: expected --population N with it"},
  };
  expect_bad_input(cases);
}

TEST_F(EvalCli, NoUnassistedRunsOnlyTheTwoRecognitionGroups) {
  const Result r = run(line("--no-unassisted"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "out/recordings/classical/trial_000.csv"));
  EXPECT_TRUE(fs::exists(dir_ / "out/recordings/correction/trial_000.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "out/recordings/unassisted"));
  const YAML::Node report = YAML::LoadFile((dir_ / "out" / "report.json").string());
  EXPECT_TRUE(report["classical"].IsMap());
  EXPECT_TRUE(report["unassisted"].IsNull());
}

TEST_F(EvalCli, RefusesSeedsAndPopulationsTheModelsWereTrainedOn) {
  // docs/training.md: the model file records its training seeds; an evaluation on any of them
  // (or on operators of the training population) would measure recall, not recognition.
  const std::string text = test::slurp(shipped("models/sliding_object_1dof.yaml"));
  const std::size_t at = text.find("\nclassifiers:");
  ASSERT_NE(at, std::string::npos);
  std::string trained = text.substr(0, at + 1);
  const std::size_t old_block = trained.find("training_seeds:");
  if (old_block != std::string::npos) trained = trained.substr(0, old_block);
  trained += "training_seeds:\n  trials: [[4, 6]]\n  populations: [9]\n" + text.substr(at + 1);
  std::ofstream(dir_ / "trained.yaml") << trained;
  const std::string models = (dir_ / "trained.yaml").string();
  const std::string base = "--config " + shipped("sliding_object_1dof.yaml") + " --models " +
                           models + " --max-duration 6 --no-plots --out " + (dir_ / "o").string();
  const BadInput cases[] = {
      {base + " --trials 2 --seed 3",
       "--seed: expected evaluation seeds disjoint from the training seeds of " + models +
           " (training_seeds), got trial seeds 3..4 overlap training seeds 4..6"},
      {base + " --population 2 --seed 100 --population-seed 9",
       "population seed 9 drew the training operators"},
      {base + " --population 2 --seed 5", "trial seeds 5..6 overlap training seeds 4..6"},
  };
  expect_bad_input(cases);
}

}  // namespace
}  // namespace teleassist::hil_mocks
