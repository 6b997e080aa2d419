// The training pipeline (training_pipeline.hpp, docs/training.md) on deterministic synthetic
// recordings (training_synthetic.hpp) whose ground truth is known: thresholds between the level
// clusters, hysteresis from the steady-state noise only, one sequence per task execution,
// agreement thresholds between correct- and wrong-assistance peaks, pooled vs per-assistance
// classifiers, model file round trip, recognition of held-out data, determinism, error paths.

#include "teleassist/classifier_service/training_pipeline.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "teleassist/classifier_service/hmm.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/config/error.hpp"
#include "teleassist/config/loader.hpp"
#include "training_synthetic.hpp"

namespace teleassist::classifier {
namespace {

namespace fs = std::filesystem;
using test::SyntheticParameters;
using ::testing::HasSubstr;
using AL = config::AssistanceLaw;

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

config::Configuration test_config() {
  return config::load_configuration_from_string(kConfig, "train_test.yaml");
}

TrainingOptions test_options() {
  TrainingOptions o;
  o.transition_exclusion_s = 0.25;
  return o;
}

TrainingTrial trial(const std::string& name, bool automatic, AL forced, std::uint64_t seed,
                    int rounds = 2, const SyntheticParameters& p = {}) {
  const auto rows =
      test::synthetic_trial(test::synthetic_schedule(rounds), automatic, forced, seed, p);
  return make_training_trial(name, rows);
}

// Forced none / transportation / carrying (two trials each) and two automatic trials.
std::vector<TrainingTrial> mixed_trials(std::uint64_t seed_base = 100) {
  std::vector<TrainingTrial> v;
  v.push_back(trial("a0.csv", true, AL::none, seed_base + 0));
  v.push_back(trial("a1.csv", true, AL::none, seed_base + 1));
  v.push_back(trial("n0.csv", false, AL::none, seed_base + 2));
  v.push_back(trial("n1.csv", false, AL::none, seed_base + 3));
  v.push_back(trial("t0.csv", false, AL::transportation, seed_base + 4));
  v.push_back(trial("t1.csv", false, AL::transportation, seed_base + 5));
  v.push_back(trial("c0.csv", false, AL::carrying, seed_base + 6));
  v.push_back(trial("c1.csv", false, AL::carrying, seed_base + 7));
  return v;
}

TEST(TrainingPipeline, ThresholdsLieBetweenTheLevelClustersOfEveryTask) {
  const auto trials = mixed_trials();
  const std::vector<Task> tasks{Task::transportation, Task::positioning, Task::carrying};
  const auto th = training_thresholds(trials, tasks, 3, config::KMeansParameters{});
  ASSERT_EQ(th.size(), 2U);
  for (const auto& signal : th) {
    ASSERT_EQ(signal.size(), 2U);
    // Clusters at 0, 10, 20 with σ ≤ 1: the midpoints are 5 and 15 up to the noise spread.
    EXPECT_GT(signal[0], 3.0);
    EXPECT_LT(signal[0], 7.0);
    EXPECT_GT(signal[1], 13.0);
    EXPECT_LT(signal[1], 17.0);
  }
}

TEST(TrainingPipeline, ThresholdsNameSignalAndTaskWithoutData) {
  const auto trials = mixed_trials();
  // Idle holds level 0 only: one cluster value region, but noise gives distinct values; a task
  // that never occurs has no data at all.
  std::vector<TrainingTrial> only_auto{trials[0]};
  only_auto[0].ground_truth.assign(only_auto[0].rows(), 1);  // everything transportation
  const std::vector<Task> tasks{Task::transportation, Task::carrying};
  try {
    (void)training_thresholds(only_auto, tasks, 3, config::KMeansParameters{});
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("signal 0, task 'carrying'"));
  }
}

TEST(TrainingPipeline, SteadyStateWindowsAreSlowRunsWithinOneSegment) {
  TrainingTrial t;
  t.name = "w.csv";
  t.signal_count = 1;
  // gt:    1 1 1 1 1 1 1 1 | 2 2 2 2 | unknown 0 0 0
  // speed: 0 0 0 1 0 0 0 0 | 0 0 0 0 | 0       0 0 0
  t.ground_truth = {1, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, ipc::kNoLabel, 0, 0, 0};
  t.master_speed_m_per_s = {0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  t.assistance.assign(t.ground_truth.size(), AL::none);
  t.signals.assign(t.ground_truth.size(), 0.0);
  t.interactive_force_n.assign(t.ground_truth.size(), {});
  t.interactive_acceleration_m_per_s2.assign(t.ground_truth.size(), {});
  const auto w = steady_state_windows(t, 0, 0.5, 3);
  ASSERT_EQ(w.size(), 4U);
  EXPECT_EQ(w[0].begin, 0U);
  EXPECT_EQ(w[0].end, 3U);
  EXPECT_EQ(w[1].begin, 4U);
  EXPECT_EQ(w[1].end, 8U);  // stops at the ground-truth change, not merged with the next run
  EXPECT_EQ(w[2].begin, 8U);
  EXPECT_EQ(w[2].end, 12U);
  EXPECT_EQ(w[3].begin, 13U);  // the unknown row is not part of any window
  EXPECT_EQ(w[3].end, 16U);
  EXPECT_EQ(w[3].task, Task::idle);
  EXPECT_TRUE(steady_state_windows(t, 0, 0.5, 5).empty());
}

TEST(TrainingPipeline, HysteresisComesFromTheSteadyStateNoiseOnly) {
  SyntheticParameters quiet;
  SyntheticParameters loud;
  loud.sigma_move = 5.0;  // only the moving phases are noisier
  const std::vector<TrainingTrial> a{trial("q.csv", true, AL::none, 7, 2, quiet)};
  const std::vector<TrainingTrial> b{trial("l.csv", true, AL::none, 7, 2, loud)};
  config::HysteresisParameters p;   // 1.5 × variance (THMS)
  const std::size_t min_rows = 13;  // 0.2 s at 64 Hz
  const auto ha = steady_state_hysteresis(a, p, 0.01, min_rows);
  const auto hb = steady_state_hysteresis(b, p, 0.01, min_rows);
  ASSERT_EQ(ha.hysteresis.size(), 2U);
  EXPECT_GT(ha.windows, 20U);
  for (std::size_t d = 0; d < 2; ++d) {
    // σ_hold = 0.25: 1.5 σ² = 0.094; at level 0 the norm folds the noise (variance 0.36 σ²).
    EXPECT_GT(ha.hysteresis[d], 0.3 * 1.5 * 0.0625);
    EXPECT_LT(ha.hysteresis[d], 1.1 * 1.5 * 0.0625);
    // The moving phases do not enter: the same windows and the same samples.
    EXPECT_EQ(ha.hysteresis[d], hb.hysteresis[d]);
  }
  EXPECT_EQ(ha.samples, hb.samples);

  p.statistic = config::HysteresisStatistic::stddev;
  p.factor = 2.0;
  const auto hs = steady_state_hysteresis(a, p, 0.01, min_rows);
  for (std::size_t d = 0; d < 2; ++d) {
    EXPECT_NEAR(hs.hysteresis[d], 2.0 * std::sqrt(ha.hysteresis[d] / 1.5), 1e-12);
  }
}

TEST(TrainingPipeline, HysteresisWithoutSteadyStateIsAnError) {
  const std::vector<TrainingTrial> a{trial("q.csv", true, AL::none, 7)};
  try {
    (void)steady_state_hysteresis(a, config::HysteresisParameters{}, 0.01, 100000);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("no steady-state window"));
    EXPECT_THAT(e.what(), HasSubstr("hysteresis.values"));
  }
}

FeatureModel features_of(const std::vector<TrainingTrial>& trials) {
  FeatureModel f;
  f.signals = {"human_force_norm", "environment_force_norm"};
  f.subranges = 3;
  const std::vector<Task> tasks{Task::transportation, Task::positioning, Task::carrying};
  f.thresholds = training_thresholds(trials, tasks, 3, config::KMeansParameters{});
  f.hysteresis = {0.1, 0.1};
  return f;
}

TEST(TrainingPipeline, OneSequencePerTaskExecution) {
  const auto trials = mixed_trials();
  const auto f = features_of(trials);
  const std::vector<Task> tasks{Task::transportation, Task::positioning, Task::carrying};
  const auto cut = cut_sequences(trials, f, tasks, false, 2);
  // 8 trials × 2 rounds × 3 tasks; 7 idle segments per trial are not modelled.
  EXPECT_EQ(cut.segments, 48U);
  EXPECT_EQ(cut.sequences.size(), 48U);
  EXPECT_EQ(cut.skipped_short, 0U);
  EXPECT_EQ(cut.skipped_tasks, 56U);
  for (const auto& s : cut.sequences) {
    EXPECT_EQ(s.assistance, Assistance::any);
    // 4 phases, each changing at least one level: at least 3 events (the first phase may keep
    // the levels of the idle before it).
    EXPECT_GE(s.symbols.size(), 3U);
    for (const Symbol sym : s.symbols) EXPECT_LT(sym, 16U);
  }
  const auto strict = cut_sequences(trials, f, tasks, false, 1000);
  EXPECT_TRUE(strict.sequences.empty());
  EXPECT_EQ(strict.skipped_short, 48U);
  // With an idle HMM the idle segments become sequences too (some have no level change).
  const std::vector<Task> with_idle{Task::idle, Task::transportation, Task::positioning,
                                    Task::carrying};
  const auto idle = cut_sequences(trials, f, with_idle, false, 1);
  EXPECT_EQ(idle.segments, 48U + 56U);
  EXPECT_EQ(idle.skipped_tasks, 0U);
}

TEST(TrainingPipeline, PerAssistanceCutsAlsoAtAssistanceChanges) {
  auto t = trial("x.csv", false, AL::none, 3, 1);
  // Switch the assistance in the middle of the first transportation segment.
  const auto segs = task_segments(t, 0, false);
  ASSERT_EQ(segs[1].task, Task::transportation);
  const std::size_t mid = (segs[1].begin + segs[1].end) / 2;
  for (std::size_t i = mid; i < segs[1].end; ++i) t.assistance[i] = AL::transportation;
  const std::vector<TrainingTrial> trials{t};
  EXPECT_EQ(task_segments(t, 0, true).size(), segs.size() + 1);
  const auto f = features_of(mixed_trials());
  const std::vector<Task> tasks{Task::transportation, Task::positioning, Task::carrying};
  const auto pooled = cut_sequences(trials, f, tasks, false, 1);
  const auto split = cut_sequences(trials, f, tasks, true, 1);
  EXPECT_EQ(pooled.segments, 3U);
  EXPECT_EQ(split.segments, 4U);
  ASSERT_GE(split.sequences.size(), 2U);
  EXPECT_EQ(split.sequences[0].assistance, Assistance::none);
  EXPECT_EQ(split.sequences[1].assistance, Assistance::transportation);
  EXPECT_EQ(split.sequences[1].segment_begin, mid);
}

TEST(TrainingPipeline, SeparatingThresholdLiesAboveEveryCorrectPeak) {
  const std::vector<double> correct{1.0, 2.0, 3.0};
  const std::vector<double> wrong{10.0, 11.0};
  const auto t = separating_threshold(correct, wrong);
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(t->threshold, 6.5);
  EXPECT_DOUBLE_EQ(t->balanced_accuracy, 1.0);
  // Overlap: one wrong peak among the correct ones; the best cut still isolates the rest.
  const std::vector<double> wrong2{2.5, 10.0, 11.0};
  const auto t2 = separating_threshold(correct, wrong2);
  ASSERT_TRUE(t2);
  EXPECT_DOUBLE_EQ(t2->threshold, 6.5);
  EXPECT_NEAR(t2->balanced_accuracy, 0.5 * (1.0 + 2.0 / 3.0), 1e-12);
  EXPECT_FALSE(separating_threshold(correct, {}));
  EXPECT_FALSE(separating_threshold({}, wrong));
  // Wrong peaks below the correct ones: no threshold makes DC fire on the wrong ones only.
  const std::vector<double> low{0.1, 0.2};
  EXPECT_FALSE(separating_threshold(correct, low));
  // Wrong executions that look like correct ones (CT's law during CP: peaks < 2 N) and ones far
  // above (CT's law during carrying: 45 N). A balanced-accuracy optimum would cut at 2.55, among
  // the correct peaks, and fire under the correct assistance; AGR §2.5 separates the wrong peaks
  // "considerably above" the correct ones: DT between 9 and 20.
  const std::vector<double> correct_with_tail{1.0, 2.0, 3.0, 9.0};
  const std::vector<double> bimodal{2.5, 2.6, 2.7, 20.0};
  const auto t3 = separating_threshold(correct_with_tail, bimodal);
  ASSERT_TRUE(t3);
  EXPECT_DOUBLE_EQ(t3->threshold, 14.5);
  EXPECT_DOUBLE_EQ(t3->balanced_accuracy, 0.5 * (1.0 + 0.25));
}

TEST(TrainingPipeline, AgreementThresholdsSeparateCorrectFromWrongAssistance) {
  const auto trials = mixed_trials();
  const auto cfg = test_config();
  const auto r = agreement_thresholds(trials, cfg, 16);
  ASSERT_EQ(r.criteria.size(), 5U);  // CT, CP, CA x/y/z
  const auto& ct = r.criteria[0];
  EXPECT_EQ(ct.name, "transportation");
  // Forced transportation: 2 trials × 2 rounds × (1 correct transportation, 2 wrong).
  EXPECT_EQ(ct.correct_segments, 4U + 4U);  // + the automatic trials' transportation segments
  EXPECT_EQ(ct.wrong_segments, 8U);
  ASSERT_TRUE(ct.learnt);
  EXPECT_DOUBLE_EQ(ct.learnt->balanced_accuracy, 1.0);
  // Correct peaks 4 + |N(0,1)| (below ~8), wrong peaks ≥ 25.
  EXPECT_GT(*r.thresholds.transportation_interactive_force_n, 8.0);
  EXPECT_LT(*r.thresholds.transportation_interactive_force_n, 25.0);
  // Positioning ran only under its own law: nothing to separate, the configured value stays.
  const auto& cp = r.criteria[1];
  EXPECT_EQ(cp.wrong_segments, 0U);
  EXPECT_FALSE(cp.learnt);
  EXPECT_DOUBLE_EQ(*r.thresholds.positioning_interactive_force_n, 19.8);
  const auto& ca = *r.thresholds.carrying_interactive_acceleration_m_per_s2;
  for (std::size_t k = 0; k < 3; ++k) {
    ASSERT_TRUE(r.criteria[2 + k].learnt);
    EXPECT_GT(ca[k], 0.25 + 0.5);
    EXPECT_LT(ca[k], 2.0);
  }
}

// AGR §2.5 in a plant where the criterion is inverted: CA's interactive acceleration is high
// under the correct (carrying) assistance and low when carrying's law runs during CT or CP. No
// DT detects wrong assistance better than chance (the best balanced accuracy over every
// candidate DT is 50 %), so the criterion is switched off: DT = kSwitchedOffFactor × the largest
// correct peak, which DC never reaches in correct use. The former rule (1.2 × the largest correct
// peak of forced-assistance training) still fired in 192 of 208 correction episodes of the
// closed loop, all in correct carrying (docs/decisions.md). Separable data still gets the
// separating DT with its balanced accuracy.
TEST(TrainingPipeline, AnInvertedAgreementCriterionIsSwitchedOff) {
  SyntheticParameters inverted;
  inverted.correct_acceleration = 2.0;
  inverted.wrong_acceleration = 0.25;
  std::vector<TrainingTrial> trials;
  trials.push_back(trial("a0.csv", true, AL::none, 200, 2, inverted));
  trials.push_back(trial("c0.csv", false, AL::carrying, 201, 2, inverted));
  trials.push_back(trial("c1.csv", false, AL::carrying, 202, 2, inverted));
  const auto r = agreement_thresholds(trials, test_config(), 16);
  ASSERT_EQ(r.criteria.size(), 5U);
  const auto& ca = *r.thresholds.carrying_interactive_acceleration_m_per_s2;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& c = r.criteria[2 + k];
    SCOPED_TRACE(c.name);
    EXPECT_FALSE(c.learnt);
    EXPECT_EQ(c.basis, AgreementBasis::switched_off);
    EXPECT_EQ(c.correct_segments, 2U + 4U);  // automatic carrying + forced during carrying
    EXPECT_EQ(c.wrong_segments, 8U);         // forced carrying during CT and CP
    // Correct peaks 2 + 0.1·|N(0,1)| (below ~2.5), wrong ones below ~0.75.
    EXPECT_GT(c.correct_peaks.min, 2.0);
    EXPECT_LT(c.wrong_peaks.max, 0.75);
    EXPECT_DOUBLE_EQ(ca[k], kSwitchedOffFactor * c.correct_peaks.max);
    EXPECT_GT(ca[k], 100.0 * c.correct_peaks.max);
    ASSERT_TRUE(c.balanced_accuracy);
    EXPECT_DOUBLE_EQ(*c.balanced_accuracy, 0.5);
    ASSERT_TRUE(c.best_balanced_accuracy);
    EXPECT_DOUBLE_EQ(*c.best_balanced_accuracy, 0.5);
    EXPECT_THAT(describe(c), HasSubstr("switched off"));
    EXPECT_THAT(describe(c), HasSubstr("best of any DT 50.0 %"));
  }
  const auto separable = agreement_thresholds(mixed_trials(), test_config(), 16);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& c = separable.criteria[2 + k];
    EXPECT_EQ(c.basis, AgreementBasis::separated);
    ASSERT_TRUE(c.balanced_accuracy);
    EXPECT_DOUBLE_EQ(*c.balanced_accuracy, c.learnt->balanced_accuracy);
    EXPECT_GT(c.wrong_peaks.min, c.correct_peaks.max);
    ASSERT_TRUE(c.best_balanced_accuracy);
    EXPECT_DOUBLE_EQ(*c.best_balanced_accuracy, 1.0);
  }
}

