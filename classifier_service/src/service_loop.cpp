#include "teleassist/classifier_service/service_loop.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <thread>
#include <utility>

namespace teleassist::classifier {

using Clock = std::chrono::steady_clock;

ShmEventSource::ShmEventSource(ipc::EventStreamOptions options, std::chrono::nanoseconds spin)
    : options_(std::move(options)), spin_(spin) {}

bool ShmEventSource::attach() {
  reader_ = ipc::EventStreamReader::try_open(options_);
  return reader_.has_value();
}

std::string_view ShmEventSource::idle() {
  const auto state = reader_->writer_state(ipc::monotonic_now_ns(), 1'000'000'000);
  if (reader_->segment_replaced()) {
    // A writer with another geometry recreated the segment: reopen it.
    events_skipped_closed_ += reader_->events_missed();
    reader_.reset();
    return ipc::to_string(state);
  }
  // Sleep until the writer's next event wakes us (futex, docs/ipc.md "Waking the classifier"),
  // at most kIdleWait so that the 1 kHz samples, which do not wake us, are drained too, and
  // absent/dead/stale writers are noticed (a new writer bumps the epoch; the next pop follows).
  reader_->wait_for_event(kIdleWait, spin_);
  return ipc::to_string(state);
}

std::uint64_t ShmEventSource::events_skipped() const {
  return events_skipped_closed_ + (reader_ ? reader_->events_missed() : 0);
}

void LatencyHistogram::add(double us) {
  max_ = std::max(max_, us);
  const auto bin = static_cast<std::size_t>(std::clamp(us, 0.0, double{kBins - 1}));
  ++bins_[bin];
  ++count_;
}

double LatencyHistogram::quantile(double q) const {
  if (count_ == 0) return 0.0;
  const auto target = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < kBins; ++b) {
    seen += bins_[b];
    if (seen >= std::max<std::uint64_t>(target, 1)) return std::min(double(b) + 1.0, max_);
  }
  return max_;
}

ServiceLoopResult run_service_loop(ClassifierService& service, EventSource& source,
                                   ServiceOutput& output, const ServiceLoopOptions& options) {
  ServiceLoopResult result;
  const auto stopped = [&] {
    return (options.stop != nullptr && options.stop->load(std::memory_order_relaxed)) ||
           Clock::now() >= options.deadline;
  };
  const auto publish_thresholds = [&] {
    if (auto update = service.threshold_update(ipc::monotonic_now_ns())) {
      output.publish(*update);
      ++result.updates_published;
    }
  };
  std::uint64_t followed_epoch = 0;  // the RT run whose symbols the history holds
  const auto follow_epoch = [&] {
    if (source.epoch() == followed_epoch) return;
    followed_epoch = source.epoch();
    service.writer_restarted(followed_epoch);  // a new RT run: its symbols start afresh
    if (options.log != nullptr) {
      *options.log << fmt::format("teleassist-classifier: following the RT run {:016x} on {}\n",
                                  followed_epoch, source.name());
    }
  };
  std::string_view writer_state = "absent";
  auto next_status = Clock::now() + std::chrono::seconds(1);

  while (!stopped()) {
    if (!source.attached()) {
      if (!source.attach()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        continue;
      }
      if (options.log != nullptr) {
        *options.log << fmt::format("teleassist-classifier: attached to {}\n", source.name());
      }
      follow_epoch();
      publish_thresholds();
    }
    bool busy = false;
    ipc::FeatureEventRecord event;
    for (int i = 0; i < 256 && source.pop_event(event); ++i) {
      busy = true;
      const std::int64_t popped_ns = ipc::monotonic_now_ns();
      // The event's sample time and popped_ns are both CLOCK_MONOTONIC of this host (the shm
      // stream; over DDS the clocks of two hosts: meaningful only when they are one).
      if (event.timestamp_ns > 0 && popped_ns >= event.timestamp_ns) {
        result.event_age_at_pop_us.add(static_cast<double>(popped_ns - event.timestamp_ns) /
                                       1000.0);
      }
      follow_epoch();
      if (auto label = service.on_event(event, popped_ns)) {
        const std::int64_t scored_ns = ipc::monotonic_now_ns();
        // Informational (messages.hpp): the write's time, so that the RT side can time the DDS
        // part of event → label (label_write_to_arrival_us, docs/timing.md).
        label->publish_timestamp_ns = scored_ns;
        output.publish(*label);
        const std::int64_t published_ns = ipc::monotonic_now_ns();
        ++result.labels_published;
        result.score_us.add(static_cast<double>(scored_ns - popped_ns) / 1000.0);
        result.publish_us.add(static_cast<double>(published_ns - scored_ns) / 1000.0);
        result.classify_us.add(static_cast<double>(published_ns - popped_ns) / 1000.0);
      }
    }
    ipc::SignalSampleRecord sample;
    for (int i = 0; i < 4096 && source.pop_sample(sample); ++i) {
      busy = true;
      if (auto update = service.on_sample(sample, ipc::monotonic_now_ns())) {
        output.publish(*update);
        ++result.updates_published;
      }
      // The label-publishing side: the ranking in force, republished while no symbol arrives.
      if (auto label = service.republish(sample, ipc::monotonic_now_ns())) {
        output.publish(*label);
        ++result.labels_published;
      }
    }
    if (!busy) writer_state = source.idle();
    if (options.status_line && options.log != nullptr && Clock::now() >= next_status) {
      next_status += std::chrono::seconds(1);
      const auto& s = service.stats();
      *options.log << fmt::format(
          "\rteleassist-classifier: events {} labels {} gaps {} thresholds {} writer {}   ",
          s.events, result.labels_published, s.events_missed, result.updates_published,
          writer_state);
    }
  }
  if (options.status_line && options.log != nullptr) *options.log << '\n';
  return result;
}

}  // namespace teleassist::classifier
