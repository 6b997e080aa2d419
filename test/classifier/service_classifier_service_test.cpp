// ClassifierService on scripted event and sample streams: one label per event with the ranking
// of IncrementalTaskClassifier on the same symbols, sequence-gap counting, writer restarts,
// per_assistance switching, and threshold updates equal to ThresholdAdaptation's (THMS eq. 7–8).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "teleassist/classifier_service/classifier_service.hpp"
#include "teleassist/classifier_service/model_file.hpp"

namespace teleassist::classifier {
namespace {

using ::testing::HasSubstr;

ModelSet hard_drive_models() {
  return read_model_file(std::string(TELEASSIST_SOURCE_DIR) + "/config/models/hard_drive.yaml");
}
ModelSet sliding_models() {
  return read_model_file(std::string(TELEASSIST_SOURCE_DIR) +
                         "/config/models/sliding_object_1dof.yaml");
}

// A deterministic symbol stream over the 256-symbol alphabet.
std::vector<Symbol> symbols(std::size_t n, std::uint32_t seed) {
  std::vector<Symbol> out;
  std::uint32_t x = seed;
  for (std::size_t i = 0; i < n; ++i) {
    x = x * 1664525u + 1013904223u;
    out.push_back(static_cast<Symbol>((x >> 12) % 256u));
  }
  return out;
}

ipc::FeatureEventRecord event(std::uint64_t seq, Symbol s,
                              ipc::AssistanceId a = ipc::AssistanceId::none) {
  ipc::FeatureEventRecord e;
  e.sequence = seq;
  e.timestamp_ns = 1'000'000 * static_cast<std::int64_t>(seq) + 7;
  e.symbol = static_cast<std::uint32_t>(s);
  e.active_assistance = static_cast<std::uint8_t>(a);
  e.signal_count = 4;
  return e;
}

ClassifierServiceOptions pooled_options(std::uint64_t instance = 42) {
  ClassifierServiceOptions o;
  o.classifier_instance = instance;
  return o;
}

void expect_label_matches(const ipc::TaskLabel& label, const TaskRanking& r) {
  ASSERT_TRUE(r.valid());
  for (int i = 0; i < r.count; ++i) {
    const auto t = r.order[static_cast<std::size_t>(i)];
    EXPECT_EQ(label.ranking[static_cast<std::size_t>(i)], static_cast<std::uint8_t>(t));
    EXPECT_EQ(label.scores[static_cast<std::size_t>(t)],
              r.score_by_task[static_cast<std::size_t>(t)]);
  }
}

TEST(ServiceClassifierService, OneLabelPerEventWithTheIncrementalClassifiersRanking) {
  const ModelSet models = hard_drive_models();
  ClassifierService service(models.classifiers, pooled_options(0xABCDEF));
  IncrementalTaskClassifier reference(models.classifiers[0]);
  const auto stream = symbols(300, 3);
  for (std::size_t i = 0; i < stream.size(); ++i) {
    const auto label = service.on_event(event(i, stream[i]), 5000 + static_cast<std::int64_t>(i));
    ASSERT_TRUE(label.has_value());
    reference.push(stream[i]);
    EXPECT_EQ(label->classifier_instance, 0xABCDEFu);
    EXPECT_EQ(label->sequence, i);
    EXPECT_EQ(label->source_event_sequence, i);
    EXPECT_EQ(label->source_event_timestamp_ns, event(i, 0).timestamp_ns);
    EXPECT_EQ(label->publish_timestamp_ns, 5000 + static_cast<std::int64_t>(i));
    expect_label_matches(*label, reference.ranking(ScoreMode::per_symbol));
    // Idle has no model: ranked last with the finite sentinel.
    EXPECT_EQ(label->ranking[3], static_cast<std::uint8_t>(Task::idle));
    EXPECT_EQ(label->scores[0], kUnmodelledScore);
    for (double s : label->scores) EXPECT_TRUE(std::isfinite(s));
  }
  EXPECT_EQ(service.stats().events, 300u);
  EXPECT_EQ(service.stats().labels, 300u);
  EXPECT_EQ(service.stats().events_missed, 0u);
}

TEST(ServiceClassifierService, RawScoreModeIsPassedThrough) {
  const ModelSet models = hard_drive_models();
  auto o = pooled_options();
  o.score = ScoreMode::raw;
  ClassifierService service(models.classifiers, o);
  IncrementalTaskClassifier reference(models.classifiers[0]);
  const auto stream = symbols(60, 9);
  for (std::size_t i = 0; i < stream.size(); ++i) {
    const auto label = service.on_event(event(i, stream[i]), 0);
    reference.push(stream[i]);
    expect_label_matches(*label, reference.ranking(ScoreMode::raw));
  }
}

TEST(ServiceClassifierService, ImpossibleSymbolGivesAFiniteSentinelNotMinusInfinity) {
  const ModelSet models = hard_drive_models();
  ClassifierService service(models.classifiers, pooled_options());
  const auto label = service.on_event(event(0, 999), 0);  // ≥ M: every window impossible
  ASSERT_TRUE(label.has_value());
  for (std::size_t t = 1; t < 4; ++t) EXPECT_EQ(label->scores[t], kImpossibleScore);
  EXPECT_EQ(label->scores[0], kUnmodelledScore);
  EXPECT_EQ(label->ranking[3], 0);  // modelled tasks before unmodelled ones
}

TEST(ServiceClassifierService, SequenceGapsAreCountedAsMissedEvents) {
  const ModelSet models = hard_drive_models();
  ClassifierService service(models.classifiers, pooled_options());
  // The first event after start is not a gap (the reader starts wherever the writer is).
  for (std::uint64_t seq : {100u, 101u, 102u, 105u, 106u, 110u}) {
    ASSERT_TRUE(service.on_event(event(seq, 5), 0).has_value());
  }
  EXPECT_EQ(service.stats().events_missed, 2u + 3u);
  EXPECT_EQ(service.stats().labels, 6u);
  EXPECT_EQ(service.stats().writer_restarts, 0u);
}

TEST(ServiceClassifierService, WriterRestartResetsTheHistoryButKeepsTheLabelSequence) {
  const ModelSet models = hard_drive_models();
  ClassifierService service(models.classifiers, pooled_options());
  const auto old_run = symbols(80, 1);
  for (std::size_t i = 0; i < old_run.size(); ++i) service.on_event(event(i, old_run[i]), 0);
  service.writer_restarted();
  IncrementalTaskClassifier fresh(models.classifiers[0]);
  const auto new_run = symbols(20, 2);
  for (std::size_t i = 0; i < new_run.size(); ++i) {
    const auto label = service.on_event(event(500 + i, new_run[i]), 0);  // no gap after reset
    fresh.push(new_run[i]);
    EXPECT_EQ(label->sequence, old_run.size() + i);
    expect_label_matches(*label, fresh.ranking(ScoreMode::per_symbol));
  }
  EXPECT_EQ(service.stats().events_missed, 0u);
  EXPECT_EQ(service.stats().writer_restarts, 1u);
}

TEST(ServiceClassifierService, SequenceGoingBackIsTreatedAsAWriterRestart) {
  const ModelSet models = hard_drive_models();
  ClassifierService service(models.classifiers, pooled_options());
  const auto s = symbols(40, 4);
  for (std::size_t i = 0; i < 30; ++i) service.on_event(event(i, s[i]), 0);
  IncrementalTaskClassifier fresh(models.classifiers[0]);
  for (std::size_t i = 0; i < 10; ++i) {
    const auto label = service.on_event(event(i, s[30 + i]), 0);
    fresh.push(s[30 + i]);
    expect_label_matches(*label, fresh.ranking(ScoreMode::per_symbol));
  }
  EXPECT_EQ(service.stats().writer_restarts, 1u);
  EXPECT_EQ(service.stats().events_missed, 0u);
}

TEST(ServiceClassifierService, PerAssistanceSwitchesClassifierByTheEventsActiveAssistance) {
  const ModelSet models = sliding_models();
  auto o = pooled_options();
  o.mode = ClassifierMode::per_assistance;
  ClassifierService service(models.classifiers, o);
  IncrementalTaskClassifier none(*models.classifier(Assistance::none));
  IncrementalTaskClassifier positioning(*models.classifier(Assistance::positioning));
  const auto s = symbols(120, 5);
  int switched = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto a = (i / 15) % 2 == 0 ? ipc::AssistanceId::none : ipc::AssistanceId::positioning;
    const auto label = service.on_event(event(i, s[i], a), 0);
    none.push(s[i]);
    positioning.push(s[i]);
    const auto& expected = a == ipc::AssistanceId::none ? none : positioning;
    expect_label_matches(*label, expected.ranking(ScoreMode::per_symbol));
    if (none.ranking(ScoreMode::per_symbol).score_by_task[1] !=
        positioning.ranking(ScoreMode::per_symbol).score_by_task[1]) {
      ++switched;
    }
    // Two modelled tasks; idle and carrying follow with the sentinel, in id order.
    EXPECT_EQ(label->ranking[2], 0);
    EXPECT_EQ(label->ranking[3], 3);
    EXPECT_EQ(label->scores[3], kUnmodelledScore);
  }
  EXPECT_GT(switched, 0);  // the two classifiers really differ, so the switch is observable
  // No classifier for the transportation assistance: no label, counted.
  EXPECT_FALSE(service.on_event(event(s.size(), 1, ipc::AssistanceId::transportation), 0));
  EXPECT_EQ(service.stats().unclassified, 1u);
}

TEST(ServiceClassifierService, PooledModeRejectsSeveralClassifiers) {
  const ModelSet models = sliding_models();
  EXPECT_THROW(ClassifierService(models.classifiers, pooled_options()), std::invalid_argument);
}

TEST(ServiceClassifierService, ZeroInstanceIsRejected) {
  const ModelSet models = hard_drive_models();
  EXPECT_THROW(ClassifierService(models.classifiers, pooled_options(0)), std::invalid_argument);
}

ipc::SignalSampleRecord sample(std::uint64_t seq, std::uint8_t label, std::uint32_t& rng) {
  ipc::SignalSampleRecord s;
  s.sequence = seq;
  s.timestamp_ns = static_cast<std::int64_t>(seq) * 1'000'000;
  s.signal_count = 4;
  s.current_label = label;
  const double scale[4] = {20.0, 20.0, 0.4, 0.3};
  for (std::size_t d = 0; d < 4; ++d) {
    rng = rng * 1664525u + 1013904223u;
    s.signal_values[d] = scale[d] * static_cast<double>(rng >> 8) / double(1u << 24);
  }
  return s;
}

TEST(ServiceClassifierService, ThresholdUpdatesEqualThresholdAdaptationAfterEnoughSamples) {
  const ModelSet models = hard_drive_models();
  auto o = pooled_options();
  o.adaptation_enabled = true;
  o.initial_thresholds = models.features->thresholds;
  o.decay_per_signal = {-0.5};
  o.min_samples_per_task = 100;
  o.update_period_ns = 2'000'000'000;  // 2 s of sample time
  ClassifierService service(models.classifiers, o);
  ASSERT_EQ(service.adaptation_tasks().size(), 3u);  // transportation, positioning, carrying

  // The reference: one ThresholdAdaptation per signal, tasks = modelled tasks in id order.
  std::vector<ThresholdAdaptation> reference;
  for (const auto& th : o.initial_thresholds) {
    ThresholdAdaptationOptions a;
    a.tasks = 3;
    a.min_samples_per_task = 100;
    a.max_samples_per_task = 200;
    a.decay = -0.5;
    reference.emplace_back(th, a);
  }
  std::uint32_t rng = 11;
  std::vector<ipc::ThresholdUpdate> updates;
  std::vector<std::vector<std::vector<double>>> expected;
  for (std::uint64_t i = 0; i < 3000; ++i) {
    // Labels 1..3 in turn, every 7th sample without a label (ignored), idle (unmodelled) too.
    const auto label =
        static_cast<std::uint8_t>(i % 7 == 0 ? ipc::kNoLabel : (i % 11 == 0 ? 0 : 1 + i % 3));
    const auto s = sample(i, label, rng);
    if (label != ipc::kNoLabel && label != 0) {
      for (std::size_t d = 0; d < 4; ++d) reference[d].add_sample(label - 1, s.signal_values[d]);
    }
    const auto u = service.on_sample(s, 99);
    const bool ready = std::all_of(reference.begin(), reference.end(),
                                   [](const ThresholdAdaptation& a) { return a.ready(); });
    if (u) {
      ASSERT_TRUE(ready) << "update before every task had enough samples, sample " << i;
      std::vector<std::vector<double>> ref;
      for (auto& a : reference) ref.push_back(*a.update());
      expected.push_back(ref);
      updates.push_back(*u);
    }
  }
  ASSERT_GE(updates.size(), 2u);
  for (std::size_t k = 0; k < updates.size(); ++k) {
    EXPECT_EQ(updates[k].sequence, k);
    EXPECT_EQ(updates[k].signal_count, 4);
    EXPECT_EQ(updates[k].thresholds_per_signal, 3);
    EXPECT_EQ(updates[k].publish_timestamp_ns, 99);
    for (std::size_t d = 0; d < 4; ++d) {
      for (std::size_t g = 0; g < 3; ++g) {
        EXPECT_EQ(updates[k].thresholds[d][g], expected[k][d][g]) << k << " " << d << " " << g;
      }
    }
  }
  EXPECT_NE(updates[0].thresholds[0][0], o.initial_thresholds[0][0]);  // it really adapted
  EXPECT_EQ(service.stats().threshold_updates, updates.size());
  EXPECT_EQ(service.thresholds(), expected.back());
  EXPECT_GT(service.stats().samples_unlabelled, 0u);
}

TEST(ServiceClassifierService, ThresholdUpdatesRespectTheUpdatePeriod) {
  const ModelSet models = hard_drive_models();
  auto o = pooled_options();
  o.adaptation_enabled = true;
  o.initial_thresholds = models.features->thresholds;
  o.decay_per_signal = {-0.5};
  o.min_samples_per_task = 20;
  o.update_period_ns = 1'000'000'000;  // 1000 samples at 1 kHz
  ClassifierService service(models.classifiers, o);
  std::uint32_t rng = 5;
  std::vector<std::int64_t> times;
  for (std::uint64_t i = 0; i < 5000; ++i) {
    const auto s = sample(i, static_cast<std::uint8_t>(1 + i % 3), rng);
    if (service.on_sample(s, 0)) times.push_back(s.timestamp_ns);
  }
  ASSERT_GE(times.size(), 4u);
  EXPECT_LT(times[0], 1'000'000'000);  // the first as soon as every task is ready
  for (std::size_t k = 1; k < times.size(); ++k) {
    EXPECT_GE(times[k] - times[k - 1], 1'000'000'000);
  }
}

TEST(ServiceClassifierService, AdaptationDisabledProducesNoUpdates) {
  const ModelSet models = hard_drive_models();
  ClassifierService service(models.classifiers, pooled_options());
  std::uint32_t rng = 1;
  for (std::uint64_t i = 0; i < 20000; ++i) {
    EXPECT_FALSE(service.on_sample(sample(i, static_cast<std::uint8_t>(1 + i % 3), rng), 0));
  }
  EXPECT_TRUE(service.thresholds().empty());
}

TEST(ServiceClassifierService, OptionsFromTheShippedConfigurationAndModelFile) {
  config::RecognitionParameters r;
  r.adaptation.decay_c = -3.0;
  r.adaptation.min_samples_per_task = 77;
  r.adaptation.update_period_s = 2.5;
  const ModelSet models = hard_drive_models();
  const auto o = service_options(r, models, 9);
  EXPECT_TRUE(o.adaptation_enabled);
  EXPECT_EQ(o.initial_thresholds, models.features->thresholds);
  EXPECT_EQ(o.decay_per_signal, std::vector<double>{-3.0});
  EXPECT_EQ(o.min_samples_per_task, 77u);
  EXPECT_EQ(o.update_period_ns, 2'500'000'000);
  EXPECT_EQ(o.classifier_instance, 9u);
  r.adaptation.enabled = false;
  EXPECT_FALSE(service_options(r, models, 9).adaptation_enabled);
}

ipc::SignalSampleRecord sample_at(std::uint64_t seq, std::int64_t timestamp_ns) {
  ipc::SignalSampleRecord s;
  s.sequence = seq;
  s.timestamp_ns = timestamp_ns;
  s.signal_count = 4;
  return s;
}

// docs/ipc.md "Label validity": while no symbol arrives, the ranking in force is republished
// against the newest sample every republish_period_ns of RT time; never before the first label,
// never after a writer restart, never when the period is 0.
TEST(ServiceClassifierService, RepublishesTheRankingInForceWhileNoSymbolArrives) {
  const ModelSet models = hard_drive_models();
  ClassifierServiceOptions o = pooled_options();
  o.republish_period_ns = 100'000'000;
  ClassifierService service(models.classifiers, o);
  EXPECT_FALSE(service.republish(sample_at(0, 500'000'000), 0));  // no label yet
  const auto first = service.on_event(event(0, 17), 0);
  ASSERT_TRUE(first);
  const std::int64_t t0 = first->source_event_timestamp_ns;
  std::vector<ipc::TaskLabel> republished;
  for (std::uint64_t k = 1; k <= 1000; ++k) {  // 1 s of 1 kHz samples
    if (auto l = service.republish(sample_at(k, t0 + static_cast<std::int64_t>(k) * 1'000'000),
                                   static_cast<std::int64_t>(k))) {
      republished.push_back(*l);
    }
  }
  ASSERT_EQ(republished.size(), 10U);
  for (std::size_t i = 0; i < republished.size(); ++i) {
    const auto& l = republished[i];
    EXPECT_EQ(l.source_kind, static_cast<std::uint8_t>(ipc::LabelSource::signal_sample));
    EXPECT_EQ(l.source_event_sequence, 100 * (i + 1));
    EXPECT_EQ(l.source_event_timestamp_ns,
              t0 + static_cast<std::int64_t>(100 * (i + 1)) * 1'000'000);
    EXPECT_EQ(l.sequence, first->sequence + 1 + i);
    EXPECT_EQ(l.ranking, first->ranking);
    EXPECT_EQ(l.scores, first->scores);
  }
  EXPECT_EQ(service.stats().republished, 10U);
  // A new symbol's label restarts the period; a writer restart forgets the ranking.
  const auto next = service.on_event(event(2000, 3), 0);
  ASSERT_TRUE(next);
  EXPECT_FALSE(service.republish(sample_at(2000, next->source_event_timestamp_ns + 99'000'000), 0));
  EXPECT_TRUE(service.republish(sample_at(2001, next->source_event_timestamp_ns + 100'000'000), 0));
  service.writer_restarted(77);
  EXPECT_FALSE(
      service.republish(sample_at(5000, next->source_event_timestamp_ns + 900'000'000), 0));
  ClassifierService never(models.classifiers, pooled_options());  // republish_period_ns 0
  ASSERT_TRUE(never.on_event(event(0, 17), 0));
  EXPECT_FALSE(never.republish(sample_at(1, 10'000'000'000), 0));
}

TEST(ServiceClassifierService, TheRepublishPeriodComesFromIpcLabels) {
  config::Configuration c;
  c.ipc.labels.republish_period_s = 0.25;
  const auto o = service_options(c, hard_drive_models(), 9);
  EXPECT_EQ(o.republish_period_ns, 250'000'000);
  EXPECT_EQ(o.classifier_instance, 9u);
}

TEST(ServiceClassifierService, TheInitialThresholdsArePublishableWithAndWithoutAdaptation) {
  // The RT side extracts no features before its first ThresholdUpdate, so the service must be
  // able to publish the model's thresholds before any adaptation has happened.
  config::RecognitionParameters r;
  const ModelSet models = hard_drive_models();
  for (const bool adaptation : {true, false}) {
    r.adaptation.enabled = adaptation;
    ClassifierService service(models.classifiers, service_options(r, models, 9));
    const auto u = service.threshold_update(123);
    ASSERT_TRUE(u.has_value()) << "adaptation " << adaptation;
    EXPECT_EQ(u->publish_timestamp_ns, 123);
    const auto& expected = models.features->thresholds;
    ASSERT_EQ(u->signal_count, expected.size());
    ASSERT_EQ(u->thresholds_per_signal, expected[0].size());
    for (std::size_t d = 0; d < expected.size(); ++d) {
      for (std::size_t k = 0; k < expected[d].size(); ++k) {
        EXPECT_EQ(u->thresholds[d][k], expected[d][k]);
      }
    }
    // The model's trained hysteresis goes with the thresholds (the RT quantiser must use it).
    ASSERT_EQ(u->has_hysteresis, 1);
    for (std::size_t d = 0; d < expected.size(); ++d) {
      EXPECT_EQ(u->hysteresis[d], models.features->hysteresis[d]);
    }
    EXPECT_EQ(service.threshold_update(124)->sequence, u->sequence + 1);
  }
  ClassifierService without(models.classifiers, pooled_options());
  EXPECT_FALSE(without.threshold_update(0).has_value());
}

// AGR §2.5: the model file's agreement thresholds travel with the feature thresholds, in the
// initial update and in every adapted one; without features they still go out on their own.
TEST(ServiceClassifierService, TheModelFilesAgreementThresholdsGoWithEveryUpdate) {
  config::RecognitionParameters r;
  ModelSet models = hard_drive_models();
  models.agreement_thresholds =
      AgreementThresholdModel{23.5, 1.75, std::array<double, 3>{2.5, 3.5, 4.5}};
  ClassifierService service(models.classifiers, service_options(r, models, 9));
  const auto u = service.threshold_update(1);
  ASSERT_TRUE(u.has_value());
  EXPECT_EQ(u->agreement_present, ipc::kAgreementAll);
  EXPECT_EQ(u->agreement_transportation_force_n, 23.5);
  EXPECT_EQ(u->agreement_positioning_force_n, 1.75);
  EXPECT_EQ(u->agreement_carrying_acceleration_m_per_s2, (std::array<double, 3>{2.5, 3.5, 4.5}));

  models.features.reset();
  models.agreement_thresholds->transportation_interactive_force_n.reset();
  ClassifierService only_agreement(models.classifiers, service_options(r, models, 9));
  const auto a = only_agreement.threshold_update(2);
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->signal_count, 0);
  EXPECT_EQ(a->thresholds_per_signal, 0);
  EXPECT_EQ(a->agreement_present, ipc::kAgreementPositioning | ipc::kAgreementCarrying);

  models.agreement_thresholds->positioning_interactive_force_n = -1.0;
  EXPECT_THAT([&] { ClassifierService bad(models.classifiers, service_options(r, models, 9)); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("agreement threshold positioning.interactive_force_n: expected a "
                            "finite number > 0, got -1")));
}

TEST(ServiceClassifierService, AlphabetCheckNamesBothSizes) {
  config::FeatureParameters f;  // 4 signals, G = 4: M = 256
  EXPECT_EQ(check_alphabet(f, hard_drive_models()), "");
  f.subranges = 8;  // 3 bits per signal: M = 4096
  EXPECT_THAT(check_alphabet(f, hard_drive_models()),
              HasSubstr("model alphabet has 256 symbols, but recognition.features gives"));
  EXPECT_THAT(check_alphabet(f, hard_drive_models()), HasSubstr("= 4096"));
  config::FeatureParameters swapped;
  std::swap(swapped.signals[0], swapped.signals[1]);
  EXPECT_THAT(check_alphabet(swapped, hard_drive_models()),
              HasSubstr("signal 0 is human_force_norm, but recognition.features.signals[0] is "
                        "environment_force_norm"));
}

TEST(ServiceClassifierService, InstancesAreNonZeroAndDiffer) {
  const auto a = make_classifier_instance();
  const auto b = make_classifier_instance();
  EXPECT_NE(a, 0u);
  EXPECT_NE(b, 0u);
  EXPECT_NE(a, b);
}

}  // namespace
}  // namespace teleassist::classifier
