// Evaluation metrics on synthetic recordings with known answers (DESIGN §3.6, AGR §3.2 Table 1,
// THMS §VI, OIR §3; definitions in docs/evaluation.md).

#include "teleassist/hil_mocks/evaluation.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "teleassist/config/error.hpp"
#include "text_files.hpp"
#include "trial_builder.hpp"

namespace teleassist::hil_mocks {
namespace {

using ipc::TaskId;
using test::TrialBuilder;
using ::testing::HasSubstr;

constexpr std::uint8_t kCT = TrialBuilder::id(TaskId::transportation);
constexpr std::uint8_t kCP = TrialBuilder::id(TaskId::positioning);
constexpr std::uint8_t kCA = TrialBuilder::id(TaskId::carrying);
constexpr std::uint8_t kIdle = TrialBuilder::id(TaskId::idle);

double rate(const TrialMetrics& m, Rate r) {
  const auto& v = m.rate_pct[static_cast<std::size_t>(r)];
  EXPECT_TRUE(v.has_value()) << rate_key(r);
  return v.value_or(-1.0);
}

// 10 s: transportation 0–5 s, positioning 5–10 s; one change at 5 s excludes [4.5, 5.5).
TrialBuilder ten_second_trial() {
  TrialBuilder b;
  b.phase(TaskId::transportation, 5.0).phase(TaskId::positioning, 5.0);
  b.raw(1.0, 2.0, kCA);  // carrying chosen in a constrained task: 1000 samples
  b.raw(4.4, 4.5, kCP);  // last 100 samples before the window: counted
  b.raw(4.5, 5.5, kCA);  // the whole window: not counted anywhere
  b.raw(5.5, 5.6, kCT);  // first 100 samples after the window: counted
  return b;
}

TEST(Evaluation, ClassificationRateExcludesHalfASecondAroundEveryChangeExactly) {
  const TrialMetrics m = evaluate_trial(ten_second_trial().trial(), LabelSource::raw);
  EXPECT_EQ(m.samples, 10000U);
  EXPECT_EQ(m.excluded_samples, 1000U);
  // CT: 4500 samples, 1100 wrong; CP: 4500 samples, 100 wrong.
  EXPECT_DOUBLE_EQ(rate(m, Rate::transportation), 100.0 * 3400.0 / 4500.0);
  EXPECT_DOUBLE_EQ(rate(m, Rate::positioning), 100.0 * 4400.0 / 4500.0);
  EXPECT_FALSE(m.rate_pct[static_cast<std::size_t>(Rate::carrying)].has_value());
  EXPECT_DOUBLE_EQ(rate(m, Rate::all), 100.0 * 7800.0 / 9000.0);
  // Only the 1000 carrying samples count against the safety-critical rate.
  EXPECT_DOUBLE_EQ(rate(m, Rate::carrying_during_constrained), 100.0 * 8000.0 / 9000.0);
  EXPECT_FALSE(m.rate_pct[static_cast<std::size_t>(Rate::idle)].has_value());
}

TEST(Evaluation, ExclusionWindowIsConfigurable) {
  const Trial t = ten_second_trial().trial();
  EvaluationOptions none;
  none.exclusion_s = 0.0;
  const TrialMetrics all_samples = evaluate_trial(t, LabelSource::raw, none);
  EXPECT_EQ(all_samples.excluded_samples, 0U);
  // CT [0, 5): 1000 + 100 + 500 wrong; CP [5, 10): 500 + 100 wrong.
  EXPECT_DOUBLE_EQ(rate(all_samples, Rate::transportation), 100.0 * 3400.0 / 5000.0);
  EXPECT_DOUBLE_EQ(rate(all_samples, Rate::positioning), 100.0 * 4400.0 / 5000.0);
  EXPECT_DOUBLE_EQ(rate(all_samples, Rate::carrying_during_constrained), 100.0 * 8000.0 / 10000.0);

  EvaluationOptions wide;
  wide.exclusion_s = 1.0;  // [4.0, 6.0): also hides the 100 samples on either side
  const TrialMetrics w = evaluate_trial(t, LabelSource::raw, wide);
  EXPECT_EQ(w.excluded_samples, 2000U);
  EXPECT_DOUBLE_EQ(rate(w, Rate::transportation), 100.0 * 3000.0 / 4000.0);
  EXPECT_DOUBLE_EQ(rate(w, Rate::positioning), 100.0);
}

TEST(Evaluation, EveryGroundTruthChangeOpensAWindowIncludingIdleAndUnknown) {
  TrialBuilder b;
  b.phase(TaskId::idle, 2.0).phase(TaskId::carrying, 3.0).phase(TaskId::idle, 2.0);
  b.for_range(6.0, 7.0, [](ipc::RecordingRow& r) { r.ground_truth = ipc::kNoLabel; });
  // Changes at 2 s, 5 s and 6 s: windows [1.5, 2.5), [4.5, 5.5), [5.5, 6.5) = 3000 samples.
  const TrialMetrics m = evaluate_trial(b.trial(), LabelSource::raw);
  EXPECT_EQ(m.excluded_samples, 3000U);
  EXPECT_DOUBLE_EQ(rate(m, Rate::carrying), 100.0);
}

TEST(Evaluation, IdleIsLeftOutUnlessAskedFor) {
  TrialBuilder b;
  b.phase(TaskId::idle, 2.0).phase(TaskId::carrying, 2.0);
  b.raw(0.0, 1.0, kCA);  // the classifier's label while nothing is grasped
  const TrialMetrics without = evaluate_trial(b.trial(), LabelSource::raw);
  EXPECT_DOUBLE_EQ(rate(without, Rate::all), 100.0);  // 1500 carrying samples only
  EXPECT_FALSE(without.rate_pct[static_cast<std::size_t>(Rate::idle)].has_value());

  EvaluationOptions with;
  with.include_idle = true;
  const TrialMetrics m = evaluate_trial(b.trial(), LabelSource::raw, with);
  EXPECT_DOUBLE_EQ(rate(m, Rate::idle), 100.0 * 500.0 / 1500.0);
  EXPECT_DOUBLE_EQ(rate(m, Rate::all), 100.0 * 2000.0 / 3000.0);
}

TEST(Evaluation, LabelSourcePicksTheColumn) {
  TrialBuilder b;
  b.phase(TaskId::positioning, 4.0);
  b.raw(0.0, 2.0, kCA);  // the correction fixed what T(1) got wrong
  EXPECT_DOUBLE_EQ(rate(evaluate_trial(b.trial(), LabelSource::raw), Rate::positioning), 50.0);
  EXPECT_DOUBLE_EQ(rate(evaluate_trial(b.trial(), LabelSource::corrected), Rate::positioning),
                   100.0);
  EXPECT_EQ(to_string(LabelSource::raw), "raw");
  EXPECT_EQ(to_string(LabelSource::corrected), "corrected");
}

TEST(Evaluation, NoLabelIsWrongButNotCarryingAndUnknownGroundTruthIsIgnored) {
  TrialBuilder b;
  b.phase(TaskId::transportation, 4.0);
  b.raw(0.0, 1.0, ipc::kNoLabel);  // no classification yet
  b.for_range(3.0, 4.0, [](ipc::RecordingRow& r) {
    r.ground_truth = ipc::kNoLabel;  // joystick not pressed
    r.raw_label = kCA;
  });
  EvaluationOptions o;
  o.exclusion_s = 0.0;
  const TrialMetrics m = evaluate_trial(b.trial(), LabelSource::raw, o);
  EXPECT_DOUBLE_EQ(rate(m, Rate::transportation), 100.0 * 2000.0 / 3000.0);
  EXPECT_DOUBLE_EQ(rate(m, Rate::carrying_during_constrained), 100.0);
}

TEST(Evaluation, CarryingDuringConstrainedCountsOnlyT4InT2OrT3) {
  TrialBuilder b;
  b.phase(TaskId::transportation, 2.0).phase(TaskId::carrying, 2.0);
  b.phase(TaskId::positioning, 2.0);
  b.raw(0.0, 0.5, kCP);  // wrong, but not carrying: safe
  b.raw(2.6, 3.4, kCT);  // carrying task mislabelled: not safety-critical
  b.raw(4.5, 4.9, kCA);  // carrying during positioning, 400 samples
  const TrialMetrics m = evaluate_trial(b.trial(), LabelSource::raw);
  // T2/T3 samples outside the windows [1.5, 2.5) and [3.5, 4.5): 1500 + 1500.
  EXPECT_DOUBLE_EQ(rate(m, Rate::carrying_during_constrained), 100.0 * 2600.0 / 3000.0);
  EXPECT_DOUBLE_EQ(rate(m, Rate::transportation), 100.0 * 1000.0 / 1500.0);
  EXPECT_DOUBLE_EQ(rate(m, Rate::carrying), 100.0 * 200.0 / 1000.0);
  EXPECT_DOUBLE_EQ(rate(m, Rate::positioning), 100.0 * 1100.0 / 1500.0);
}

TEST(Evaluation, PerIntentionMajorityAfterTheFirstHalfSecond) {
  TrialBuilder b;
  b.phase(TaskId::transportation, 2.0);  // [0, 2)
  b.phase(TaskId::positioning, 2.0);     // [2, 4)
  b.phase(TaskId::carrying, 1.5);        // [4, 5.5)
  b.phase(TaskId::transportation, 0.3);  // [5.5, 5.8): too short to judge
  b.phase(TaskId::idle, 1.0);            // [5.8, 6.8): not an intention by default
  b.raw(0.0, 0.5, kCA);                  // wrong only while settling: correct verdict
  b.raw(0.5, 1.2, kCP);                  // 700 of 1500 wrong: still a majority for CT
  b.raw(2.5, 3.4, kCT);                  // 900 of 1500: CP segment recognised as CT
  b.raw(4.5, 5.0, kCP);                  // 500 CP vs 500 CA: a tie is no recognition
  const TrialMetrics m = evaluate_trial(b.trial(), LabelSource::raw);
  ASSERT_EQ(m.segments.size(), 3U);
  EXPECT_EQ(m.segments[0].recognised, kCT);
  EXPECT_EQ(m.segments[1].recognised, kCT);
  EXPECT_EQ(m.segments[2].recognised, ipc::kNoLabel);
  EXPECT_DOUBLE_EQ(m.segments[1].start_s, 2.0);
  EXPECT_DOUBLE_EQ(m.segments[1].end_s, 3.999);
  EXPECT_EQ(m.intentions_overall.segments, 3U);
  EXPECT_EQ(m.intentions_overall.correct, 1U);
  EXPECT_EQ(m.intentions_overall.skipped, 1U);
  EXPECT_EQ(m.intentions[kCT].segments, 1U);
  EXPECT_EQ(m.intentions[kCT].skipped, 1U);
  EXPECT_EQ(m.intentions[kCT].correct, 1U);
  EXPECT_EQ(m.intentions[kCP].correct, 0U);
  EXPECT_EQ(m.intentions[kIdle].segments, 0U);
  EXPECT_DOUBLE_EQ(m.intentions_overall.rate_pct().value(), 100.0 / 3.0);
  EXPECT_FALSE(m.intentions[kIdle].rate_pct().has_value());

  EvaluationOptions o;
  o.include_idle = true;
  o.intention_settle_s = 0.2;  // the 0.3 s segment is judged now; CT's [0.2, 0.5) is wrong too
  const TrialMetrics with = evaluate_trial(b.trial(), LabelSource::raw, o);
  EXPECT_EQ(with.intentions_overall.segments, 5U);
  EXPECT_EQ(with.intentions_overall.skipped, 0U);
  EXPECT_EQ(with.intentions[kIdle].correct, 1U);
  // CT [0.2, 2): 300 CA + 700 CP wrong, 800 CT: still the plurality. CP [2.2, 4): 900 CT vs
  // 900 CP, a tie. CA [4.2, 5.5): 800 CA vs 500 CP.
  EXPECT_EQ(with.segments[0].recognised, kCT);
  EXPECT_EQ(with.segments[1].recognised, ipc::kNoLabel);
  EXPECT_EQ(with.segments[2].recognised, kCA);
  EXPECT_EQ(with.intentions_overall.correct, 4U);
}

TEST(Evaluation, TaskPerformanceOnConstructedForces) {
  TrialBuilder b;
  b.phase(TaskId::idle, 1.0, {0.0, 0.0, 50.0});
  b.phase(TaskId::transportation, 2.0, {3.0, 4.0, 0.0}, {0.0, 0.0, -2.0});  // |f_h| 5, |f_e| 2
  b.phase(TaskId::idle, 1.0, {0.0, 0.0, 100.0}, {0.0, 30.0, 0.0});  // regrasp: not task forces
  b.phase(TaskId::carrying, 1.0, {0.0, 0.0, 10.0});
  b.phase(TaskId::idle, 0.5);
  const TrialMetrics m = evaluate_trial(b.trial(), LabelSource::raw);
  // From the first task sample (1.000 s) to the last (4.999 s) plus one period.
  EXPECT_NEAR(m.performance.tct_s.value(), 4.0, 1e-9);
  EXPECT_NEAR(m.performance.mfh_n.value(), (2000.0 * 5.0 + 1000.0 * 10.0) / 3000.0, 1e-9);
  EXPECT_NEAR(m.performance.mfe_n.value(), 2000.0 * 2.0 / 3000.0, 1e-9);
  const auto& ct = m.per_task[kCT];
  EXPECT_NEAR(ct.tct_s.value(), 2.0, 1e-9);
  EXPECT_NEAR(ct.mfh_n.value(), 5.0, 1e-12);
  EXPECT_NEAR(ct.mfe_n.value(), 2.0, 1e-12);
  EXPECT_NEAR(m.per_task[kCA].tct_s.value(), 1.0, 1e-9);
  EXPECT_NEAR(m.per_task[kCA].mfh_n.value(), 10.0, 1e-12);
  EXPECT_NEAR(m.per_task[kCA].mfe_n.value(), 0.0, 1e-12);
  EXPECT_FALSE(m.per_task[kCP].tct_s.has_value());
  EXPECT_FALSE(m.per_task[kIdle].mfh_n.has_value());

  TrialBuilder idle_only;
  idle_only.phase(TaskId::idle, 1.0);
  const TrialMetrics none = evaluate_trial(idle_only.trial(), LabelSource::raw);
  EXPECT_FALSE(none.performance.tct_s.has_value());
  EXPECT_FALSE(none.rate_pct[static_cast<std::size_t>(Rate::all)].has_value());
}

TEST(Evaluation, StatisticIsMeanAndSampleStd) {
  const Statistic s = statistic({1.0, 2.0, 3.0, 4.0});
  EXPECT_EQ(s.count, 4U);
  EXPECT_DOUBLE_EQ(s.mean.value(), 2.5);
  EXPECT_DOUBLE_EQ(s.std.value(), std::sqrt(5.0 / 3.0));
  const Statistic one = statistic({7.0});
  EXPECT_DOUBLE_EQ(one.mean.value(), 7.0);
  EXPECT_FALSE(one.std.has_value());
  EXPECT_FALSE(statistic({}).mean.has_value());
}

// A positioning trial whose raw label is right for `pct` % of its 10 s (no change, no window).
Trial positioning_trial(double pct, std::string name) {
  TrialBuilder b;
  b.phase(TaskId::positioning, 10.0);
  b.raw(0.0, 10.0 * (100.0 - pct) / 100.0, kCA);
  return b.trial(std::move(name));
}

TEST(Evaluation, GroupAggregatesOverTrialsAndSkipsUndefinedRates) {
  std::vector<Trial> trials = {positioning_trial(100.0, "a"), positioning_trial(50.0, "b"),
                               positioning_trial(75.0, "c")};
  const auto g = evaluate_group(trials, LabelSource::raw);
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(g->trials.size(), 3U);
  const Statistic& cp = g->rates[static_cast<std::size_t>(Rate::positioning)];
  EXPECT_EQ(cp.count, 3U);
  EXPECT_NEAR(cp.mean.value(), 75.0, 1e-9);
  EXPECT_NEAR(cp.std.value(), 25.0, 1e-9);
  EXPECT_NEAR(g->rates[static_cast<std::size_t>(Rate::carrying_during_constrained)].mean.value(),
              75.0, 1e-9);
  // No trial has transportation samples: no mean, count 0.
  EXPECT_EQ(g->rates[static_cast<std::size_t>(Rate::transportation)].count, 0U);
  EXPECT_FALSE(g->rates[static_cast<std::size_t>(Rate::transportation)].mean.has_value());
  // One segment per trial, judged from 0.5 s on: the 50 % trial has 4500 CA vs 5000 CP there.
  EXPECT_EQ(g->intentions_overall.segments, 3U);
  EXPECT_EQ(g->intentions_overall.correct, 3U);
  EXPECT_NEAR(g->intention_rate_pct.mean.value(), 100.0, 1e-9);
  EXPECT_NEAR(g->performance.tct_s.mean.value(), 10.0, 1e-9);
  EXPECT_NEAR(g->performance.tct_s.std.value(), 0.0, 1e-9);
  EXPECT_FALSE(evaluate_group({}, LabelSource::raw).has_value());
}

TEST(Evaluation, GoalsCompareCorrectionWithClassicalAndThePaper) {
  EvaluationInput in;
  in.classical = {positioning_trial(80.0, "c1"), positioning_trial(90.0, "c2")};
  in.correction = {positioning_trial(96.0, "n1"), positioning_trial(98.0, "n2")};
  for (Trial& t : in.correction) {
    for (auto& row : t.rows) row.corrected_label = row.raw_label;
  }
  const EvaluationResult r = evaluate(in);
  ASSERT_TRUE(r.classical && r.correction);
  EXPECT_FALSE(r.assisted.has_value());
  EXPECT_EQ(r.trials(), 2U);
  EXPECT_EQ(r.correction->label, LabelSource::corrected);
  EXPECT_TRUE(r.goals.correction_beats_classical_all.value());
  EXPECT_TRUE(r.goals.correction_beats_classical_carrying_during_constrained.value());
  EXPECT_TRUE(r.goals.correction_all_at_least_paper.value());  // 97 ≥ 87.74
  EXPECT_TRUE(r.goals.correction_carrying_during_constrained_at_least_paper.value());
  EXPECT_FALSE(r.goals.assisted_mfh_below_unassisted.has_value());

  EvaluationInput worse;
  worse.classical = {positioning_trial(90.0, "c")};
  worse.correction = {positioning_trial(85.0, "n")};
  for (auto& row : worse.correction[0].rows) row.corrected_label = row.raw_label;
  const EvaluationResult w = evaluate(worse);
  EXPECT_FALSE(w.goals.correction_beats_classical_all.value());
  EXPECT_FALSE(w.goals.correction_all_at_least_paper.value());  // 85 < 87.74
  EXPECT_FALSE(w.goals.correction_carrying_during_constrained_at_least_paper.value());

  EvaluationInput only_correction;
  only_correction.correction = worse.correction;
  const EvaluationResult c = evaluate(only_correction);
  EXPECT_FALSE(c.goals.correction_beats_classical_all.has_value());
  EXPECT_TRUE(c.goals.correction_all_at_least_paper.has_value());
}

TEST(Evaluation, AssistedAgainstUnassistedForces) {
  TrialBuilder assisted;
  assisted.phase(TaskId::transportation, 1.0, {0.0, 0.0, 4.0}, {0.0, 0.0, 1.0});
  TrialBuilder unassisted;
  unassisted.phase(TaskId::transportation, 1.0, {0.0, 0.0, 6.0}, {0.0, 0.0, 0.5});
  EvaluationInput in;
  in.assisted = {assisted.trial("a")};
  in.unassisted = {unassisted.trial("u")};
  const EvaluationResult r = evaluate(in);
  EXPECT_TRUE(r.goals.assisted_mfh_below_unassisted.value());
  EXPECT_FALSE(r.goals.assisted_mfe_below_unassisted.value());
  EXPECT_NEAR(r.assisted->performance.mfh_n.mean.value(), 4.0, 1e-12);
  EXPECT_NEAR(r.unassisted->performance.mfe_n.mean.value(), 0.5, 1e-12);
}

TEST(Evaluation, EmptyOrNonIncreasingTrialsAreRejectedByName) {
  try {
    (void)evaluate_trial(Trial{"empty.csv", {}}, LabelSource::raw);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("empty.csv: expected at least one recorded sample"));
  }
  TrialBuilder b;
  b.phase(TaskId::carrying, 0.01);
  Trial t = b.trial("back.csv");
  t.rows[5].time_s = t.rows[4].time_s;
  try {
    (void)evaluate_trial(t, LabelSource::raw);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("back.csv: sample 6: expected time_s to increase"));
  }
}

