// LabelGate: each rejection reason, staleness of the accepted label, classifier restarts, and
// hostile labels: timestamps at the int64 limits (saturating arithmetic, UBSan-clean), an
// absurd sequence number, a re-stamped label, a label of another RT run (epoch).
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

// Offers `l` after recording its source event as sent (what Controller::publish does for every
// event it pushes): the tests of the other rules are about a label of a real event.
LabelVerdict offer_sent(LabelGate& g, const TaskLabel& l, std::int64_t now) {
  g.note_event_sent(l.source_event_sequence, l.source_event_timestamp_ns);
  return g.offer(l, now);
}

TEST(IpcLabelGate, AcceptsAWellFormedFreshLabel) {
  auto g = gate();
  EXPECT_EQ(g.valid_label(kNow), nullptr);  // no label yet: assistance none
  EXPECT_EQ(offer_sent(g, label(1), kNow), LabelVerdict::accepted);
  ASSERT_NE(g.valid_label(kNow), nullptr);
  EXPECT_EQ(g.valid_label(kNow)->best(), TaskId::positioning);
  EXPECT_EQ(g.accepted(), 1U);
  EXPECT_EQ(g.rejected_total(), 0U);
}

TEST(IpcLabelGate, RejectsAStaleLabel) {
  auto g = gate();
  EXPECT_EQ(offer_sent(g, label(1, kNow - 501 * kMs), kNow), LabelVerdict::stale);
  EXPECT_EQ(offer_sent(g, label(1, kNow - 500 * kMs), kNow), LabelVerdict::accepted);  // boundary
  EXPECT_EQ(g.rejected(LabelVerdict::stale), 1U);
}

TEST(IpcLabelGate, AcceptedLabelExpiresAndAssistanceFallsBackToNone) {
  auto g = gate();
  ASSERT_EQ(offer_sent(g, label(1), kNow), LabelVerdict::accepted);
  EXPECT_NE(g.valid_label(kNow + 490 * kMs), nullptr);
  EXPECT_EQ(g.valid_label(kNow + 491 * kMs), nullptr);
}

TEST(IpcLabelGate, RejectsALabelFromTheFuture) {
  auto g = gate();
  EXPECT_EQ(offer_sent(g, label(1, kNow + 2 * kMs), kNow), LabelVerdict::from_future);
  EXPECT_EQ(offer_sent(g, label(1, kNow + kMs), kNow), LabelVerdict::accepted);  // within tolerance
}

TEST(IpcLabelGate, RejectsInstanceZero) {
  auto g = gate();
  EXPECT_EQ(offer_sent(g, label(1, kNow, 0), kNow), LabelVerdict::bad_instance);
}

TEST(IpcLabelGate, RejectsOutOfRangeTaskIds) {
  auto g = gate();
  auto l = label(1);
  l.ranking = {0, 1, 2, 4};
  EXPECT_EQ(offer_sent(g, l, kNow), LabelVerdict::bad_task_id);
  l.ranking = {255, 1, 2, 3};
  EXPECT_EQ(offer_sent(g, l, kNow), LabelVerdict::bad_task_id);
  EXPECT_EQ(g.rejected(LabelVerdict::bad_task_id), 2U);
  EXPECT_EQ(g.valid_label(kNow), nullptr);
}

TEST(IpcLabelGate, RejectsARankingThatIsNotAPermutation) {
  auto g = gate();
  auto l = label(1);
  l.ranking = {1, 1, 2, 3};
  EXPECT_EQ(offer_sent(g, l, kNow), LabelVerdict::not_a_permutation);
  l.ranking = {0, 0, 0, 0};  // the zero-initialised label a broken publisher would send
  EXPECT_EQ(offer_sent(g, l, kNow), LabelVerdict::not_a_permutation);
}

TEST(IpcLabelGate, RejectsNonFiniteScores) {
  auto g = gate();
  for (double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity()}) {
    auto l = label(1);
    l.scores[3] = bad;
    EXPECT_EQ(offer_sent(g, l, kNow), LabelVerdict::non_finite_score);
  }
  EXPECT_EQ(g.rejected(LabelVerdict::non_finite_score), 3U);
}

TEST(IpcLabelGate, RejectsDuplicatesAndReorderedLabels) {
  auto g = gate();
  ASSERT_EQ(offer_sent(g, label(5), kNow), LabelVerdict::accepted);
  EXPECT_EQ(offer_sent(g, label(5), kNow), LabelVerdict::not_newer);  // duplicate
  EXPECT_EQ(offer_sent(g, label(4), kNow), LabelVerdict::not_newer);  // late
  EXPECT_EQ(offer_sent(g, label(6), kNow), LabelVerdict::accepted);
  EXPECT_EQ(g.rejected(LabelVerdict::not_newer), 2U);
  EXPECT_EQ(g.valid_label(kNow)->sequence, 6U);
}