// A DT that separates only a few wrong-assistance peaks from the correct ones does not separate
// "clearly" (AGR §2.5: the wrong values lie "considerably above"). The retrained hard-drive model
// had CA x at 2.06 m/s² flagging 5 of 132 wrong executions (balanced accuracy 51.9 %) and CA y at
// 1.31 m/s² flagging 1 (50.4 %), both below peaks correct carrying reaches in the closed loop.
// Below kMinDetectedWrongShare of the wrong peaks the criterion is switched off; at or above it
// the separating DT stays.
// "Considerably above" (AGR §2.5): wrong peaks just above the largest correct one do not set DT.
// The retrained hard-drive model's CP criterion had correct peaks up to 3.54 N and CP's law during
// CT scattered from 0.9 to ~4 N, so the midpoint rule put DT at 3.55 N, at the top of correct
// positioning, and the firm operator's correct CP fired it (firm CP 77.8 → 35.2 %, 16 wrong
// correction episodes). DT goes into the widest gap (by ratio) above the largest correct peak:
// between the near cluster and CP's law during carrying (41–54 N).
TEST(TrainingPipeline, TheSeparatingThresholdLiesInTheWidestGapAboveTheCorrectPeaks) {
  const std::vector<double> correct{1.2, 2.0, 3.54};
  const std::vector<double> wrong{0.9, 1.5, 3.56, 3.9, 41.0, 45.0, 54.0, 69.0};
  const auto t = separating_threshold(correct, wrong);
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(t->threshold, 0.5 * (3.9 + 41.0));
  EXPECT_NEAR(t->balanced_accuracy, 0.5 * (1.0 + 4.0 / 8.0), 1e-12);
}

