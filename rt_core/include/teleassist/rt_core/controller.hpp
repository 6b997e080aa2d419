#pragma once
// Controller: the controller's side of every configured CAN bus plus the control cycle — what
// teleassist-rt runs once per period on its RT thread and what the lock-step simulation runs in
// one process (docs/cycle.md "Process wiring"). Per step(): receive on every bus → decode the
// JR3 and CiA 402 nodes into CycleInputs → label (LabelGate), thresholds and operator input from
// the RtInbox mailboxes → ControlCycle::step → drive commands and CSP targets → feature events
// and signal samples to the EventSink → telemetry record into the telemetry ring → transmit.
//
// Until every drive follows targets and every JR3 delivers wrenches, step() holds: operational
// drives are enabled at their measured position and the cycle is not run (docs/cycle.md).
//
// RT contract: step(), safe_stop_step() and the sink calls are noexcept and allocation-free
// after construction; construction opens the ports and may throw. Counters are atomics written
// only by the stepping thread, readable from any thread.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "teleassist/config/parameters.hpp"
#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/can_port.hpp"
#include "teleassist/drivers/cia402_drive.hpp"
#include "teleassist/drivers/jr3_sensor.hpp"
#include "teleassist/ipc/label_gate.hpp"
#include "teleassist/ipc/mailbox.hpp"
#include "teleassist/ipc/messages.hpp"
#include "teleassist/ipc/spsc_ring.hpp"
#include "teleassist/rt_core/control_cycle.hpp"
#include "teleassist/rt_core/cycle_io.hpp"
#include "teleassist/rt_core/cycle_statistics.hpp"

namespace teleassist::rt_core {

// Where feature events and signal samples go: the shared-memory event stream in teleassist-rt,
// the in-process classifier in the lock-step simulation. RT-safe implementations only.
class EventSink {
 public:
  virtual bool push_event(const ipc::FeatureEventRecord& event) noexcept = 0;  // false: dropped
  virtual bool push_sample(const ipc::SignalSampleRecord& sample) noexcept = 0;
  virtual void heartbeat(std::int64_t /*now_ns*/) noexcept {}
  // The epoch of the stream the events go to (TaskLabel::source_epoch must equal it); 0 = none
  // (the label gate then checks no epoch). Read once, at the Controller's construction.
  [[nodiscard]] virtual std::uint64_t epoch() const noexcept { return 0; }

