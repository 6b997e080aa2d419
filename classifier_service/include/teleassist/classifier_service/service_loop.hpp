#pragma once
// The loop of the classifier process [DESIGN §7]: one loop over an EventSource (the RT
// process's shared-memory event stream, or its DDS mirror for a remote classifier, docs/ipc.md)
// that feeds a ClassifierService and hands its TaskLabels and ThresholdUpdates to a
// ServiceOutput (DDS in teleassist-classifier, a recorder in the tests). Not RT: it runs in
// the classifier process, below the RT loop's priority.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/classifier_service/classifier_service.hpp"
#include "teleassist/ipc/event_stream.hpp"
#include "teleassist/ipc/messages.hpp"

namespace teleassist::classifier {

// Where the feature events and signal samples come from.
class EventSource {
 public:
  virtual ~EventSource() = default;
  // Readies the source (shm: attaches once the RT process created the segment); false: not
  // yet, the loop calls it again after a short sleep.
  virtual bool attach() = 0;
  [[nodiscard]] virtual bool attached() const = 0;
  virtual bool pop_event(ipc::FeatureEventRecord& out) = 0;
  virtual bool pop_sample(ipc::SignalSampleRecord& out) = 0;
  // Writer epoch of the last popped event (0: none yet); a new value is a new RT run.
  [[nodiscard]] virtual std::uint64_t epoch() const = 0;
  // Nothing was waiting: waits briefly for more and returns the writer's state for the status
  // line ("alive", "absent", "stale", "dead"). May detach (shm: the segment was replaced by a
  // writer of another geometry); the loop then calls attach() again.
  virtual std::string_view idle() = 0;
  // What the loop reads, for its messages ("/teleassist_events", "rt/teleassist/… (DDS)").
  [[nodiscard]] virtual std::string name() const = 0;
  // Events skipped at attach or at a writer restart (not classified, not gaps).
  [[nodiscard]] virtual std::uint64_t events_skipped() const = 0;
  // Signal samples lost on the way (sequence gaps within one epoch).
  [[nodiscard]] virtual std::uint64_t samples_missed() const = 0;
};

// Where the labels and threshold updates go.
class ServiceOutput {
 public:
  virtual ~ServiceOutput() = default;
  virtual void publish(const ipc::TaskLabel& label) = 0;
  virtual void publish(const ipc::ThresholdUpdate& update) = 0;
};

// The shared-memory event stream of the RT process on the same host (docs/ipc.md).
class ShmEventSource final : public EventSource {
 public:
  // idle() sleeps on the segment's futex until the next event (or kIdleWait); `spin`: re-check
  // the ring that long first (spin-then-sleep; 0 = sleep at once, what teleassist-classifier
  // does: docs/timing.md compares the two).
  static constexpr std::chrono::milliseconds kIdleWait{1};
  explicit ShmEventSource(ipc::EventStreamOptions options,
                          std::chrono::nanoseconds spin = std::chrono::nanoseconds(0));
  bool attach() override;  // throws ipc::IpcError when the segment does not match
  [[nodiscard]] bool attached() const override { return reader_.has_value(); }
  bool pop_event(ipc::FeatureEventRecord& out) override { return reader_->pop_event(out); }
  bool pop_sample(ipc::SignalSampleRecord& out) override { return reader_->pop_sample(out); }
  [[nodiscard]] std::uint64_t epoch() const override { return reader_ ? reader_->epoch() : 0; }
  std::string_view idle() override;
  [[nodiscard]] std::string name() const override { return options_.name; }
  [[nodiscard]] std::uint64_t events_skipped() const override;
  // None unseen: a full ring drops and the writer counts it (ipc::EventStreamWriter).
  [[nodiscard]] std::uint64_t samples_missed() const override { return 0; }

 private:
  ipc::EventStreamOptions options_;
  std::chrono::nanoseconds spin_;
  std::optional<ipc::EventStreamReader> reader_;
  std::uint64_t events_skipped_closed_ = 0;  // by the readers of replaced segments
};

// classify_us in 1 µs bins up to 100 ms (fixed memory however long the run), plus the exact max.
class LatencyHistogram {
 public:
  void add(double us);
  [[nodiscard]] double quantile(double q) const;
  [[nodiscard]] double max() const { return max_; }

 private:
  static constexpr std::size_t kBins = 100'000;
  std::vector<std::uint64_t> bins_ = std::vector<std::uint64_t>(kBins, 0);
  std::uint64_t count_ = 0;
  double max_ = 0.0;
};

struct ServiceLoopOptions {
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by a signal handler) to end the loop
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  std::ostream* log = nullptr;  // attach / restart messages ("teleassist-classifier: …")
  bool status_line = false;     // a once-a-second "\r…" status line on `log` (a terminal)
};

struct ServiceLoopResult {
  std::uint64_t labels_published = 0;
  std::uint64_t updates_published = 0;
  LatencyHistogram classify_us;  // event popped → label published (score_us + publish_us)
  LatencyHistogram score_us;     // event popped → label computed (ClassifierService::on_event)
  LatencyHistogram publish_us;   // the label's ServiceOutput::publish (DDS write)
  // Event sample time → popped here (RT cycle after the sample, ring, the classifier's wake-up).
  LatencyHistogram event_age_at_pop_us;
};

// Runs until *stop or the deadline. After every attach the current thresholds are published
// (the RT side extracts no features before its first ThresholdUpdate, transient-local); a new
// writer epoch resets the service's history (ClassifierService::writer_restarted).
ServiceLoopResult run_service_loop(ClassifierService& service, EventSource& source,
                                   ServiceOutput& output, const ServiceLoopOptions& options);

}  // namespace teleassist::classifier