TEST(TrainingPipeline, AnAgreementThresholdThatFlagsFewWrongExecutionsIsSwitchedOff) {
  const std::vector<double> correct{0.2, 0.5, 0.9, 1.3};
  const std::vector<double> few_above{0.01, 0.02, 0.05, 0.1, 0.3, 1.4};  // 1 of 6 above 1.3
  const auto off = choose_agreement_threshold("carrying.y", correct, few_above, 1.2);
  EXPECT_EQ(off.basis, AgreementBasis::switched_off);
  EXPECT_DOUBLE_EQ(off.chosen, kSwitchedOffFactor * 1.3);
  EXPECT_EQ(off.wrong_above_correct, 1U);
  EXPECT_THAT(describe(off), HasSubstr("switched off"));
  EXPECT_THAT(describe(off), HasSubstr("1 of 6 wrong-assistance peaks lie above every correct"));
  const std::vector<double> half_above{0.01, 0.02, 0.05, 2.0, 3.0, 4.0};  // 3 of 6
  const auto kept = choose_agreement_threshold("carrying.y", correct, half_above, 1.2);
  EXPECT_EQ(kept.basis, AgreementBasis::separated);
  EXPECT_DOUBLE_EQ(kept.chosen, 0.5 * (1.3 + 2.0));
  EXPECT_EQ(kept.wrong_above_correct, 3U);
  const auto none = choose_agreement_threshold("carrying.y", correct, {}, 1.2);
  EXPECT_EQ(none.basis, AgreementBasis::configured);
  EXPECT_DOUBLE_EQ(none.chosen, 1.2);
}