class ReadTrials : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("teleassist_read_trials_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(ReadTrials, SortedCsvFilesOneTrialEach) {
  TrialBuilder b;
  b.phase(TaskId::carrying, 0.2);
  b.write(dir_ / "b.csv");
  TrialBuilder a;
  a.phase(TaskId::positioning, 0.1);
  a.write(dir_ / "a.csv");
  std::ofstream(dir_ / "notes.txt") << "not a recording\n";
  const auto trials = read_trials(dir_, "--classical");
  ASSERT_EQ(trials.size(), 2U);
  EXPECT_EQ(std::filesystem::path(trials[0].name).filename(), "a.csv");
  EXPECT_EQ(trials[0].rows, a.rows());
  EXPECT_EQ(trials[1].rows, b.rows());
}

TEST_F(ReadTrials, MissingEmptyAndBadDirectoriesNameTheOption) {
  const auto message = [](const std::filesystem::path& d) {
    try {
      (void)read_trials(d, "--correction");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_THAT(message(dir_ / "missing"), HasSubstr("--correction: expected a directory of "
                                                   "recordings, got '"));
  EXPECT_THAT(message(dir_ / "missing"), HasSubstr("which does not exist"));
  std::ofstream(dir_ / "file.csv") << "x\n";
  EXPECT_THAT(message(dir_ / "file.csv"), HasSubstr("which is not a directory"));
  std::filesystem::create_directories(dir_ / "empty");
  std::ofstream(dir_ / "empty" / "readme.txt") << "nothing\n";
  EXPECT_THAT(message(dir_ / "empty"),
              HasSubstr("--correction: expected at least one *.csv recording in"));
}

TEST_F(ReadTrials, RecordingWithoutSamplesIsRejectedByName) {
  TrialBuilder none;  // the format line and the header, no row
  none.write(dir_ / "header_only.csv");
  try {
    (void)read_trials(dir_, "--classical");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("header_only.csv: expected at least one recorded sample"));
  }
}

TEST_F(ReadTrials, MalformedRecordingNamesFileAndLine) {
  TrialBuilder b;
  b.phase(TaskId::carrying, 0.005);
  b.write(dir_ / "bad.csv");
  std::string text = test::slurp(dir_ / "bad.csv");
  // Line 4 = the second row: its ground truth becomes an unknown task name.
  std::size_t pos = 0;
  for (int line = 1; line < 4; ++line) pos = text.find('\n', pos) + 1;
  const std::size_t comma = text.find(',', text.find(',', pos) + 1);
  text.replace(comma + 1, text.find(',', comma + 1) - comma - 1, "flying");
  std::ofstream(dir_ / "bad.csv") << text;
  try {
    (void)read_trials(dir_, "--classical");
    FAIL() << "no exception";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.csv:4:"));
    EXPECT_THAT(e.what(), HasSubstr("ground_truth"));
  }
}

}  // namespace
}  // namespace teleassist::hil_mocks

