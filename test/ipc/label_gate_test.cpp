// LabelGate: each rejection reason, staleness of the accepted label, classifier restarts.
#include "teleassist/ipc/label_gate.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "alloc_counter.hpp"
#include "teleassist/classifier_service/task.hpp"

namespace teleassist::ipc {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kNow = 10'000 * kMs;

// The ids in ipc equal the classifier's (ipc cannot include classifier_service).
static_assert(static_cast<int>(TaskId::carrying) == static_cast<int>(classifier::Task::carrying));
static_assert(static_cast<int>(TaskId::positioning) ==
              static_cast<int>(classifier::Task::positioning));
static_assert(kTaskCount == static_cast<std::size_t>(classifier::kTaskCount));
static_assert(static_cast<int>(AssistanceId::carrying) ==
              static_cast<int>(classifier::Assistance::carrying));

TaskLabel label(std::uint64_t sequence, std::int64_t event_time_ns = kNow - 10 * kMs,
                std::uint64_t instance = 7) {
  TaskLabel l;
  l.classifier_instance = instance;
  l.sequence = sequence;
  l.source_event_sequence = 100 + sequence;
  l.source_event_timestamp_ns = event_time_ns;
  l.ranking = {2, 0, 3, 1};
  l.scores = {-1.0, -3.0, -0.5, -2.0};
  return l;
}

LabelGate gate() {
  return LabelGate({.timeout_ns = 500 * kMs, .future_tolerance_ns = 1 * kMs});
}

TEST(IpcLabelGate, AcceptsAWellFormedFreshLabel) {
  auto g = gate();
  EXPECT_EQ(g.valid_label(kNow), nullptr);  // no label yet: assistance none
  EXPECT_EQ(g.offer(label(1), kNow), LabelVerdict::accepted);
  ASSERT_NE(g.valid_label(kNow), nullptr);
  EXPECT_EQ(g.valid_label(kNow)->best(), TaskId::positioning);
  EXPECT_EQ(g.accepted(), 1U);
  EXPECT_EQ(g.rejected_total(), 0U);
}

TEST(IpcLabelGate, RejectsAStaleLabel) {
  auto g = gate();
  EXPECT_EQ(g.offer(label(1, kNow - 501 * kMs), kNow), LabelVerdict::stale);
  EXPECT_EQ(g.offer(label(1, kNow - 500 * kMs), kNow), LabelVerdict::accepted);  // boundary
  EXPECT_EQ(g.rejected(LabelVerdict::stale), 1U);
}

TEST(IpcLabelGate, AcceptedLabelExpiresAndAssistanceFallsBackToNone) {
  auto g = gate();
  ASSERT_EQ(g.offer(label(1), kNow), LabelVerdict::accepted);
  EXPECT_NE(g.valid_label(kNow + 490 * kMs), nullptr);
  EXPECT_EQ(g.valid_label(kNow + 491 * kMs), nullptr);
}

TEST(IpcLabelGate, RejectsALabelFromTheFuture) {
  auto g = gate();
  EXPECT_EQ(g.offer(label(1, kNow + 2 * kMs), kNow), LabelVerdict::from_future);
  EXPECT_EQ(g.offer(label(1, kNow + kMs), kNow), LabelVerdict::accepted);  // within tolerance
}

TEST(IpcLabelGate, RejectsInstanceZero) {
  auto g = gate();
  EXPECT_EQ(g.offer(label(1, kNow, 0), kNow), LabelVerdict::bad_instance);
}

TEST(IpcLabelGate, RejectsOutOfRangeTaskIds) {
  auto g = gate();
  auto l = label(1);
  l.ranking = {0, 1, 2, 4};
  EXPECT_EQ(g.offer(l, kNow), LabelVerdict::bad_task_id);
  l.ranking = {255, 1, 2, 3};
  EXPECT_EQ(g.offer(l, kNow), LabelVerdict::bad_task_id);
  EXPECT_EQ(g.rejected(LabelVerdict::bad_task_id), 2U);
  EXPECT_EQ(g.valid_label(kNow), nullptr);
}

TEST(IpcLabelGate, RejectsARankingThatIsNotAPermutation) {
  auto g = gate();
  auto l = label(1);
  l.ranking = {1, 1, 2, 3};
  EXPECT_EQ(g.offer(l, kNow), LabelVerdict::not_a_permutation);
  l.ranking = {0, 0, 0, 0};  // the zero-initialised label a broken publisher would send
  EXPECT_EQ(g.offer(l, kNow), LabelVerdict::not_a_permutation);
}

TEST(IpcLabelGate, RejectsNonFiniteScores) {
  auto g = gate();
  for (double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity()}) {
    auto l = label(1);
    l.scores[3] = bad;
    EXPECT_EQ(g.offer(l, kNow), LabelVerdict::non_finite_score);
  }
  EXPECT_EQ(g.rejected(LabelVerdict::non_finite_score), 3U);
}

