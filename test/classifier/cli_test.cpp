// `teleassist hmm …` and `teleassist check-config` as a user runs them: output formats of
// docs/cli.md, exit code 0 on success and 2 on bad input with a message naming the problem.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_fixture.hpp"
#include "teleassist/classifier_service/hmm.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "text_files.hpp"

namespace teleassist::classifier {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

namespace fs = std::filesystem;

using Result = test::CliResult;

using test::slurp;

using test::lines_of;

class Cli : public test::CliTest {
 protected:
  Cli() : CliTest(std::string(TELEASSIST_CLI)) {}
};

// Transportation never emits symbol 2: a sequence containing it is impossible (-inf).
constexpr const char* kModels = R"(format: teleassist-models/1
classifiers:
  - assistance: any
    models:
      - task: transportation
        states: 2
        symbols: 3
        initial: [0.6, 0.4]
        transition: [[0.7, 0.3], [0.4, 0.6]]
        emission: [[0.5, 0.5, 0.0], [0.9, 0.1, 0.0]]
        window: {median: 3, stddev: 1}
      - task: carrying
        states: 2
        symbols: 3
        initial: [0.5, 0.5]
        transition: [[0.5, 0.5], [0.5, 0.5]]
        emission: [[0.2, 0.3, 0.5], [0.3, 0.3, 0.4]]
        window: {median: 2, stddev: 0}
)";

TEST_F(Cli, HelpExitsZeroForEveryCommand) {
  for (const char* cmd :
       {"--help", "hmm --help", "hmm score --help", "hmm fit --help", "hmm classify --help",
        "hmm train --help", "hmm sample --help", "check-config --help"}) {
    const Result r = run(cmd);
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_THAT(r.out, HasSubstr("Usage")) << cmd;
  }
}