TEST(IpcLabelGate, FollowsARestartedClassifierButNotAStragglerOfTheOldOne) {
  auto g = gate();
  ASSERT_EQ(offer_sent(g, label(500, kNow, 7), kNow), LabelVerdict::accepted);  // event 600
  // The classifier restarts: new instance, sequence from 1, answering a newer event.
  auto restarted = label(1, kNow, 8);
  restarted.source_event_sequence = 601;
  EXPECT_EQ(offer_sent(g, restarted, kNow), LabelVerdict::accepted);
  EXPECT_EQ(g.instance_changes(), 1U);
  // A late label of the old instance (older event) is refused.
  auto straggler = label(501, kNow, 7);
  straggler.source_event_sequence = 599;
  EXPECT_EQ(offer_sent(g, straggler, kNow), LabelVerdict::older_instance);
  // The new instance carries on.
  auto next = label(2, kNow, 8);
  next.source_event_sequence = 602;
  EXPECT_EQ(offer_sent(g, next, kNow), LabelVerdict::accepted);
  EXPECT_EQ(g.valid_label(kNow)->classifier_instance, 8U);
}

TEST(IpcLabelGate, RejectionsDoNotReplaceTheAcceptedLabel) {
  auto g = gate();
  ASSERT_EQ(offer_sent(g, label(1), kNow), LabelVerdict::accepted);
  auto bad = label(2);
  bad.ranking = {3, 3, 3, 3};
  EXPECT_EQ(offer_sent(g, bad, kNow), LabelVerdict::not_a_permutation);
  EXPECT_EQ(g.valid_label(kNow)->sequence, 1U);
  EXPECT_EQ(g.rejected_total(), 1U);
}

constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();

TEST(IpcLabelGate, TimestampsAtTheInt64LimitsAreStaleOrFromTheFutureNeverFresh) {
  auto g = gate();
  // INT64_MIN: now − t overflows; wrapped it would be a fresh label valid for ever.
  EXPECT_EQ(offer_sent(g, label(1, kMin), kNow), LabelVerdict::stale);
  EXPECT_EQ(g.valid_label(kNow + 24 * 3600 * 1000 * kMs), nullptr);
  EXPECT_EQ(offer_sent(g, label(2, kMax), kNow), LabelVerdict::from_future);
  // A clock near the top of the range: now + tolerance must not wrap either.
  EXPECT_EQ(check_label(label(3, kMax), kMax - 1, 500 * kMs, 1 * kMs), LabelVerdict::accepted);
  EXPECT_EQ(check_label(label(3, kMin), kMax, 500 * kMs, 1 * kMs), LabelVerdict::stale);
  EXPECT_EQ(check_label(label(3, kMax), kMin, 500 * kMs, 1 * kMs), LabelVerdict::from_future);
  EXPECT_EQ(g.accepted(), 0U);
  EXPECT_EQ(g.valid_label(kNow), nullptr);
}

TEST(IpcLabelGate, AnAbsurdSequenceNumberLocksNobodyOutOnceItsLabelIsStale) {
  auto g = gate();
  auto absurd = label(std::numeric_limits<std::uint64_t>::max(), kNow, 7);
  absurd.source_event_sequence = std::numeric_limits<std::uint64_t>::max();
  ASSERT_EQ(offer_sent(g, absurd, kNow), LabelVerdict::accepted);
  // While it is in force, the ordering holds.
  auto other = label(1, kNow + 10 * kMs, 8);
  other.source_event_sequence = 601;
  EXPECT_EQ(offer_sent(g, other, kNow + 10 * kMs), LabelVerdict::older_instance);
  // Once it is stale, neither another instance nor the same one is locked out.
  const std::int64_t later = kNow + 600 * kMs;
  ASSERT_EQ(g.valid_label(later), nullptr);
  auto restarted = label(1, later - 5 * kMs, 8);
  restarted.source_event_sequence = 700;
  EXPECT_EQ(offer_sent(g, restarted, later), LabelVerdict::accepted);
  const std::int64_t much_later = later + 600 * kMs;
  auto same = label(2, much_later - 5 * kMs, 7);
  same.source_event_sequence = 800;
  EXPECT_EQ(offer_sent(g, same, much_later), LabelVerdict::accepted);
  ASSERT_NE(g.valid_label(much_later), nullptr);
  EXPECT_EQ(g.valid_label(much_later)->classifier_instance, 7U);
}

TEST(IpcLabelGate, ALabelMustAnswerAnEventThisRunSentExactly) {
  auto g = gate();
  g.note_event_sent(100, kNow - 20 * kMs);
  auto l = label(1, kNow - 20 * kMs);
  l.source_event_sequence = 100;
  EXPECT_EQ(g.offer(l, kNow), LabelVerdict::accepted);
  // A classifier re-stamping the old event with a fresh time to keep it alive.
  auto restamped = label(2, kNow - 1 * kMs);
  restamped.source_event_sequence = 100;
  EXPECT_EQ(g.offer(restamped, kNow), LabelVerdict::unknown_event);
  // An event the RT side never sent (or not yet).
  auto invented = label(3, kNow - 20 * kMs);
  invented.source_event_sequence = 101;
  EXPECT_EQ(g.offer(invented, kNow), LabelVerdict::unknown_event);
  // An event overwritten in the gate's memory (kSentEventCapacity later) is no longer known.
  g.note_event_sent(100 + LabelGate::kSentEventCapacity, kNow - 2 * kMs);
  auto old = label(4, kNow - 20 * kMs);
  old.source_event_sequence = 100;
  EXPECT_EQ(g.offer(old, kNow), LabelVerdict::unknown_event);
  EXPECT_EQ(g.rejected(LabelVerdict::unknown_event), 3U);
  EXPECT_EQ(g.valid_label(kNow)->sequence, 1U);
}

