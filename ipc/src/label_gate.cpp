// LabelGate rules: label_gate.hpp and docs/ipc.md §"Label gate".

#include "teleassist/ipc/label_gate.hpp"

#include <cmath>

namespace teleassist::ipc {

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
  }
  return "?";
}

LabelVerdict check_label(const TaskLabel& label, std::int64_t now_ns, std::int64_t timeout_ns,
                         std::int64_t future_tolerance_ns) noexcept {
  if (label.classifier_instance == 0) return LabelVerdict::bad_instance;
  // Freshness is measured on the RT host's own clock: the source event's timestamp came from
  // this process, so it is comparable even when the classifier runs on another host.
  if (label.source_event_timestamp_ns > now_ns + future_tolerance_ns) {
    return LabelVerdict::from_future;
  }
  if (now_ns - label.source_event_timestamp_ns > timeout_ns) return LabelVerdict::stale;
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
  if (verdict == LabelVerdict::accepted && has_last_) {
    if (label.classifier_instance == last_.classifier_instance) {
      if (label.sequence <= last_.sequence) verdict = LabelVerdict::not_newer;
    } else if (label.source_event_sequence < last_.source_event_sequence) {
      verdict = LabelVerdict::older_instance;
    } else {
      ++instance_changes_;
    }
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
  if (now_ns - last_.source_event_timestamp_ns > options_.timeout_ns) return nullptr;
  return &last_;
}

std::uint64_t LabelGate::rejected_total() const noexcept {
  std::uint64_t total = 0;
  for (std::size_t i = 1; i < counts_.size(); ++i) total += counts_[i];
  return total;
}

}  // namespace teleassist::ipc