TEST_F(Cli, ScoreWritesOneRowPerSequenceAndTask) {
  const auto models = write("m.yaml", kModels);
  const auto seqs = write("s.txt", "0 1 0\n# comment\n0 2\n");
  const Result r = run("hmm score --models " + models.string() + " --sequences " + seqs.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = lines_of(r.out);
  ASSERT_EQ(rows.size(), 5U);
  EXPECT_EQ(rows[0], "sequence,task,log_likelihood");
  EXPECT_THAT(rows[1], StartsWith("0,transportation,"));
  EXPECT_THAT(rows[2], StartsWith("0,carrying,"));
  EXPECT_EQ(rows[3], "1,transportation,-inf");
  const ModelSet set = parse_model_file(kModels, "m.yaml");
  const double expected = log_likelihood(set.classifiers[0].models[1].hmm, SymbolSequence{0, 1, 0});
  EXPECT_NEAR(std::stod(rows[2].substr(rows[2].rfind(',') + 1)), expected,
              1e-12 * std::abs(expected));
  EXPECT_GE(rows[2].size() - rows[2].rfind(',') - 1, 13U);  // ≥ 12 significant digits
}

TEST_F(Cli, FitWithToleranceZeroRunsExactlyKStepsAndWritesTheModel) {
  const auto models = write("m.yaml", kModels);
  const auto seqs = write("s.txt", "0 1 2 2 1 0\n2 2 1\n0 0 2 1\n");
  const auto out = dir_ / "fitted.yaml";
  const Result r = run("hmm fit --models " + models.string() + " --task carrying --sequences " +
                       seqs.string() + " --iterations 7 --tolerance 0 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = lines_of(r.out);
  ASSERT_EQ(rows.size(), 9U);  // header + iterations 0..7
  EXPECT_EQ(rows[0], "iteration,total_log_likelihood");
  EXPECT_THAT(rows[8], StartsWith("7,"));
  // The written model equals the library's 7 Baum-Welch steps; the other task is untouched.
  ModelSet expected = parse_model_file(kModels, "m.yaml");
  BaumWelchOptions options;
  options.max_iterations = 7;
  options.tolerance = 0.0;
  baum_welch(expected.classifiers[0].models[1].hmm,
             std::vector<SymbolSequence>{{0, 1, 2, 2, 1, 0}, {2, 2, 1}, {0, 0, 2, 1}}, options);
  const ModelSet fitted = read_model_file(out);
  EXPECT_EQ(fitted.classifiers[0].models[1].hmm.emission,
            expected.classifiers[0].models[1].hmm.emission);
  EXPECT_EQ(fitted.classifiers[0].models[0].hmm.emission,
            expected.classifiers[0].models[0].hmm.emission);
}

TEST_F(Cli, ClassifyWritesOneRowPerSymbolWithRanking) {
  const auto models = write("m.yaml", kModels);
  const auto stream = write("stream.txt", "0 0 0\n2 2\n");
  const Result r = run("hmm classify --models " + models.string() + " --stream " + stream.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = lines_of(r.out);
  ASSERT_EQ(rows.size(), 6U);
  EXPECT_EQ(rows[0], "index,symbol,best,second,transportation,carrying");
  EXPECT_THAT(rows[1], StartsWith("0,0,transportation,carrying,"));
  EXPECT_THAT(rows[4], StartsWith("3,2,carrying,transportation,-inf,"));
  const Result raw = run("hmm classify --score raw --models " + models.string() + " --stream " +
                         stream.string() + " --output " + (dir_ / "c.csv").string());
  ASSERT_EQ(raw.exit_code, 0) << raw.err;
  EXPECT_EQ(lines_of(slurp(dir_ / "c.csv")).size(), 6U);
}

TEST_F(Cli, ClassifyWithTruthPrintsRecognitionRates) {
  const auto models = write("m.yaml", kModels);
  const auto stream = write("stream.txt", "0 0 0\n2 2\n");
  const auto truth = write("truth.txt", "transportation\ncarrying\n");
  const Result r = run("hmm classify --models " + models.string() + " --stream " + stream.string() +
                       " --truth " + truth.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("recognition rate all"));
  EXPECT_THAT(r.err, HasSubstr("100.00 % (5 of 5 symbols)"));
  const auto short_truth = write("short.txt", "transportation\n");
  const Result bad = run("hmm classify --models " + models.string() + " --stream " +
                         stream.string() + " --truth " + short_truth.string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("one task name per sequence line"));
}

TEST_F(Cli, TrainThenSampleRoundTrip) {
  const auto models = write("m.yaml", kModels);
  const Result a = run("hmm sample --models " + models.string() +
                       " --task carrying --count 20 --length-median 12 --length-stddev 3 --seed 4");
  const Result b = run("hmm sample --models " + models.string() +
                       " --task carrying --count 20 --length-median 12 --length-stddev 3 --seed 4");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(a.out, b.out);  // deterministic per seed
  EXPECT_EQ(lines_of(a.out).size(), 20U);
  const auto ca = write("ca.txt", a.out);
  const Result t = run("hmm sample --models " + models.string() +
                       " --task transportation --count 20 --length-median 12 --seed 5");
  const auto ct = write("ct.txt", t.out);
  const auto out = dir_ / "trained.yaml";
  const Result r =
      run("hmm train --symbols 3 --states 1,2 --restarts 2 --iterations 20 --seed 3 "
          "--sequences carrying=" +
          ca.string() + " --sequences transportation=" + ct.string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("train: chose states"));
  EXPECT_EQ(lines_of(r.out).size(), 5U);  // header + 2^2 combinations
  const ModelSet trained = read_model_file(out);
  ASSERT_EQ(trained.classifiers[0].models.size(), 2U);
  EXPECT_EQ(trained.classifiers[0].models[0].task, Task::carrying);
}

TEST_F(Cli, TrainTakesItsDefaultsFromTheConfiguration) {
  const auto models = write("m.yaml", kModels);
  const Result a = run("hmm sample --models " + models.string() +
                       " --task carrying --count 20 --length-median 10 --seed 4");
  const auto ca = write("ca.txt", a.out);
  const auto config =
      write("c.yaml",
            "scenario: {name: hard_drive}\n"
            "recognition:\n  features: {subranges: 2, signals: [human_force_norm]}\n"
            "  hmm: {state_candidates: [1, 2, 3], restarts: 1, max_iterations: 5}\n");
  const Result r = run("hmm train --config " + config.string() +
                       " --symbols 3 --sequences carrying=" + ca.string() + " --out " +
                       (dir_ / "t.yaml").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(lines_of(r.out).size(), 4U);  // header + one combination per configured state count
  const Result bad = run("hmm train --config " + (dir_ / "missing.yaml").string() +
                         " --symbols 3 --sequences carrying=" + ca.string() + " --out x.yaml");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("missing.yaml"));
}

TEST_F(Cli, BadInputExitsTwoAndNamesTheProblem) {
  const auto models = write("m.yaml", kModels);
  const auto seqs = write("s.txt", "0 1 7\n");
  struct Case {
    std::string args;
    std::string message;
  };
  const std::vector<Case> cases{
      {"hmm score --models /nonexistent.yaml --sequences " + seqs.string(), "/nonexistent.yaml"},
      {"hmm score --models " + models.string() + " --sequences " + seqs.string(),
       "s.txt:1:5: expected a symbol below the alphabet size 3, got '7'"},
      {"hmm score --models " + models.string(), "--sequences is required"},
      {"hmm score --models " + models.string() + " --sequences " + seqs.string() +
           " --assistance carrying",
       "--assistance: expected an assistance with a classifier"},
      {"hmm fit --models " + models.string() + " --task juggling --sequences " + seqs.string() +
           " --iterations 1 --out x.yaml",
       "--task: expected one of idle, transportation, positioning, carrying, got 'juggling'"},
      {"hmm fit --models " + models.string() + " --task positioning --sequences " + seqs.string() +
           " --iterations 1 --out x.yaml",
       "--task: expected a task with a model"},
      {"hmm fit --models " + models.string() + " --task carrying --sequences " + seqs.string() +
           " --iterations -3 --out x.yaml",
       "--iterations"},
      {"hmm fit --models " + models.string() + " --task carrying --sequences " + seqs.string() +
           " --iterations 3 --emission-floor 0.5 --out x.yaml",
       "--emission-floor: expected a floor below 1/M"},
      {"hmm classify --models " + models.string() + " --stream " + seqs.string() + " --score best",
       "--score"},
      {"hmm train --symbols 3 --sequences carrying " + std::string("--out x.yaml"),
       "--sequences: expected TASK=FILE"},
      {"hmm train --symbols 3 --states 0 --sequences carrying=" + seqs.string() + " --out x.yaml",
       "--states"},
      {"hmm train --symbols 3 --validation-fraction 1 --sequences carrying=" + seqs.string() +
           " --out x.yaml",
       "--validation-fraction"},
      {"hmm train --symbols 3 --sequences carrying=" + seqs.string() + " --out x.yaml",
       "s.txt:1:5: expected a symbol below the alphabet size 3"},
      {"hmm train --symbols 3 --sequences juggling=" + seqs.string() + " --out x.yaml",
       "--sequences: expected one of idle, transportation, positioning, carrying"},
      {"hmm train --symbols 8 --sequences carrying=" + seqs.string() +
           " --sequences carrying=" + seqs.string() + " --out x.yaml",
       "--sequences: expected each task once"},
      {"hmm sample --models " + models.string() + " --task carrying --count 0", "--count"},
      {"hmm sample --models " + models.string() + " --task carrying --length-median 0",
       "--length-median"},
      {"hmm classify --models " + models.string() + " --stream /nonexistent/stream.txt",
       "/nonexistent/stream.txt"},
      {"hmm train --symbols 3 --states 2,3 --validation-fraction 0 --sequences carrying=" +
           seqs.string() + " --out x.yaml",
       "--validation-fraction: expected a fraction above 0"},
      {"hmm sample --models " + models.string() + " --task carrying --length-stddev 1e300",
       "--length-stddev"},
      {"hmm fit --models " + models.string() + " --task carrying --sequences " + seqs.string() +
           " --iterations 3 --tolerance 2 --out x.yaml",
       "--tolerance"},
      {"hmm score --models " + models.string() + " --sequences /tmp", "got a directory"},
      {"hmm frobnicate", "subcommand"},
      {"check-config /nonexistent/config.yaml", "/nonexistent/config.yaml"},
  };
  for (const Case& c : cases) {
    const Result r = run(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.message)) << c.args;
  }
}

TEST_F(Cli, FitNeverOverwritesWithAHalfFile) {
  const auto models = write("m.yaml", kModels);
  const auto seqs = write("s.txt", "0 1 7\n");  // bad symbol: nothing may be written
  const auto out = write("existing.yaml", "keep me\n");
  const Result r = run("hmm fit --models " + models.string() + " --task carrying --sequences " +
                       seqs.string() + " --iterations 2 --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(slurp(out), "keep me\n");
}

TEST_F(Cli, CheckConfigPrintsTheResolvedShippedConfiguration) {
  const Result r =
      run(std::string("check-config ") + TELEASSIST_SOURCE_DIR + "/config/hard_drive.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("recognition"));
  EXPECT_THAT(r.out, HasSubstr("agreement"));
}

}  // namespace
}  // namespace teleassist::classifier