// docs/ipc.md "Label validity": a republished label answers a signal sample the RT side sent and
// keeps the ranking in force for as long as such labels arrive; without them it lapses.
TEST(IpcLabelGate, ARepublishedLabelAnswersASampleThisRunSentAndKeepsTheLabelValid) {
  auto g = gate();
  ASSERT_EQ(offer_sent(g, label(1, kNow), kNow), LabelVerdict::accepted);
  std::int64_t t = kNow;
  std::uint64_t sequence = 2;
  for (std::uint64_t sample = 0; sample < 30; ++sample, t += 100 * kMs) {
    g.note_sample_sent(5000 + sample, t);
    auto republished = label(sequence++, t);
    republished.source_kind = static_cast<std::uint8_t>(LabelSource::signal_sample);
    republished.source_event_sequence = 5000 + sample;
    ASSERT_EQ(g.offer(republished, t), LabelVerdict::accepted) << sample;
    ASSERT_NE(g.valid_label(t + 90 * kMs), nullptr) << sample;  // 3 s after the last event
  }
  // A sample sequence it never sent, a sample named as an event, an unknown source kind.
  auto invented = label(sequence++, t);
  invented.source_kind = static_cast<std::uint8_t>(LabelSource::signal_sample);
  invented.source_event_sequence = 9999;
  EXPECT_EQ(g.offer(invented, t), LabelVerdict::unknown_event);
  g.note_sample_sent(6000, t);
  auto as_event = label(sequence++, t);
  as_event.source_event_sequence = 6000;
  EXPECT_EQ(g.offer(as_event, t), LabelVerdict::unknown_event);
  auto bad_kind = as_event;
  bad_kind.sequence = sequence++;
  bad_kind.source_kind = 2;
  EXPECT_EQ(g.offer(bad_kind, t), LabelVerdict::unknown_event);
  // The classifier died: nothing republishes, the label lapses after the timeout.
  const std::int64_t last = t - 100 * kMs;
  EXPECT_NE(g.valid_label(last + 500 * kMs), nullptr);
  EXPECT_EQ(g.valid_label(last + 501 * kMs), nullptr);
}

TEST(IpcLabelGate, AcrossSourceKindsARestartedInstanceIsOrderedByTheRtClock) {
  auto g = gate();
  g.note_sample_sent(7000, kNow - 5 * kMs);
  auto republished = label(1, kNow - 5 * kMs);
  republished.source_kind = static_cast<std::uint8_t>(LabelSource::signal_sample);
  republished.source_event_sequence = 7000;
  ASSERT_EQ(g.offer(republished, kNow), LabelVerdict::accepted);
  // Another instance answering an older event (sequence 101 < 7000 would pass a sequence
  // comparison across kinds) is a straggler; one answering a newer event is a restart.
  EXPECT_EQ(offer_sent(g, label(1, kNow - 10 * kMs, 8), kNow), LabelVerdict::older_instance);
  EXPECT_EQ(offer_sent(g, label(2, kNow - 1 * kMs, 8), kNow), LabelVerdict::accepted);
}

TEST(IpcLabelGate, ALabelOfAnotherRtRunsEpochIsRefused) {
  auto g = gate();
  g.set_epoch(42);
  auto l = label(1);
  l.source_epoch = 41;  // the previous run of the RT process
  EXPECT_EQ(offer_sent(g, l, kNow), LabelVerdict::wrong_epoch);
  l.source_epoch = 42;
  EXPECT_EQ(offer_sent(g, l, kNow), LabelVerdict::accepted);
  EXPECT_EQ(g.rejected(LabelVerdict::wrong_epoch), 1U);
}

TEST(IpcLabelGate, VerdictNames) {
  EXPECT_EQ(to_string(LabelVerdict::older_instance), "older_instance");
  EXPECT_EQ(to_string(LabelVerdict::non_finite_score), "non_finite_score");
  EXPECT_EQ(to_string(LabelVerdict::wrong_epoch), "wrong_epoch");
  EXPECT_EQ(to_string(LabelVerdict::unknown_event), "unknown_event");
  for (std::size_t v = 0; v < kLabelVerdictCount; ++v) {
    EXPECT_NE(to_string(static_cast<LabelVerdict>(v)), "?") << v;
  }
}

TEST(IpcLabelGate, OfferAndQueryAllocateNothing) {
  auto g = gate();
  auto l = label(1);
  teleassist::test::AllocationCounter counter;
  for (std::uint64_t i = 1; i < 100; ++i) {
    l.sequence = i;
    (void)offer_sent(g, l, kNow);
    (void)g.valid_label(kNow);
  }
  EXPECT_EQ(counter.count(), 0U);
}

}  // namespace
}  // namespace teleassist::ipc