TEST(TrainingPipeline, AgreementBalancedAccuracyCountsBothSituations) {
  const std::vector<double> correct{1.0, 2.0, 3.0, 4.0};
  const std::vector<double> wrong{2.5, 10.0};
  EXPECT_DOUBLE_EQ(*agreement_balanced_accuracy(correct, wrong, 3.0), 0.5 * (0.5 + 0.5));
  EXPECT_DOUBLE_EQ(*agreement_balanced_accuracy(correct, wrong, 2.5), 0.5 * (0.5 + 1.0));
  EXPECT_DOUBLE_EQ(*agreement_balanced_accuracy(correct, wrong, 100.0), 0.5);
  EXPECT_FALSE(agreement_balanced_accuracy(correct, {}, 1.0));
  const PeakSummary s = summarise_peaks(correct);
  EXPECT_EQ(s.segments, 4U);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
}

TEST(TrainingPipeline, AgreementUsesOnlyTheConfiguredAxes) {
  auto cfg = test_config();
  cfg.agreement.carrying.axes = {true, false, false};
  cfg.agreement.carrying.interactive_acceleration_m_per_s2 = {1.5, 1.6, 1.7};
  cfg.agreement.transportation.axes = {true, true, false};  // f_i is on z only in the data
  const auto r = agreement_thresholds(mixed_trials(), cfg, 16);
  ASSERT_EQ(r.criteria.size(), 3U);    // CT, CP, CA x
  EXPECT_FALSE(r.criteria[0].learnt);  // all peaks 0 on x, y: nothing separates
  EXPECT_DOUBLE_EQ(*r.thresholds.transportation_interactive_force_n, 17.8);
  const auto& ca = *r.thresholds.carrying_interactive_acceleration_m_per_s2;
  EXPECT_LT(ca[0], 2.0);
  EXPECT_DOUBLE_EQ(ca[1], 1.6);
  EXPECT_DOUBLE_EQ(ca[2], 1.7);
}