TEST(IpcLabelGate, RejectsDuplicatesAndReorderedLabels) {
  auto g = gate();
  ASSERT_EQ(g.offer(label(5), kNow), LabelVerdict::accepted);
  EXPECT_EQ(g.offer(label(5), kNow), LabelVerdict::not_newer);  // duplicate
  EXPECT_EQ(g.offer(label(4), kNow), LabelVerdict::not_newer);  // late
  EXPECT_EQ(g.offer(label(6), kNow), LabelVerdict::accepted);
  EXPECT_EQ(g.rejected(LabelVerdict::not_newer), 2U);
  EXPECT_EQ(g.valid_label(kNow)->sequence, 6U);
}

TEST(IpcLabelGate, FollowsARestartedClassifierButNotAStragglerOfTheOldOne) {
  auto g = gate();
  ASSERT_EQ(g.offer(label(500, kNow, 7), kNow), LabelVerdict::accepted);  // event 600
  // The classifier restarts: new instance, sequence from 1, answering a newer event.
  auto restarted = label(1, kNow, 8);
  restarted.source_event_sequence = 601;
  EXPECT_EQ(g.offer(restarted, kNow), LabelVerdict::accepted);
  EXPECT_EQ(g.instance_changes(), 1U);
  // A late label of the old instance (older event) is refused.
  auto straggler = label(501, kNow, 7);
  straggler.source_event_sequence = 599;
  EXPECT_EQ(g.offer(straggler, kNow), LabelVerdict::older_instance);
  // The new instance carries on.
  auto next = label(2, kNow, 8);
  next.source_event_sequence = 602;
  EXPECT_EQ(g.offer(next, kNow), LabelVerdict::accepted);
  EXPECT_EQ(g.valid_label(kNow)->classifier_instance, 8U);
}

TEST(IpcLabelGate, RejectionsDoNotReplaceTheAcceptedLabel) {
  auto g = gate();
  ASSERT_EQ(g.offer(label(1), kNow), LabelVerdict::accepted);
  auto bad = label(2);
  bad.ranking = {3, 3, 3, 3};
  EXPECT_EQ(g.offer(bad, kNow), LabelVerdict::not_a_permutation);
  EXPECT_EQ(g.valid_label(kNow)->sequence, 1U);
  EXPECT_EQ(g.rejected_total(), 1U);
}

TEST(IpcLabelGate, VerdictNames) {
  EXPECT_EQ(to_string(LabelVerdict::older_instance), "older_instance");
  EXPECT_EQ(to_string(LabelVerdict::non_finite_score), "non_finite_score");
}

TEST(IpcLabelGate, OfferAndQueryAllocateNothing) {
  auto g = gate();
  auto l = label(1);
  teleassist::test::AllocationCounter counter;
  for (std::uint64_t i = 1; i < 100; ++i) {
    l.sequence = i;
    (void)g.offer(l, kNow);
    (void)g.valid_label(kNow);
  }
  EXPECT_EQ(counter.count(), 0U);
}

}  // namespace
}  // namespace teleassist::ipc
