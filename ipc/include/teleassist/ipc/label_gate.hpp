#pragma once
// Label safety on the RT side [DESIGN §4, §6]: a TaskLabel drives the assistance only if it is
// fresh, well-formed, answers a record this RT run actually sent (same epoch, and a
// (sequence, timestamp) pair the gate recorded when the feature event or the signal sample was
// pushed, by the label's source_kind) and is newer than the last one accepted; anything else is
// counted by reason and ignored. When no valid label is left (none yet, or the last one grew
// stale) the assistance falls back to none — a bad label is never a stop.
//
// Label validity (THMS §IV-B2, AGR §2.4; docs/ipc.md "Label validity"): the classifier answers
// every feature event and, while no symbol arrives, republishes the ranking in force against the
// newest signal sample it read (LabelSource::signal_sample). So a label stays valid for as long
// as the classifier lives and keeps up with the stream, however long a quiet phase lasts, and a
// dead or stalled classifier's label is stale `timeout` after the last record it answered.
//
// Restart of the classifier: the label carries `classifier_instance` (chosen at the classifier's
// start, never 0). Within one instance the sequence number must strictly increase. A label from
// another instance is accepted (and the gate follows the new instance) when it answers an event
// no older than the last accepted label's source event; this accepts a restarted classifier at
// once and rejects a late label of an earlier instance, whose source event is older. Once the
// last accepted label is stale there is no ordering any more: a label with an absurd sequence
// number (UINT64_MAX) cannot lock out every later instance or sequence for ever.
//
// Arithmetic on the label's timestamps saturates: a hostile INT64_MIN or INT64_MAX is stale or
// from the future, never wraps into "fresh".

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "teleassist/ipc/messages.hpp"

namespace teleassist::ipc {

enum class LabelVerdict : std::uint8_t {
  accepted,
  stale,              // now − source_event_timestamp_ns > timeout
  from_future,        // source event later than now (+ tolerance): not from this RT run's clock
  bad_instance,       // classifier_instance == 0
  bad_task_id,        // a ranking entry ≥ kTaskCount
  not_a_permutation,  // ranking repeats a task
  non_finite_score,   // a score is NaN or ±inf
  not_newer,          // same instance, sequence ≤ last accepted (duplicate or reordered)
  older_instance,     // other instance, but its source is older than the last accepted one's
  wrong_epoch,        // source_epoch is not this RT run's event-stream epoch
  unknown_event,      // (source sequence, source timestamp) is no event (or, by source_kind,
                      // sample) this run recorded, or source_kind is no LabelSource
};
inline constexpr std::size_t kLabelVerdictCount = 11;
[[nodiscard]] std::string_view to_string(LabelVerdict verdict) noexcept;

// Freshness and form only (no history); RT-safe, noexcept.
[[nodiscard]] LabelVerdict check_label(const TaskLabel& label, std::int64_t now_ns,
                                       std::int64_t timeout_ns,
                                       std::int64_t future_tolerance_ns) noexcept;

// The event → label latency a label measures when it arrives at `now_ns`: its source event's
// sample time to now (both CLOCK_MONOTONIC of this host). Only for a label that answers a feature
// event: one republished against a signal sample (LabelSource::signal_sample) times that sample,
// which does not wake the classifier (docs/timing.md), and is no event → label figure. nullopt
// too for a timestamp that is none (≤ 0) or later than now. RT-safe.
[[nodiscard]] constexpr std::optional<std::int64_t> event_to_label_ns(
    const TaskLabel& label, std::int64_t now_ns) noexcept {
  if (label.source_kind != static_cast<std::uint8_t>(LabelSource::feature_event) ||
      label.source_event_timestamp_ns <= 0 || label.source_event_timestamp_ns > now_ns) {
    return std::nullopt;
  }
  return now_ns - label.source_event_timestamp_ns;
}

// The stateful gate; every member is RT-safe (noexcept, no allocation).
class LabelGate {
 public:
  struct Options {
    std::int64_t timeout_ns = 500'000'000;         // ipc.labels.timeout_s
    std::int64_t future_tolerance_ns = 1'000'000;  // clock skew between threads of one host
  };
  // Events remembered for matching: a label must answer one of the last kSentEventCapacity
  // events sent (at 1 kHz and ≤ 4 events per cycle that is ≥ 256 ms, and real streams carry far
  // fewer events than one per cycle; an older event's label is stale at the default timeout).
  static constexpr std::size_t kSentEventCapacity = 4096;
  static_assert((kSentEventCapacity & (kSentEventCapacity - 1)) == 0);
  // Signal samples remembered for republished labels: 4096 samples are 4 s at 1 kHz, far more
  // than a classifier that keeps up lags behind (it republishes against the newest it read).
  static constexpr std::size_t kSentSampleCapacity = 4096;
  static_assert((kSentSampleCapacity & (kSentSampleCapacity - 1)) == 0);

  explicit LabelGate(Options options) noexcept : options_(options) {}

  // The epoch of the event stream this RT run writes (EventStreamWriter::epoch(), the DDS
  // forwarder's epoch); labels must carry it in source_epoch. 0 (the default) checks nothing:
  // an in-process run without a stream.
  void set_epoch(std::uint64_t epoch) noexcept { epoch_ = epoch; }
  [[nodiscard]] std::uint64_t epoch() const noexcept { return epoch_; }
  // The RT side pushed the event (sequence, timestamp_ns) to the classifier; only labels naming
  // exactly such a pair are accepted. RT-safe.
  void note_event_sent(std::uint64_t sequence, std::int64_t timestamp_ns) noexcept {
    sent_[sequence & (kSentEventCapacity - 1)] = {sequence, timestamp_ns, true};
  }
  // The RT side pushed the signal sample (sequence, timestamp_ns); a republished label
  // (source_kind signal_sample) must name exactly such a pair. RT-safe.
  void note_sample_sent(std::uint64_t sequence, std::int64_t timestamp_ns) noexcept {
    sent_samples_[sequence & (kSentSampleCapacity - 1)] = {sequence, timestamp_ns, true};
  }

  // Offers a label received at `now_ns`; returns why it was accepted or rejected.
  LabelVerdict offer(const TaskLabel& label, std::int64_t now_ns) noexcept;

  // The label in force at `now_ns`, or nullptr: no valid label, assistance none.
  [[nodiscard]] const TaskLabel* valid_label(std::int64_t now_ns) const noexcept;

  [[nodiscard]] std::uint64_t accepted() const noexcept { return counts_[0]; }
  [[nodiscard]] std::uint64_t rejected(LabelVerdict reason) const noexcept {
    return counts_[static_cast<std::size_t>(reason)];
  }
  [[nodiscard]] std::uint64_t rejected_total() const noexcept;
  // Times the gate followed a new classifier instance.
  [[nodiscard]] std::uint64_t instance_changes() const noexcept { return instance_changes_; }

 private:
  struct SentEvent {
    std::uint64_t sequence = 0;
    std::int64_t timestamp_ns = 0;
    bool used = false;
  };
  [[nodiscard]] bool was_sent(const TaskLabel& label) const noexcept;

  Options options_;
  std::uint64_t epoch_ = 0;
  std::array<SentEvent, kSentEventCapacity> sent_{};
  std::array<SentEvent, kSentSampleCapacity> sent_samples_{};
  TaskLabel last_{};
  bool has_last_ = false;
  std::uint64_t instance_changes_ = 0;
  std::array<std::uint64_t, kLabelVerdictCount> counts_{};
};

}  // namespace teleassist::ipc