TEST(TrainingPipeline, PooledGivesOneClassifierPerAssistanceOnePerAssistanceWithData) {
  const auto trials = mixed_trials();
  const auto cfg = test_config();
  auto options = test_options();
  TrainingReport pooled_report;
  const auto pooled = train_models(trials, cfg, options, &pooled_report);
  ASSERT_EQ(pooled.classifiers.size(), 1U);
  EXPECT_EQ(pooled.classifiers[0].assistance, Assistance::any);
  EXPECT_EQ(pooled.classifiers[0].models.size(), 3U);

  options.mode = ClassifierMode::per_assistance;
  TrainingReport report;
  std::vector<std::string> progress;
  const auto per = train_models(trials, cfg, options, &report,
                                [&](const std::string& l) { progress.push_back(l); });
  // none, transportation, carrying have every task; positioning ran only during positioning.
  ASSERT_EQ(per.classifiers.size(), 3U);
  EXPECT_EQ(per.classifiers[0].assistance, Assistance::none);
  EXPECT_EQ(per.classifiers[1].assistance, Assistance::transportation);
  EXPECT_EQ(per.classifiers[2].assistance, Assistance::carrying);
  ASSERT_EQ(report.skipped_assistances.size(), 1U);
  EXPECT_THAT(report.skipped_assistances[0], HasSubstr("assistance 'positioning'"));
  EXPECT_THAT(report.skipped_assistances[0], HasSubstr("transportation has 0"));
  bool warned = false;
  for (const auto& l : progress) warned = warned || l.find("warning: skipped") == 0;
  EXPECT_TRUE(warned);
  // The agreement thresholds do not depend on the mode.
  EXPECT_EQ(per.agreement_thresholds->transportation_interactive_force_n,
            pooled.agreement_thresholds->transportation_interactive_force_n);
}

