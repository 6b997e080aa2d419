// LabelGate rules: label_gate.hpp and docs/ipc.md §"Label gate".

#include "teleassist/ipc/label_gate.hpp"

#include <cmath>
#include <limits>

namespace teleassist::ipc {

namespace {

// a − b saturated to the int64 range: a label's timestamps come from another process and may be
// anything, and a wrapped difference would turn INT64_MIN into "fresh".
constexpr std::int64_t saturating_sub(std::int64_t a, std::int64_t b) noexcept {
  std::int64_t difference = 0;
  if (__builtin_sub_overflow(a, b, &difference)) {
    return b < 0 ? std::numeric_limits<std::int64_t>::max()
                 : std::numeric_limits<std::int64_t>::min();
  }
  return difference;
}

}  // namespace

std::string_view to_string(LabelVerdict verdict) noexcept {
  switch (verdict) {
    case LabelVerdict::accepted:
      return "accepted";
    case LabelVerdict::stale:
      return "stale";
    case LabelVerdict::from_future:
      return "from_future";
    case LabelVerdict::bad_instance:
      return "bad_instance";
    case LabelVerdict::bad_task_id:
      return "bad_task_id";
    case LabelVerdict::not_a_permutation:
      return "not_a_permutation";
    case LabelVerdict::non_finite_score:
      return "non_finite_score";
    case LabelVerdict::not_newer:
      return "not_newer";
    case LabelVerdict::older_instance:
      return "older_instance";
    case LabelVerdict::wrong_epoch:
      return "wrong_epoch";
    case LabelVerdict::unknown_event:
      return "unknown_event";
  }
  return "?";
}

LabelVerdict check_label(const TaskLabel& label, std::int64_t now_ns, std::int64_t timeout_ns,
                         std::int64_t future_tolerance_ns) noexcept {
  if (label.classifier_instance == 0) return LabelVerdict::bad_instance;
  // Freshness is measured on the RT host's own clock: the source event's timestamp came from
  // this process, so it is comparable even when the classifier runs on another host.
  if (saturating_sub(label.source_event_timestamp_ns, now_ns) > future_tolerance_ns) {
    return LabelVerdict::from_future;
  }
  if (saturating_sub(now_ns, label.source_event_timestamp_ns) > timeout_ns) {
    return LabelVerdict::stale;
  }
  unsigned seen = 0;
  for (const std::uint8_t task : label.ranking) {
    if (task >= kTaskCount) return LabelVerdict::bad_task_id;
    const unsigned bit = 1U << task;
    if ((seen & bit) != 0) return LabelVerdict::not_a_permutation;
    seen |= bit;
  }
  for (const double score : label.scores) {
    if (!std::isfinite(score)) return LabelVerdict::non_finite_score;
  }
  return LabelVerdict::accepted;
}

LabelVerdict LabelGate::offer(const TaskLabel& label, std::int64_t now_ns) noexcept {
  LabelVerdict verdict =
      check_label(label, now_ns, options_.timeout_ns, options_.future_tolerance_ns);
  if (verdict == LabelVerdict::accepted && epoch_ != 0 && label.source_epoch != epoch_) {
    verdict = LabelVerdict::wrong_epoch;
  }
  // The history orders labels only while the last accepted one is in force; a stale one (or one
  // with an absurd sequence number, which is stale after the timeout) no longer blocks anyone.
  if (verdict == LabelVerdict::accepted && valid_label(now_ns) != nullptr) {
    if (label.classifier_instance == last_.classifier_instance) {
      if (label.sequence <= last_.sequence) verdict = LabelVerdict::not_newer;
    } else if (label.source_kind == last_.source_kind
                   ? label.source_event_sequence < last_.source_event_sequence
                   : label.source_event_timestamp_ns < last_.source_event_timestamp_ns) {
      // Events and samples count in sequences of their own; across kinds, the RT clock orders.
      verdict = LabelVerdict::older_instance;
    }
  }
  if (verdict == LabelVerdict::accepted && !was_sent(label)) verdict = LabelVerdict::unknown_event;
  if (verdict == LabelVerdict::accepted && has_last_ &&
      label.classifier_instance != last_.classifier_instance) {
    ++instance_changes_;
  }
  ++counts_[static_cast<std::size_t>(verdict)];
  if (verdict == LabelVerdict::accepted) {
    last_ = label;
    has_last_ = true;
  }
  return verdict;
}

const TaskLabel* LabelGate::valid_label(std::int64_t now_ns) const noexcept {
  if (!has_last_) return nullptr;
  if (saturating_sub(now_ns, last_.source_event_timestamp_ns) > options_.timeout_ns) return nullptr;
  return &last_;
}

bool LabelGate::was_sent(const TaskLabel& label) const noexcept {
  const auto source = static_cast<LabelSource>(label.source_kind);
  if (source != LabelSource::feature_event && source != LabelSource::signal_sample) return false;
  const SentEvent& e = source == LabelSource::feature_event
                           ? sent_[label.source_event_sequence & (kSentEventCapacity - 1)]
                           : sent_samples_[label.source_event_sequence & (kSentSampleCapacity - 1)];
  return e.used && e.sequence == label.source_event_sequence &&
         e.timestamp_ns == label.source_event_timestamp_ns;
}

std::uint64_t LabelGate::rejected_total() const noexcept {
  std::uint64_t total = 0;
  for (std::size_t i = 1; i < counts_.size(); ++i) total += counts_[i];
  return total;
}

}  // namespace teleassist::ipc