namespace teleassist::hil_mocks {
namespace {

// Safety per trial (docs/evaluation.md): the largest |f_e| and |ẋ_s|, every rising edge of
// safe_stop counted, the causes of the first stop named.
TEST(TrialSafety, TakesTheMaximaCountsTheStopsAndNamesTheFirstCauses) {
  std::vector<ipc::RecordingRow> rows(6);
  rows[1].environment_force_n = {3.0, 4.0, 0.0};              // |f_e| = 5
  rows[2].slave_velocity_m_per_s = {0.0, 0.6, 0.8};           // |ẋ_s| = 1
  rows[2].slave_command_velocity_m_per_s = {0.0, 0.3, 0.4};   // 0.5 commanded
  rows[1].master_command_velocity_m_per_s = {0.0, 0.0, 0.7};  // 0.7 commanded: the max
  rows[1].network_energy_j = 2.0;
  rows[2].network_energy_j = -0.25;  // the minimum
  rows[2].master_port_energy_j = -1.5;
  rows[1].scaled_network_energy_j = -0.5;  // the scaled minimum, elsewhere than the plain one
  rows[2].scaled_network_energy_j = 0.25;
  rows[3].safe_stop = true;
  rows[3].safety_causes = (1U << 2) | (1U << 3);  // environment_force | velocity
  rows[4].safe_stop = true;                       // the same stop
  rows[4].safety_causes = 1U << 12;
  rows[5].safe_stop = false;
  std::vector<ipc::RecordingRow> again = rows;
  again.push_back(rows[4]);  // a second stop
  const TrialSafety t = trial_safety(rows, false, "operator x");
  EXPECT_DOUBLE_EQ(t.max_environment_force_n, 5.0);
  EXPECT_DOUBLE_EQ(t.max_slave_speed_m_per_s, 1.0);
  EXPECT_DOUBLE_EQ(t.max_commanded_speed_m_per_s, 0.7);
  EXPECT_DOUBLE_EQ(t.min_network_energy_j, -0.25);
  EXPECT_DOUBLE_EQ(t.min_scaled_network_energy_j, -0.5);
  EXPECT_DOUBLE_EQ(t.min_master_port_energy_j, -1.5);
  EXPECT_EQ(t.safe_stops, 1U);
  EXPECT_EQ(t.causes, "environment_force|velocity");
  EXPECT_EQ(t.operator_header, "operator x");
  EXPECT_FALSE(t.finished);
  EXPECT_EQ(trial_safety(again, false, "").safe_stops, 2U);
  const TrialSafety clean = trial_safety(std::vector<ipc::RecordingRow>(3), true, "");
  EXPECT_EQ(clean.safe_stops, 0U);
  EXPECT_TRUE(clean.causes.empty());
  const GroupSafety g{"correction", {t, clean}};
  EXPECT_EQ(g.finished(), 1U);
  EXPECT_EQ(g.trials_with_safe_stop(), 1U);
}

}  // namespace
}  // namespace teleassist::hil_mocks