TEST(TrainingPipeline, IdleHmmOnlyWhenTheConfigurationAsksForIt) {
  auto cfg = test_config();
  TrainingReport report;
  const auto without = train_models(mixed_trials(), cfg, test_options(), &report);
  EXPECT_EQ(report.tasks,
            (std::vector<Task>{Task::transportation, Task::positioning, Task::carrying}));
  cfg.recognition.classifier.idle_from_grasp = false;
  auto options = test_options();
  options.min_sequence_length = 1;  // an idle execution often has only the level drop
  const auto with = train_models(mixed_trials(), cfg, options, &report);
  ASSERT_EQ(with.classifiers.size(), 1U);
  ASSERT_EQ(with.classifiers[0].models.size(), 4U);
  EXPECT_EQ(with.classifiers[0].models[0].task, Task::idle);
  EXPECT_GT(report.cut.sequences.size(), 48U);
  EXPECT_EQ(without.classifiers[0].models.size(), 3U);
}

TEST(TrainingPipeline, ModelFileCommentsSayHowAgreementThresholdsWereObtained) {
  const auto set = train_models(mixed_trials(), test_config(), test_options());
  const auto has = [&](const std::string& text) {
    for (const auto& c : set.header_comments) {
      if (c.find(text) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(has("agreement transportation: "));
  EXPECT_TRUE(
      has("separates 8 correct from 8 wrong segments (balanced accuracy 100.0 %, best of "
          "any DT 100.0 %; peaks"));
  EXPECT_TRUE(has("agreement positioning: kept the configured 19.8"));
  for (const char* ca :
       {"agreement carrying.x: ", "agreement carrying.y: ", "agreement carrying.z: "}) {
    EXPECT_TRUE(has(ca)) << ca;
  }
  // The header survives the model file: written and read back, the same lines (with every
  // learnt threshold's balanced accuracy) are there.
  const auto dir =
      fs::temp_directory_path() / ("teleassist_agreement_header_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  write_model_file(set, dir / "models.yaml");
  const ModelSet back = read_model_file(dir / "models.yaml");
  fs::remove_all(dir);
  EXPECT_EQ(back.header_comments, set.header_comments);
  std::size_t with_accuracy = 0;
  for (const auto& line : back.header_comments) {
    if (line.starts_with("agreement ") && line.find("balanced accuracy ") != std::string::npos) {
      ++with_accuracy;
    }
  }
  EXPECT_EQ(with_accuracy, 4U);  // transportation and carrying x, y, z (positioning: configured)
  EXPECT_TRUE(has("mode pooled, seed 1, 48 sequences"));
}

TEST(TrainingPipeline, PooledWithTooFewSequencesIsAnError) {
  const std::vector<TrainingTrial> one{trial("one.csv", true, AL::none, 1, 1)};
  try {
    (void)train_models(one, test_config(), test_options());
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot train the pooled classifier"));
    EXPECT_THAT(e.what(), HasSubstr("transportation has 1"));
  }
}

TEST(TrainingPipeline, PerAssistanceWithoutAnyUsableAssistanceIsAnError) {
  const std::vector<TrainingTrial> trials{trial("a.csv", true, AL::none, 1),
                                          trial("b.csv", true, AL::none, 2)};
  auto options = test_options();
  options.mode = ClassifierMode::per_assistance;
  try {
    (void)train_models(trials, test_config(), options);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("no assistance has enough sequences"));
  }
}

TEST(TrainingPipeline, SignalCountMustMatchTheConfiguration) {
  auto cfg = test_config();
  cfg.recognition.features.signals.push_back(config::FeatureSignal::master_velocity_norm);
  try {
    (void)train_models(mixed_trials(), cfg, test_options());
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("a0.csv: the recording has 2 feature signals"));
  }
}

TEST(TrainingPipeline, ExplicitConfigValuesAreUsedAsGiven) {
  auto cfg = test_config();
  cfg.recognition.features.thresholds = {{4.0, 16.0}, {6.0, 14.0}};
  cfg.recognition.features.hysteresis.values = {0.5, 0.25};
  TrainingReport report;
  const auto set = train_models(mixed_trials(), cfg, test_options(), &report);
  EXPECT_TRUE(report.thresholds_from_config);
  EXPECT_TRUE(report.hysteresis_from_config);
  EXPECT_EQ(set.features->thresholds, cfg.recognition.features.thresholds);
  EXPECT_EQ(set.features->hysteresis, cfg.recognition.features.hysteresis.values);
}

// THMS eq. 1–2 with a δ wider than a band: a level once left could never be re-entered from the
// other side. The trained δ is at most half of its signal's narrowest band, the lowest band
// [signal minimum ≥ 0, th_1] included, however it was obtained.
TEST(TrainingPipeline, HysteresisNeverExceedsHalfOfItsSignalsNarrowestBand) {
  auto cfg = test_config();
  cfg.recognition.features.thresholds = {{4.0, 16.0}, {6.0, 14.0}};
  cfg.recognition.features.hysteresis.values = {20.0, 0.25};
  TrainingReport report;
  const auto set = train_models(mixed_trials(), cfg, test_options(), &report);
  ASSERT_EQ(set.features->hysteresis.size(), 2U);
  EXPECT_LE(set.features->hysteresis[0], 0.5 * 4.0);  // [min ≥ 0, 4] is the narrowest band
  EXPECT_GT(set.features->hysteresis[0], 0.0);
  EXPECT_EQ(set.features->hysteresis[1], 0.25);  // within its bands: unchanged
  EXPECT_EQ(report.hysteresis_before_bounds, (std::vector<double>{20.0, 0.25}));
}

class TrainingFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("teleassist_train_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(TrainingFiles, WrittenModelFileReadsBackAndRecognisesHeldOutData) {
  const auto cfg = test_config();
  const auto set = train_models(mixed_trials(), cfg, test_options());
  write_model_file(set, dir_ / "models.yaml");
  const auto back = read_model_file(dir_ / "models.yaml");
  EXPECT_EQ(format_model_file(back), format_model_file(set));
  ASSERT_TRUE(back.features);
  ASSERT_TRUE(back.agreement_thresholds);
  ASSERT_EQ(back.classifiers.size(), 1U);
  EXPECT_EQ(back.symbols(), 16);

  // Held-out trials (other seeds), quantised with the file's features, classified per
  // execution by the best whole-sequence log-likelihood.
  std::vector<TrainingTrial> held_out;
  for (std::uint64_t s = 0; s < 4; ++s) {
    held_out.push_back(trial("h.csv", false, AL::none, 9000 + s));
  }
  const std::vector<Task> tasks{Task::transportation, Task::positioning, Task::carrying};
  const auto cut = cut_sequences(held_out, *back.features, tasks, false, 2);
  ASSERT_EQ(cut.sequences.size(), 24U);
  std::size_t correct = 0;
  for (const auto& seq : cut.sequences) {
    double best = -std::numeric_limits<double>::infinity();
    Task best_task = Task::idle;
    for (const auto& m : back.classifiers[0].models) {
      const double ll = log_likelihood(m.hmm, seq.symbols);
      if (ll > best) {
        best = ll;
        best_task = m.task;
      }
    }
    correct += best_task == seq.task ? 1U : 0U;
  }
  // Chance is 1/3 (8 of 24).
  EXPECT_GE(correct, 16U) << correct << " of " << cut.sequences.size();
}

TEST_F(TrainingFiles, SameSeedSameBytesOtherSeedOtherModels) {
  const auto cfg = test_config();
  const auto trials = mixed_trials();
  auto options = test_options();
  const auto a = format_model_file(train_models(trials, cfg, options));
  const auto b = format_model_file(train_models(trials, cfg, options));
  EXPECT_EQ(a, b);
  options.seed = 2;
  const auto c = format_model_file(train_models(trials, cfg, options));
  EXPECT_NE(a, c);
}

void write_recording(const fs::path& file, const std::vector<ipc::RecordingRow>& rows) {
  std::ofstream out(file);
  ipc::RecordingWriter w(out);
  for (const auto& r : rows) w.write(r);
}

TEST_F(TrainingFiles, DirectoryIsReadInSortedNameOrderOnlyCsv) {
  write_recording(dir_ / "b.csv",
                  test::synthetic_trial(test::synthetic_schedule(1), true, AL::none, 2));
  write_recording(dir_ / "a.csv",
                  test::synthetic_trial(test::synthetic_schedule(1), true, AL::none, 1));
  std::ofstream(dir_ / "notes.txt") << "not a recording\n";
  fs::create_directories(dir_ / "sub.csv");  // a directory, not a recording
  const auto trials = read_training_directory(dir_);
  ASSERT_EQ(trials.size(), 2U);
  EXPECT_EQ(trials[0].name, "a.csv");
  EXPECT_EQ(trials[1].name, "b.csv");
  const auto direct = make_training_trial(
      "a.csv", test::synthetic_trial(test::synthetic_schedule(1), true, AL::none, 1));
  EXPECT_EQ(trials[0].signals, direct.signals);
  EXPECT_EQ(trials[0].ground_truth, direct.ground_truth);
}

TEST_F(TrainingFiles, DirectoryErrorsNameTheProblem) {
  try {
    (void)read_training_directory(dir_);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("at least one *.csv recording"));
  }
  try {
    (void)read_training_directory(dir_ / "missing");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing"));
    EXPECT_THAT(e.what(), HasSubstr("does not exist"));
  }
  std::ofstream(dir_ / "file") << "x";
  try {
    (void)read_training_directory(dir_ / "file");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("not a directory"));
  }
}