 protected:
  EventSink() = default;
  ~EventSink() = default;
  EventSink(const EventSink&) = default;
  EventSink& operator=(const EventSink&) = default;
  EventSink(EventSink&&) = default;
  EventSink& operator=(EventSink&&) = default;
};

// A bus's error state and counters (TEC, REC) in one word (ControllerCounters::bus_errors), so
// the stepping thread publishes them together with one relaxed store.
struct BusErrors {
  std::uint8_t state = 0;  // drivers::CanBusState
  std::uint8_t tx_errors = 0;
  std::uint8_t rx_errors = 0;
};
[[nodiscard]] constexpr std::uint32_t bus_error_word(drivers::CanBusState state,
                                                     std::uint8_t tx_errors,
                                                     std::uint8_t rx_errors) noexcept {
  return static_cast<std::uint32_t>(state) << 16U | static_cast<std::uint32_t>(tx_errors) << 8U |
         rx_errors;
}
[[nodiscard]] constexpr BusErrors bus_errors_of(std::uint32_t word) noexcept {
  return {static_cast<std::uint8_t>(word >> 16U), static_cast<std::uint8_t>(word >> 8U),
          static_cast<std::uint8_t>(word)};
}

struct ControllerCounters {
  std::atomic<std::uint64_t> cycles{0};
  std::atomic<std::uint64_t> labels_accepted{0};
  std::atomic<std::uint64_t> labels_rejected{0};
  std::atomic<std::uint64_t> events_sent{0};
  std::atomic<std::uint64_t> events_dropped{0};
  std::atomic<std::uint64_t> samples_dropped{0};
  std::atomic<std::uint64_t> telemetry_dropped{0};
  std::atomic<std::uint64_t> faults{0};             // cycles with a safety cause present
  std::atomic<std::uint64_t> stopped_cycles{0};     // cycles not in `running`
  std::atomic<std::uint64_t> recovery_requests{0};  // counter increases acted upon
  std::atomic<std::uint64_t> console_changes{0};    // OperatorInput console_instance changes
  std::atomic<std::uint32_t> first_cause{0};        // SafetyCause of the latest latched stop
  // The latest latched stop's record (SafeStopRecord) and the supervisor's state and last
  // recovery decision (RecoveryStatus), copied by the stepping thread every cycle for RtStatus.
  // Each field is atomic on its own; a reader may see two fields from neighbouring cycles.
  std::atomic<std::uint32_t> stop_causes_at_latch{0};
  std::atomic<std::uint32_t> stop_causes_seen{0};
  std::atomic<std::uint64_t> stop_cycle{0};
  std::atomic<std::uint64_t> stop_cause_index{0};
  std::atomic<std::uint8_t> safety_state{static_cast<std::uint8_t>(SafetyState::running)};
  std::atomic<std::uint8_t> recovery_result{0};  // RecoveryResult
  std::atomic<std::uint32_t> recovery_blocking_causes{0};
  std::atomic<std::uint64_t> recovery_cycle{0};
  // DC (AGR eq. 2) of the active assistance as 0/1, NaN while the assistance is none; the
  // correction state machine's mode (CorrectionStateMachine::Mode).
  std::atomic<double> agreement_dc{std::numeric_limits<double>::quiet_NaN()};
  std::atomic<std::uint8_t> agreement_mode{0};
  // Operator input (docs/safety.md "Operator input lease"): whether the accepted console's
  // last sample is within its lease, samples from any other writer (rejected), and the accepted
  // console's instance (0 = none yet).
  std::atomic<bool> operator_input_lease_valid{false};
  std::atomic<std::uint64_t> operator_input_rejected{0};
  std::atomic<std::uint64_t> console_instance{0};
  // Per bus (the first ipc::kStatusBuses): CanBusState << 16 | TEC << 8 | REC, copied by the
  // stepping thread every cycle from the port (bus_error_word), for RtStatus.
  std::array<std::atomic<std::uint32_t>, ipc::kStatusBuses> bus_errors{};
  std::atomic<std::uint8_t> active_task{ipc::kNoLabel};  // TaskId of the valid label
  std::atomic<std::uint8_t> active_assistance{0};        // AssistanceId
  std::atomic<bool> safe_stop_latched{false};
  std::atomic<bool> label_valid{false};
};

class Controller {
 public:
  // Non-RT. Opens every bus of config.can (open_can_port with `clock`) and attaches one
  // Cia402Drive per can.drives entry, one Jr3Sensor per can.jr3 entry and a SYNC producer on
  // every bus with drives. `events` may be nullptr (no recognition output). Throws
  // std::invalid_argument for a configuration it cannot run and what open_can_port throws.
  Controller(const config::Configuration& config, drivers::CanClock& clock, EventSink* events,
             std::size_t telemetry_capacity = 8192);
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;
  Controller(Controller&&) = delete;
  Controller& operator=(Controller&&) = delete;

  // RT. One period at `now_ns` (the clock's time).
  void step(std::int64_t now_ns, bool overrun_limit_reached) noexcept;
  // After the loop: one period of the shutdown sequence — quick stop (disable = false), then
  // disable (true) — with the targets held at the measured positions.
  void safe_stop_step(std::int64_t now_ns, bool disable) noexcept;

  // Written by the non-RT threads (DDS, operator station, in-process classifier), read by step().
  [[nodiscard]] ipc::RtInbox& inbox() noexcept { return inbox_; }
  // The operator-input subscription's thread: a sample of a writer other than
  // safety.console_writer was dropped (counters().operator_input_rejected; the one counter not
  // written by the stepping thread). Any thread, lock-free.
  void note_operator_input_rejected() noexcept;
  // The recorder's side of the telemetry ring (one reader).
  [[nodiscard]] ipc::SpscRing<TelemetryRecord>& telemetry() noexcept { return telemetry_; }
  [[nodiscard]] const ControllerCounters& counters() const noexcept { return counters_; }
  // Event-to-label latency: from the sample time of a feature event to the cycle that accepted
  // the label answering it (TaskLabel::source_event_timestamp_ns, RT clock both).
  [[nodiscard]] const LiveHistogram& event_to_label() const noexcept { return event_to_label_; }
  [[nodiscard]] const ipc::LabelGate& label_gate() const noexcept { return gate_; }
  [[nodiscard]] const CycleOutputs& last_outputs() const noexcept { return out_; }
  [[nodiscard]] const CycleInputs& last_inputs() const noexcept { return in_; }
  // The passivity observer of the cycle (read by the stepping thread, e.g. a lock-step test).
  [[nodiscard]] const PassivityObserver& passivity() const noexcept { return cycle_.passivity(); }
  // ControlCycle::force_assistance; call from the stepping thread.
  void force_assistance(config::ForcedAssistance forced) noexcept {
    cycle_.force_assistance(forced);
  }

