// StatusPublisher (status_publisher.hpp; docs/safety.md "Non-RT threads").

#include "teleassist/rt_core/status_publisher.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "teleassist/drivers/can_clock.hpp"

namespace teleassist::rt_core {

StatusPublisher::StatusPublisher(Publish publish, const Controller& controller,
                                 CycleStatistics& statistics, double rate_hz)
    : publish_(std::move(publish)), controller_(controller), statistics_(statistics) {
  if (!(rate_hz > 0.0)) throw std::invalid_argument("status publisher: rate must be > 0 Hz");
  period_ = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate_hz));
  thread_ = std::thread([this] { run(); });
}

StatusPublisher::~StatusPublisher() {
  done_.store(true, std::memory_order_release);
  thread_.join();
}

ipc::RtStatus build_status(const Controller& controller, CycleStatistics& statistics,
                           StatisticsSnapshot& snap, std::uint64_t sequence) {
  statistics.snapshot(snap);
  const auto& k = controller.counters();
  constexpr auto relaxed = std::memory_order_relaxed;
  ipc::RtStatus m;
  m.sequence = sequence;
  m.timestamp_ns = drivers::monotonic_now_ns();
  m.cycles = snap.cycles;
  m.overruns = snap.overruns;
  m.max_cycle_time_ns = static_cast<std::int64_t>(snap.compute.max_ns);
  m.events_dropped = k.events_dropped.load(relaxed);
  m.samples_dropped = k.samples_dropped.load(relaxed);
  m.labels_accepted = k.labels_accepted.load(relaxed);
  m.labels_rejected = k.labels_rejected.load(relaxed);
  m.safe_stop_latched = k.safe_stop_latched.load(relaxed) ? 1 : 0;
  m.label_valid = k.label_valid.load(relaxed) ? 1 : 0;
  m.active_task = k.active_task.load(relaxed);
  m.active_assistance = k.active_assistance.load(relaxed);
  m.first_stop_cause = k.first_cause.load(relaxed);
  m.stop_causes_at_latch = k.stop_causes_at_latch.load(relaxed);
  m.stop_causes_seen = k.stop_causes_seen.load(relaxed);
  m.stop_cycle = k.stop_cycle.load(relaxed);
  m.stop_cause_index = k.stop_cause_index.load(relaxed);
  m.safety_state = k.safety_state.load(relaxed);
  m.recovery_result = k.recovery_result.load(relaxed);
  m.recovery_blocking_causes = k.recovery_blocking_causes.load(relaxed);
  m.recovery_cycle = k.recovery_cycle.load(relaxed);
  m.drives_enabled = static_cast<std::uint16_t>(controller.drives_enabled());
  m.drives_configured = static_cast<std::uint16_t>(controller.drive_count());
  m.agreement_dc = k.agreement_dc.load(relaxed);
  m.agreement_mode = k.agreement_mode.load(relaxed);
  m.max_wakeup_latency_ns = statistics.take_window_max_wake_latency_ns();
  m.operator_input_lease_valid = k.operator_input_lease_valid.load(relaxed) ? 1 : 0;
  m.operator_input_rejected = k.operator_input_rejected.load(relaxed);
  m.console_instance = k.console_instance.load(relaxed);
  m.bus_count = static_cast<std::uint8_t>(std::min(controller.bus_count(), ipc::kStatusBuses));
  for (std::size_t b = 0; b < m.bus_count; ++b) {
    const BusErrors e = bus_errors_of(k.bus_errors[b].load(relaxed));
    m.bus_state[b] = e.state;
    m.bus_tx_errors[b] = e.tx_errors;
    m.bus_rx_errors[b] = e.rx_errors;
  }
  return m;
}

void StatusPublisher::run() noexcept {
  auto next = std::chrono::steady_clock::now();
  StatisticsSnapshot snap;
  std::uint64_t sequence = 0;
  while (!done_.load(std::memory_order_acquire)) {
    attempts_.fetch_add(1, std::memory_order_relaxed);
    if (faults_.run([&] { publish_(build_status(controller_, statistics_, snap, ++sequence)); })) {
      published_.fetch_add(1, std::memory_order_relaxed);
    }
    // Degraded: one attempt per second (a DDS error may be transient; the RT side is unaffected).
    next +=
        degraded() ? std::max(period_, std::chrono::nanoseconds(std::chrono::seconds(1))) : period_;
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;
    // Sleep in short steps so the destructor does not wait a degraded second.
    while (!done_.load(std::memory_order_acquire) && std::chrono::steady_clock::now() < next) {
      std::this_thread::sleep_until(
          std::min(next, std::chrono::steady_clock::now() + std::chrono::milliseconds(10)));
    }
  }
}

}  // namespace teleassist::rt_core
