#pragma once
// The ipc objects' options from the validated `ipc` configuration section (config/ipc.hpp).

#include "teleassist/config/ipc.hpp"
#include "teleassist/ipc/event_stream.hpp"
#include "teleassist/ipc/label_gate.hpp"

namespace teleassist::ipc {

[[nodiscard]] EventStreamOptions event_stream_options(const config::EventStreamParameters& p);
[[nodiscard]] LabelGate::Options label_gate_options(const config::LabelParameters& p) noexcept;

}  // namespace teleassist::ipc
