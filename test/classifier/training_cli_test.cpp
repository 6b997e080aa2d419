// `teleassist train` as a user runs it (docs/cli.md, docs/training.md): exit codes, summary,
// byte-identical reruns, error messages, and the committed reference under test/data/train/.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_fixture.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "text_files.hpp"
#include "training_synthetic.hpp"

namespace teleassist::classifier {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using AL = config::AssistanceLaw;
using test::slurp;

using Result = test::CliResult;

void write_recording(const fs::path& file, const std::vector<ipc::RecordingRow>& rows,
                     const std::vector<std::string>& header = {}) {
  std::ofstream out(file, std::ios::binary);
  ipc::RecordingWriter w(out, header);
  for (const auto& r : rows) w.write(r);
}

constexpr const char* kConfig = R"(scenario:
  name: hard_drive
  sample_rate_hz: 64
recognition:
  features:
    signals: [human_force_norm, environment_force_norm]
    subranges: 3
  hmm:
    state_candidates: [2, 3]
    restarts: 2
    max_iterations: 30
)";

class TrainCli : public test::CliTest {
 protected:
  TrainCli() : CliTest(std::string(TELEASSIST_CLI)) {}
  void SetUp() override {
    CliTest::SetUp();
    fs::create_directories(dir_ / "rec");
    std::ofstream(dir_ / "config.yaml") << kConfig;
  }

  void write_trials() const {
    write_recording(dir_ / "rec" / "a.csv",
                    test::synthetic_trial(test::synthetic_schedule(2), true, AL::none, 1));
    write_recording(dir_ / "rec" / "n.csv",
                    test::synthetic_trial(test::synthetic_schedule(2), false, AL::none, 2));
    write_recording(dir_ / "rec" / "t.csv", test::synthetic_trial(test::synthetic_schedule(2),
                                                                  false, AL::transportation, 3));
  }

  std::string train_args(const std::string& out, const std::string& extra = "") const {
    return "train --config " + (dir_ / "config.yaml").string() + " --recordings " +
           (dir_ / "rec").string() + " --out " + (dir_ / out).string() + extra;
  }
};

