// Recognition metrics (recognition_metrics.hpp, docs/evaluation.md "Recognition metrics") on
// synthetic recordings with known answers: correction episodes judged right / wrong / neither
// with their durations, the confusion matrix outside the exclusion windows, label delays per
// transition type, and the report.json / report.md blocks.

#include "teleassist/hil_mocks/recognition_metrics.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "teleassist/hil_mocks/evaluation.hpp"
#include "teleassist/hil_mocks/report.hpp"
#include "trial_builder.hpp"

namespace teleassist::hil_mocks {
namespace {

using ipc::TaskId;
using test::TrialBuilder;
using ::testing::HasSubstr;

constexpr std::uint8_t kIdle = TrialBuilder::id(TaskId::idle);
constexpr std::uint8_t kCT = TrialBuilder::id(TaskId::transportation);
constexpr std::uint8_t kCP = TrialBuilder::id(TaskId::positioning);
constexpr std::uint8_t kCA = TrialBuilder::id(TaskId::carrying);

// 0–4 s transportation, 4–8 s positioning, 8–12 s carrying.
TrialBuilder three_phases() {
  TrialBuilder b;
  b.phase(TaskId::transportation, 4.0).phase(TaskId::positioning, 4.0).phase(TaskId::carrying, 4.0);
  return b;
}

TEST(RecognitionMetrics, CorrectionEpisodesAreJudgedByTheirSamplesAndTimed) {
  TrialBuilder b = three_phases();
  // Right: T(1) carrying during transportation, corrected to transportation, 0.3 s.
  b.raw(1.0, 1.3, kCA);
  // Wrong: T(1) carrying was right, the correction made it positioning, 0.75 s.
  b.corrected(9.0, 9.75, kCP);
  // Neither: T(1) carrying during positioning, corrected to transportation, 0.2 s.
  b.raw(6.0, 6.2, kCA).corrected(6.0, 6.2, kCT);
  const RecognitionMetrics m =
      recognition_metrics({b.trial()}, LabelSource::corrected, EvaluationOptions{});
  const CorrectionEpisodes& e = m.episodes;
  EXPECT_EQ(e.count, 3U);
  EXPECT_EQ(e.right, 1U);
  EXPECT_EQ(e.wrong, 1U);
  EXPECT_EQ(e.neither, 1U);
  ASSERT_TRUE(e.right_durations.median_s && e.wrong_durations.max_s && e.durations.max_s);
  EXPECT_NEAR(*e.right_durations.median_s, 0.3, 1e-9);
  EXPECT_NEAR(*e.wrong_durations.max_s, 0.75, 1e-9);
  EXPECT_NEAR(*e.durations.max_s, 0.75, 1e-9);
  EXPECT_NEAR(*e.durations.median_s, 0.3, 1e-9);
}

TEST(RecognitionMetrics, ConfusionMatrixCountsSamplesOutsideTheExclusionWindows) {
  TrialBuilder b = three_phases();
  b.both(1.0, 2.0, kCP);  // 1000 transportation samples labelled positioning
  b.for_range(2.0, 2.5, [](ipc::RecordingRow& r) {
    r.raw_label = ipc::kNoLabel;
    r.corrected_label = ipc::kNoLabel;
  });
  b.both(3.7, 4.3, kCA);  // inside the window around 4 s: counted nowhere
  const RecognitionMetrics m =
      recognition_metrics({b.trial()}, LabelSource::corrected, EvaluationOptions{});
  // Transportation: 0–3.5 s judged (3500 samples): 1000 positioning, 500 none, 2000 right.
  EXPECT_EQ(m.confusion[kCT][kCT], 2000U);
  EXPECT_EQ(m.confusion[kCT][kCP], 1000U);
  EXPECT_EQ(m.confusion[kCT][kConfusionColumns - 1], 500U);
  EXPECT_EQ(m.confusion[kCT][kCA], 0U);
  // Positioning 4.5–7.5 s, carrying 8.5–12 s.
  EXPECT_EQ(m.confusion[kCP][kCP], 3000U);
  EXPECT_EQ(m.confusion[kCA][kCA], 3500U);
  for (std::size_t c = 0; c < kConfusionColumns; ++c) EXPECT_EQ(m.confusion[kIdle][c], 0U);
}

TEST(RecognitionMetrics, LabelDelayPerTransitionTypeFromTheChangeToTheFirstCorrectLabel) {
  std::vector<Trial> trials;
  for (const double delay_s : {0.2, 0.4, 0.6}) {
    TrialBuilder b = three_phases();
    b.both(4.0, 4.0 + delay_s, kCT);  // positioning recognised `delay_s` late
    trials.push_back(b.trial());
  }
  TrialBuilder missed = three_phases();
  missed.both(8.0, 12.0, kCP);  // carrying never recognised
  trials.push_back(missed.trial());
  const RecognitionMetrics m = recognition_metrics(trials, LabelSource::raw, EvaluationOptions{});
  ASSERT_EQ(m.delays.size(), 2U);
  const TransitionDelay& to_cp = m.delays[0];
  EXPECT_EQ(to_cp.from, kCT);
  EXPECT_EQ(to_cp.to, kCP);
  EXPECT_EQ(to_cp.transitions, 4U);
  EXPECT_EQ(to_cp.missed, 0U);
  ASSERT_TRUE(to_cp.delay.median_s && to_cp.delay.p90_s);
  EXPECT_NEAR(*to_cp.delay.median_s, 0.2, 1e-9);  // 0, 0.2, 0.4, 0.6: nearest rank
  EXPECT_NEAR(*to_cp.delay.p90_s, 0.6, 1e-9);
  const TransitionDelay& to_ca = m.delays[1];
  EXPECT_EQ(to_ca.from, kCP);
  EXPECT_EQ(to_ca.to, kCA);
  EXPECT_EQ(to_ca.transitions, 4U);
  EXPECT_EQ(to_ca.missed, 1U);
  EXPECT_EQ(to_ca.delay.count, 3U);
  EXPECT_NEAR(*to_ca.delay.median_s, 0.0, 1e-9);
}

TEST(RecognitionMetrics, EvaluateFillsTheClassicalAndCorrectionGroupsAndTheReportShowsThem) {
  TrialBuilder b = three_phases();
  b.raw(1.0, 1.3, kCA);
  EvaluationInput input;
  input.classical = {b.trial("c.csv")};
  input.correction = {b.trial("k.csv")};
  const EvaluationResult r = evaluate(input);
  ASSERT_TRUE(r.classical && r.classical->recognition);
  ASSERT_TRUE(r.correction && r.correction->recognition);
  EXPECT_EQ(r.correction->recognition->episodes.right, 1U);
  // Classical is judged by T(1): the 300 carrying samples are in its confusion matrix.
  EXPECT_EQ(r.classical->recognition->confusion[kCT][kCA], 300U);
  EXPECT_EQ(r.correction->recognition->confusion[kCT][kCA], 0U);
  const std::string json = report_json(r);
  EXPECT_THAT(json, HasSubstr("\"recognition\": {"));
  EXPECT_THAT(json, HasSubstr("\"correction_episodes\": {"));
  EXPECT_THAT(json, HasSubstr("\"confusion\": {"));
  EXPECT_THAT(json, HasSubstr("\"label_delay\": ["));
  const std::string md = report_markdown(r);
  EXPECT_THAT(md, HasSubstr("## Correction episodes"));
  EXPECT_THAT(md, HasSubstr("| correction | 1 | 1 | 0 | 0 |"));
  EXPECT_THAT(md, HasSubstr("## Confusion matrix, classical"));
  EXPECT_THAT(md, HasSubstr("| transportation → positioning | 1 | 0 |"));
}

}  // namespace
}  // namespace teleassist::hil_mocks