  [[nodiscard]] bool started() const noexcept { return started_.load(std::memory_order_relaxed); }
  // Non-RT, any thread: the nodes the start-up hold still waits for (a drive that does not
  // follow targets, a JR3 without wrenches), as "master joint 2 drive (bus can3, node 3)".
  [[nodiscard]] std::vector<std::string> missing_nodes() const;
  // Non-RT, only while nobody steps (after the loop): why each failed drive's configuration
  // failed (Cia402Drive::describe_failure: SDO abort, wrong profile, wrong 0x1018 identity).
  [[nodiscard]] std::vector<std::string> drive_failures() const;
  [[nodiscard]] std::size_t drive_count() const noexcept { return drives_.size(); }
  [[nodiscard]] int drives_enabled() const noexcept;
  [[nodiscard]] std::size_t bus_count() const noexcept { return buses_.size(); }
  [[nodiscard]] drivers::CanPort& port(std::size_t bus) const;

 private:
  struct Bus;
  struct Drive {
    std::unique_ptr<drivers::Cia402Drive> node;
    std::size_t device = 0;
    std::size_t joint = 0;
    drivers::Cia402Request last_request = drivers::Cia402Request::disable;
    std::atomic<bool> reached_operation{false};
    std::atomic<bool> ready{false};  // live with a valid joint state (the hold's condition)
    std::string name;                // for missing_nodes()
  };
  struct Jr3 {
    std::unique_ptr<drivers::Jr3Sensor> node;
    std::size_t device = 0;
    std::uint64_t last_pairs = 0;
    std::shared_ptr<std::atomic<bool>> ready = std::make_shared<std::atomic<bool>>(false);
    std::string name;
  };

  void command(Drive& d, drivers::Cia402Request r) noexcept;
  void fill_inputs(std::int64_t now, bool overrun_limit) noexcept;
  void read_label(std::int64_t now) noexcept;
  void read_thresholds() noexcept;
  void read_operator(std::int64_t now) noexcept;
  void publish(std::int64_t now) noexcept;
  void publish_safety() noexcept;  // the supervisor's record and state into counters_

  const config::Configuration& config_;
  std::vector<std::unique_ptr<Bus>> buses_;
  std::vector<std::unique_ptr<Drive>> drives_;
  std::vector<Jr3> jr3_;
  ControlCycle cycle_;
  CycleInputs in_{};
  CycleOutputs out_{};
  std::atomic<bool> started_{false};
  bool bias_captured_ = false;
  ipc::RtInbox inbox_;
  ipc::LabelGate gate_;
  bool last_rejected_ = false;
  std::uint8_t current_label_ = ipc::kNoLabel;
  std::uint64_t thresholds_seen_ = 0;
  std::uint64_t operator_seen_ = 0;
  std::uint64_t recovery_seen_ = 0;  // highest counter value of console_instance_
  std::uint64_t console_instance_ = 0;
  bool operator_baseline_ = false;
  EventSink* events_;
  std::uint64_t event_sequence_ = 0;
  std::uint64_t sample_sequence_ = 0;
  ipc::SpscRing<TelemetryRecord> telemetry_;
  ipc::SpscRingWriter<TelemetryRecord> telemetry_writer_;
  std::int64_t operator_lease_ns_;     // safety.operator_input_lease_s
  std::int64_t last_operator_ns_ = 0;  // when the last fresh OperatorInput was read
  LiveHistogram event_to_label_;
  ControllerCounters counters_;
};

}  // namespace teleassist::rt_core