TEST_F(TrainCli, TrainsPooledByDefaultAndRerunsByteIdentically) {
  write_trials();
  const auto r = run(train_args("m1.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("recordings: 3\n"));
  EXPECT_THAT(r.out, HasSubstr("mode: pooled\n"));
  EXPECT_THAT(r.out, HasSubstr("seed: 1\n"));
  EXPECT_THAT(r.out, HasSubstr("classifier any: states/sequences transportation="));
  EXPECT_THAT(r.out, HasSubstr("agreement transportation: "));
  // Training data per task and assistance, with its symbol rate.
  EXPECT_THAT(r.out, ::testing::ContainsRegex("sequences transportation any: [0-9]+, symbols "
                                              "[0-9]+, [0-9.]+ symbols/s\n"));
  EXPECT_THAT(r.err, HasSubstr("train: hysteresis: "));
  EXPECT_THAT(r.err, HasSubstr("train: thresholds human_force_norm: "));
  EXPECT_THAT(r.err, HasSubstr("trained transportation with 3 states"));
  const auto set = read_model_file(dir_ / "m1.yaml");
  EXPECT_EQ(set.classifiers.size(), 1U);
  ASSERT_TRUE(set.features);
  EXPECT_EQ(set.features->signals,
            (std::vector<std::string>{"human_force_norm", "environment_force_norm"}));
  const auto again = run(train_args("m2.yaml"));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(slurp(dir_ / "m1.yaml"), slurp(dir_ / "m2.yaml"));
  // No temporary file is left next to the output.
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 6U);  // config, rec, m1, m2, stdout, stderr
}

TEST_F(TrainCli, RecordsTheRecordingsSeedsForEvalToRefuse) {
  // Lock-step recordings carry `# seed N` (and `# population_seed S`); the model file keeps
  // them as training_seeds, compacted into ranges. One recording without a seed: no record
  // (a partial one would pass the others' seeds as disjoint).
  const auto trial = [](bool automatic, AL a, int seed) {
    return test::synthetic_trial(test::synthetic_schedule(2), automatic, a,
                                 static_cast<std::uint64_t>(seed));
  };
  write_recording(dir_ / "rec" / "a.csv", trial(true, AL::none, 1), {"seed 11"});
  write_recording(dir_ / "rec" / "n.csv", trial(false, AL::none, 2),
                  {"operator x", "seed 12", "population_seed 5"});
  write_recording(dir_ / "rec" / "t.csv", trial(false, AL::transportation, 3), {"seed 20"});
  ASSERT_EQ(run(train_args("seeded.yaml")).exit_code, 0);
  const ModelSet seeded = read_model_file(dir_ / "seeded.yaml");
  ASSERT_TRUE(seeded.training_seeds.has_value());
  EXPECT_EQ(seeded.training_seeds->trial_ranges,
            (std::vector<std::array<std::uint64_t, 2>>{{11, 12}, {20, 20}}));
  EXPECT_EQ(seeded.training_seeds->population_seeds, std::vector<std::uint64_t>{5});

  write_recording(dir_ / "rec" / "t.csv", trial(false, AL::transportation, 3));
  ASSERT_EQ(run(train_args("partial.yaml")).exit_code, 0);
  EXPECT_FALSE(read_model_file(dir_ / "partial.yaml").training_seeds.has_value());

  write_recording(dir_ / "rec" / "t.csv", trial(false, AL::transportation, 3), {"seed twenty"});
  const auto r = run(train_args("bad.yaml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("t.csv: header line '# seed twenty': expected 'seed <unsigned "
                               "integer>'"));
}

TEST_F(TrainCli, ModeAndSeedOptionsOverrideTheConfiguration) {
  write_trials();
  const auto r = run(train_args("m.yaml", " --mode per_assistance --seed 5"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("mode: per_assistance\n"));
  EXPECT_THAT(r.out, HasSubstr("seed: 5\n"));
  // none and transportation have every task; positioning and carrying only their own.
  EXPECT_THAT(r.out, HasSubstr("skipped assistance 'positioning'"));
  EXPECT_THAT(r.err, HasSubstr("train: warning: skipped assistance 'carrying'"));
  const auto set = read_model_file(dir_ / "m.yaml");
  ASSERT_EQ(set.classifiers.size(), 2U);
  EXPECT_EQ(set.classifiers[0].assistance, Assistance::none);
  EXPECT_EQ(set.classifiers[1].assistance, Assistance::transportation);
}

TEST_F(TrainCli, UnknownModeIsBadInput) {
  write_trials();
  const auto r = run(train_args("m.yaml", " --mode sometimes"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--mode"));
  EXPECT_FALSE(fs::exists(dir_ / "m.yaml"));
}

TEST_F(TrainCli, MissingRecordingDirectoryIsBadInput) {
  const auto r = run("train --config " + (dir_ / "config.yaml").string() + " --recordings " +
                     (dir_ / "nowhere").string() + " --out " + (dir_ / "m.yaml").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("nowhere"));
  EXPECT_THAT(r.err, HasSubstr("does not exist"));
}

TEST_F(TrainCli, EmptyRecordingDirectoryIsBadInput) {
  const auto r = run(train_args("m.yaml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("expected at least one *.csv recording"));
  EXPECT_FALSE(fs::exists(dir_ / "m.yaml"));
}

TEST_F(TrainCli, BadRecordingNamesFileLineAndColumn) {
  write_trials();
  auto text = slurp(dir_ / "rec" / "n.csv");
  // Line 5 (the third row): break the ground truth field.
  std::vector<std::string> lines = test::lines_of(text);
  const auto comma = lines[4].find(',', lines[4].find(',') + 1);
  lines[4].replace(comma + 1, lines[4].find(',', comma + 1) - comma - 1, "juggling");
  std::ofstream out(dir_ / "rec" / "n.csv");
  for (const auto& l : lines) out << l << '\n';
  out.close();
  const auto r = run(train_args("m.yaml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("n.csv:5:"));
  EXPECT_THAT(r.err, HasSubstr("ground_truth"));
  EXPECT_THAT(r.err, HasSubstr("'juggling'"));
}

TEST_F(TrainCli, MissingConfigurationIsBadInput) {
  write_trials();
  const auto r = run("train --config " + (dir_ / "none.yaml").string() + " --recordings " +
                     (dir_ / "rec").string() + " --out " + (dir_ / "m.yaml").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("none.yaml"));
}

// ---------------------------------------------------------------------------------------------
// The committed reference (test/data/train/, docs/training.md): the recordings are regenerated
// by reference_trials() and must match the committed files byte for byte, and training them
// with the committed configuration must reproduce the committed model file byte for byte.
// TELEASSIST_UPDATE_TRAIN_REFERENCE=1 rewrites the committed files instead of comparing.

struct ReferenceTrial {
  const char* file;
  bool automatic;
  AL forced;
  std::uint64_t seed;
};
constexpr ReferenceTrial kReferenceTrials[] = {
    {"trial_1_auto.csv", true, AL::none, 1},
    {"trial_2_transportation.csv", false, AL::transportation, 2},
    {"trial_3_carrying.csv", false, AL::carrying, 3},
};

test::SyntheticParameters reference_parameters() {
  test::SyntheticParameters p;
  p.rate_hz = 16.0;  // a toy rate, so that the committed files stay small
  p.move_s = 0.25;
  p.hold_s = 0.625;
  return p;
}

TEST_F(TrainCli, CommittedReferenceRegeneratesByteIdentically) {
  const fs::path ref = fs::path(TELEASSIST_TEST_DATA_DIR) / "train";
  const bool update = std::getenv("TELEASSIST_UPDATE_TRAIN_REFERENCE") != nullptr;  // NOLINT
  fs::create_directories(dir_ / "regenerated");
  for (const auto& t : kReferenceTrials) {
    const auto rows = test::synthetic_trial(test::synthetic_schedule(1), t.automatic, t.forced,
                                            t.seed, reference_parameters());
    write_recording(dir_ / "regenerated" / t.file, rows);
    if (update) {
      fs::copy_file(dir_ / "regenerated" / t.file, ref / "recordings" / t.file,
                    fs::copy_options::overwrite_existing);
    }
    // Not EXPECT_EQ: a mismatch would print two whole recordings.
    EXPECT_TRUE(slurp(dir_ / "regenerated" / t.file) == slurp(ref / "recordings" / t.file))
        << t.file << " differs from its regeneration (docs/training.md: how to regenerate)";
  }
  const auto r = run("train --config " + (ref / "config.yaml").string() + " --recordings " +
                     (ref / "recordings").string() + " --out " + (dir_ / "models.yaml").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  if (update) {
    fs::copy_file(dir_ / "models.yaml", ref / "expected_models.yaml",
                  fs::copy_options::overwrite_existing);
  }
  const std::string expected = slurp(ref / "expected_models.yaml");
  ASSERT_FALSE(expected.empty());
  EXPECT_TRUE(slurp(dir_ / "models.yaml") == expected)
      << "expected_models.yaml differs from the model trained now (docs/training.md)";
  // And it is a valid model file.
  const auto set = read_model_file(ref / "expected_models.yaml");
  EXPECT_EQ(set.classifiers.size(), 1U);
}

}  // namespace
}  // namespace teleassist::classifier
