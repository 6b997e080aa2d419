// Configuration → ipc options (the config loader has validated every range already).

#include "teleassist/ipc/from_config.hpp"

#include <cmath>

namespace teleassist::ipc {

EventStreamOptions event_stream_options(const config::EventStreamParameters& p) {
  EventStreamOptions o;
  o.name = p.name;
  o.geometry.event_capacity = static_cast<std::uint64_t>(p.event_capacity);
  o.geometry.sample_capacity = static_cast<std::uint64_t>(p.sample_capacity);
  o.access = p.access == config::ShmAccess::group ? SegmentAccess::group : SegmentAccess::owner;
  o.group = p.group;
  return o;
}

LabelGate::Options label_gate_options(const config::LabelParameters& p) noexcept {
  LabelGate::Options o;
  o.timeout_ns = std::llround(p.timeout_s * 1e9);
  return o;
}

}  // namespace teleassist::ipc