TEST_F(TrainingFiles, BadRecordingNamesFileAndLine) {
  write_recording(dir_ / "a.csv",
                  test::synthetic_trial(test::synthetic_schedule(1), true, AL::none, 1));
  std::ofstream(dir_ / "b.csv") << "# teleassist-recording/1\nnot,the,header\n";
  try {
    (void)read_training_directory(dir_);
    FAIL() << "expected an error";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("b.csv:2"));
  }
}

TEST(TrainingPipeline, TrialWithMixedSignalCountsIsAnError) {
  auto rows = test::synthetic_trial(test::synthetic_schedule(1), true, AL::none, 1);
  rows[5].signal_count = 3;
  rows[3].safe_stop = true;
  try {
    (void)make_training_trial("m.csv", rows);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("m.csv: row 6: signal_count is 3"));
  }
  rows[5].signal_count = 2;
  const auto t = make_training_trial("m.csv", rows);
  EXPECT_EQ(t.ground_truth[3], ipc::kNoLabel);  // safe-stop rows carry no task
  EXPECT_THROW((void)make_training_trial("e.csv", {}), std::invalid_argument);
}

TEST(TrainingPipeline, StaticFrictionTrainsThePositioningClassifier) {
  EXPECT_EQ(classifier_assistance(AL::static_friction), Assistance::positioning);
  EXPECT_EQ(classifier_assistance(AL::none), Assistance::none);
  EXPECT_EQ(classifier_assistance(AL::carrying), Assistance::carrying);
}

}  // namespace
}  // namespace teleassist::classifier
