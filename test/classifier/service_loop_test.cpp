// run_service_loop over a scripted EventSource: it keeps trying to attach, publishes the
// thresholds after every attach, answers every event with one label, resets the history on a
// new writer epoch, re-attaches after the source detached, and stops on the stop flag.

#include "teleassist/classifier_service/service_loop.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <deque>
#include <string>
#include <vector>

#include "teleassist/classifier_service/model_file.hpp"

namespace teleassist::classifier {
namespace {

// What the RT side would write: per attach, a number of failed attempts first, then the events
// of one or more epochs. When a segment is read it is replaced (detach); after the last one
// it sets the stop flag.
class ScriptedSource final : public EventSource {
 public:
  struct Segment {
    int failed_attaches = 0;
    std::deque<std::pair<std::uint64_t, ipc::FeatureEventRecord>> events;  // (epoch, event)
  };
  ScriptedSource(std::vector<Segment> segments, std::atomic<bool>& stop)
      : segments_(std::move(segments)), stop_(stop) {}

  bool attach() override {
    if (segments_.at(current_).failed_attaches-- > 0) return false;
    attached_ = true;
    ++attaches;
    // Like the shm segment: the writer's epoch is known at attach.
    const auto& events = segments_[current_].events;
    if (!events.empty()) epoch_ = events.front().first;
    return true;
  }
  [[nodiscard]] bool attached() const override { return attached_; }
  bool pop_event(ipc::FeatureEventRecord& out) override {
    auto& events = segments_[current_].events;
    if (events.empty()) return false;
    epoch_ = events.front().first;
    out = events.front().second;
    events.pop_front();
    return true;
  }
  bool pop_sample(ipc::SignalSampleRecord& /*out*/) override { return false; }
  [[nodiscard]] std::uint64_t epoch() const override { return epoch_; }
  std::string_view idle() override {
    if (current_ + 1 < segments_.size()) {
      ++current_;  // the segment was replaced
      attached_ = false;
    } else {
      stop_.store(true);
    }
    return "alive";
  }
  [[nodiscard]] std::string name() const override { return "scripted"; }
  [[nodiscard]] std::uint64_t events_skipped() const override { return 0; }
  [[nodiscard]] std::uint64_t samples_missed() const override { return 0; }

  int attaches = 0;

 private:
  std::vector<Segment> segments_;
  std::size_t current_ = 0;
  bool attached_ = false;
  std::uint64_t epoch_ = 0;
  std::atomic<bool>& stop_;
};

struct RecordingOutput final : ServiceOutput {
  void publish(const ipc::TaskLabel& label) override {
    order.push_back('L');
    labels.push_back(label);
  }
  void publish(const ipc::ThresholdUpdate& update) override {
    order.push_back('T');
    updates.push_back(update);
  }
  std::string order;
  std::vector<ipc::TaskLabel> labels;
  std::vector<ipc::ThresholdUpdate> updates;
};

ipc::FeatureEventRecord event(std::uint64_t sequence) {
  ipc::FeatureEventRecord e;
  e.sequence = sequence;
  e.symbol = static_cast<std::uint32_t>(sequence % 7);
  e.signal_count = 4;
  return e;
}

ClassifierService hard_drive_service() {
  static const ModelSet models =
      read_model_file(std::string(TELEASSIST_SOURCE_DIR) + "/config/models/hard_drive.yaml");
  ClassifierServiceOptions o;
  o.classifier_instance = 5;
  o.initial_thresholds = models.features->thresholds;  // so that attach publishes thresholds
  return ClassifierService(models.classifiers, o);
}

TEST(ServiceLoop, PublishesThresholdsAtAttachThenOneLabelPerEventAndFollowsEpochs) {
  std::atomic<bool> stop{false};
  ScriptedSource::Segment first;
  first.failed_attaches = 3;  // the RT process is not there yet
  for (std::uint64_t s = 0; s < 5; ++s) first.events.emplace_back(11, event(s));
  for (std::uint64_t s = 0; s < 4; ++s) first.events.emplace_back(12, event(s));  // RT restarted
  ScriptedSource::Segment second;  // replaced segment (another geometry), a third RT run
  for (std::uint64_t s = 0; s < 2; ++s) second.events.emplace_back(13, event(s));
  ScriptedSource source({first, second}, stop);
  RecordingOutput output;
  ClassifierService service = hard_drive_service();

  ServiceLoopOptions options;
  options.stop = &stop;
  const ServiceLoopResult result = run_service_loop(service, source, output, options);

  EXPECT_EQ(source.attaches, 2);
  EXPECT_EQ(output.order, "TLLLLLLLLLTLL");
  EXPECT_EQ(result.labels_published, 11u);
  EXPECT_EQ(result.updates_published, 2u);
  EXPECT_EQ(service.stats().events, 11u);
  EXPECT_EQ(service.stats().events_missed, 0u);    // each run's sequence restarts without a gap
  EXPECT_EQ(service.stats().writer_restarts, 3u);  // epochs 11, 12, 13
  for (std::size_t i = 0; i < output.labels.size(); ++i) {
    EXPECT_EQ(output.labels[i].sequence, i);  // one label sequence across RT runs
  }
  EXPECT_GT(result.classify_us.max(), 0.0);
}

TEST(ServiceLoop, StopsAtOnceWhenTheStopFlagIsSet) {
  std::atomic<bool> stop{true};
  ScriptedSource source({ScriptedSource::Segment{}}, stop);
  RecordingOutput output;
  ClassifierService service = hard_drive_service();
  ServiceLoopOptions options;
  options.stop = &stop;
  const ServiceLoopResult result = run_service_loop(service, source, output, options);
  EXPECT_EQ(source.attaches, 0);
  EXPECT_TRUE(output.order.empty());
  EXPECT_EQ(result.labels_published, 0u);
}

TEST(ServiceLoop, LatencyHistogramQuantilesAreBinUpperBoundsCappedAtTheMax) {
  LatencyHistogram h;
  EXPECT_EQ(h.quantile(0.5), 0.0);
  for (int i = 0; i < 99; ++i) h.add(3.2);
  h.add(250.5);
  EXPECT_EQ(h.quantile(0.5), 4.0);    // bin [3, 4) µs
  EXPECT_EQ(h.quantile(0.99), 4.0);   // 99 of 100 in that bin
  EXPECT_EQ(h.quantile(1.0), 250.5);  // the exact max, not the bin bound 251
  EXPECT_EQ(h.max(), 250.5);
}

}  // namespace
}  // namespace teleassist::classifier
