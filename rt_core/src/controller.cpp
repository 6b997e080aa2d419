// Controller (controller.hpp; docs/cycle.md "Process wiring").

#include "teleassist/rt_core/controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "teleassist/drivers/can_port_factory.hpp"
#include "teleassist/drivers/heartbeat_producer.hpp"
#include "teleassist/ipc/from_config.hpp"

namespace teleassist::rt_core {

namespace cfg = teleassist::config;
namespace drv = teleassist::drivers;

namespace {

constexpr std::size_t kRouterCapacity = 32;
// Signals and thresholds that both the IPC messages and the cycle carry.
constexpr std::size_t kSharedSignals = std::min(kMaxCycleSignals, ipc::kMaxSignals);
constexpr std::size_t kSharedThresholds =
    std::min(kMaxCycleThresholds, ipc::kMaxThresholdsPerSignal);

std::size_t device_index(cfg::DeviceRole role) noexcept {
  return role == cfg::DeviceRole::master ? kMasterDevice : kSlaveDevice;
}

drv::Cia402Request request_for(DriveCommand c) noexcept {
  switch (c) {
    case DriveCommand::enable:
      return drv::Cia402Request::enable;
    case DriveCommand::fault_reset:
      return drv::Cia402Request::fault_reset;
    case DriveCommand::quick_stop:
      break;
  }
  return drv::Cia402Request::quick_stop;
}

// ipc::AssistanceId names the assistance by the task it serves; static friction compensation is
// the positioning assistance of the 1-DOF scenario [OIR §3], so it is reported as positioning
// (the per-assistance classifier trained under it is the positioning one, docs/training.md).
std::uint8_t assistance_id(cfg::AssistanceLaw law) noexcept {
  if (law == cfg::AssistanceLaw::static_friction) {
    return static_cast<std::uint8_t>(ipc::AssistanceId::positioning);
  }
  const auto v = static_cast<int>(law);
  return v < static_cast<int>(ipc::kAssistanceCount) ? static_cast<std::uint8_t>(v) : 0;
}

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument(what);
}

}  // namespace

struct Controller::Bus {
  std::unique_ptr<drv::CanPort> port;
  std::unique_ptr<drv::CanNodeRouter<kRouterCapacity>> router;
  drv::SyncProducer sync;
  // The controller's heartbeat for the drives' consumers (0x1016), on buses with drives.
  std::unique_ptr<drv::HeartbeatProducer> heartbeat;
};

Controller::Controller(const cfg::Configuration& config, drv::CanClock& clock, EventSink* events,
                       std::size_t telemetry_capacity)
    : config_(config),
      cycle_(config),
      gate_(ipc::label_gate_options(config.ipc.labels)),
      events_(events),
      telemetry_(telemetry_capacity),
      telemetry_writer_(telemetry_.writer()),
      operator_lease_ns_(
          static_cast<std::int64_t>(std::llround(config.safety.operator_input_lease_s * 1e9))) {
  if (events_ != nullptr) gate_.set_epoch(events_->epoch());
  const double period_s = config.scenario.sample_period_s();
  if (config.can.buses.size() > kMaxCycleBuses) {
    bad("can.buses: more buses than the cycle supports (" + std::to_string(kMaxCycleBuses) + ")");
  }
  std::vector<bool> has_drives(config.can.buses.size(), false);
  for (const auto& b : config.can.buses) {
    auto bus = std::make_unique<Bus>();
    bus->port = drv::open_can_port(b, clock);
    bus->router = std::make_unique<drv::CanNodeRouter<kRouterCapacity>>(*bus->port);
    buses_.push_back(std::move(bus));
  }
  auto bus_of = [&](const std::string& name) -> std::size_t {
    for (std::size_t i = 0; i < config.can.buses.size(); ++i) {
      if (config.can.buses[i].name == name) return i;
    }
    bad("no bus " + name);  // the loader checks references
  };
  // Drives first, then the JR3s, then one SYNC per bus with drives: RPDOs before the SYNC.
  for (const auto& d : config.can.drives) {
    auto slot = std::make_unique<Drive>();
    slot->node = std::make_unique<drv::Cia402Drive>(d, period_s);
    slot->device = device_index(d.device);
    slot->joint = static_cast<std::size_t>(d.joint);
    slot->name = std::string(cfg::to_string(d.device)) + " joint " + std::to_string(d.joint) +
                 " drive (bus " + d.bus + ", node " + std::to_string(d.node_id) + ")";
    const std::size_t b = bus_of(d.bus);
    has_drives[b] = true;
    if (!buses_[b]->router->attach(*slot->node)) bad("can.drives: too many nodes on bus " + d.bus);
    drives_.push_back(std::move(slot));
  }
  for (const auto& j : config.can.jr3) {
    Jr3 slot;
    slot.node = std::make_unique<drv::Jr3Sensor>(j);
    slot.device = device_index(j.device);
    slot.name = std::string(cfg::to_string(j.device)) + " JR3 (bus " + j.bus + ", node " +
                std::to_string(j.node_id) + ")";
    if (!buses_[bus_of(j.bus)]->router->attach(*slot.node)) {
      bad("can.jr3: too many nodes on bus " + j.bus);
    }
    jr3_.push_back(std::move(slot));
  }
  const std::int64_t heartbeat_ns = std::int64_t{config.can.heartbeat_producer_ms} * 1'000'000;
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    if (!has_drives[b]) continue;
    (void)buses_[b]->router->attach(buses_[b]->sync);
    buses_[b]->heartbeat =
        std::make_unique<drv::HeartbeatProducer>(config.can.controller_node_id, heartbeat_ns);
    if (!buses_[b]->router->attach(*buses_[b]->heartbeat)) {
      bad("can.drives: too many nodes on bus " + config.can.buses[b].name);
    }
  }
}

Controller::~Controller() = default;

drv::CanPort& Controller::port(std::size_t bus) const {
  return *buses_[bus]->port;
}

void Controller::step(std::int64_t now, bool overrun_limit_reached) noexcept {
  for (auto& b : buses_) b->router->receive_all(now);
  fill_inputs(now, overrun_limit_reached);

  // Start-up: hold until every drive follows targets and every JR3 delivers wrenches; until
  // then operational drives are enabled at their measured position (a hold, not a motion). The
  // supervisor watches the hold too (ControlCycle::hold): a stop cause latches as in a running
  // cycle (the cycle then starts stopped and needs a recovery), and while a cause is present the
  // drives get quick stop instead of enable.
  if (!started()) {
    const SafetyOutputs& safety = cycle_.hold(in_);
    const bool hold_stopped = safety.state != SafetyState::running;
    const bool cause_present = safety.causes_present != 0;
    counters_.safe_stop_latched.store(hold_stopped, std::memory_order_relaxed);
    if (hold_stopped) {
      counters_.first_cause.store(
          static_cast<std::uint32_t>(cycle_.supervisor().stop_record().first_cause),
          std::memory_order_relaxed);
    }
    bool ready = true;
    for (auto& d : drives_) {
      const auto& s = d->node->status();
      if (cause_present) {
        command(*d, drv::Cia402Request::quick_stop);
      } else if (s.phase == drv::DrivePhase::operational && !s.fault) {
        command(*d, drv::Cia402Request::enable);
      }
      if (s.live) (void)d->node->set_target(d->node->joint_state().position);
      const bool drive_ready = s.live && d->node->joint_state().valid;
      d->ready.store(drive_ready, std::memory_order_relaxed);
      ready = ready && drive_ready;
    }
    for (const auto& j : jr3_) {
      j.ready->store(j.node->wrench_valid(), std::memory_order_relaxed);
      ready = ready && j.node->wrench_valid();
    }
    if (ready && cycle_.reset(in_)) {
      // Once per process: the JR3s were just zeroed with the tool mounted (Jr3Sensor start-up);
      // their reading now is the zero reference of the gravity compensation. A reset after a
      // recovery keeps it (the operator may be holding the handle then).
      if (!bias_captured_) bias_captured_ = cycle_.capture_sensor_bias(in_) >= 0;
      started_.store(true, std::memory_order_relaxed);
    }
  }
  if (started()) {
    cycle_.step(in_, out_);
    const drv::Cia402Request req = request_for(out_.drive_command);
    for (auto& d : drives_) {
      command(*d, req);
      const auto& dev = out_.devices[d->device];
      if (d->joint < static_cast<std::size_t>(dev.joints)) {
        (void)d->node->set_target(dev.joint_targets[d->joint]);
      }
    }
    publish(now);
    const bool stopped = out_.safety_state != SafetyState::running;
    counters_.safe_stop_latched.store(stopped, std::memory_order_relaxed);
    if (stopped) {
      counters_.stopped_cycles.fetch_add(1, std::memory_order_relaxed);
      counters_.first_cause.store(static_cast<std::uint32_t>(out_.first_cause),
                                  std::memory_order_relaxed);
    }
  }
  for (auto& d : drives_) {
    if (d->node->status().state == drv::cia402::State::operation_enabled) {
      d->reached_operation.store(true, std::memory_order_relaxed);
    }
  }
  publish_safety();
  for (auto& b : buses_) b->router->transmit_all(now);
  if (events_ != nullptr) events_->heartbeat(now);
  counters_.cycles.fetch_add(1, std::memory_order_relaxed);
}

void Controller::note_operator_input_rejected() noexcept {
  counters_.operator_input_rejected.fetch_add(1, std::memory_order_relaxed);
}

void Controller::publish_safety() noexcept {
  const SafetySupervisor& supervisor = cycle_.supervisor();
  const SafeStopRecord& record = supervisor.stop_record();
  const RecoveryStatus& recovery = supervisor.outputs().recovery;
  constexpr auto relaxed = std::memory_order_relaxed;
  counters_.stop_causes_at_latch.store(record.causes_at_latch, relaxed);
  counters_.stop_causes_seen.store(record.causes_seen, relaxed);
  counters_.stop_cycle.store(record.cycle, relaxed);
  counters_.stop_cause_index.store(record.first_cause_index, relaxed);
  counters_.safety_state.store(static_cast<std::uint8_t>(supervisor.state()), relaxed);
  counters_.recovery_result.store(static_cast<std::uint8_t>(recovery.result), relaxed);
  counters_.recovery_blocking_causes.store(recovery.blocking_causes, relaxed);
  counters_.recovery_cycle.store(recovery.cycle, relaxed);
  // DC is evaluated for the active assistance only (AGR eq. 2); with none there is no DC.
  const bool assisting = started() && out_.assistance != cfg::AssistanceLaw::none;
  counters_.agreement_dc.store(
      assisting ? (out_.disagreement ? 1.0 : 0.0) : std::numeric_limits<double>::quiet_NaN(),
      relaxed);
  counters_.agreement_mode.store(static_cast<std::uint8_t>(cycle_.correction().mode()), relaxed);
}

void Controller::safe_stop_step(std::int64_t now, bool disable) noexcept {
  for (auto& b : buses_) b->router->receive_all(now);
  const auto req = disable ? drv::Cia402Request::disable : drv::Cia402Request::quick_stop;
  for (auto& d : drives_) {
    command(*d, req);
    if (d->node->status().live) (void)d->node->set_target(d->node->joint_state().position);
  }
  for (auto& b : buses_) b->router->transmit_all(now);
}

std::vector<std::string> Controller::missing_nodes() const {
  std::vector<std::string> missing;
  if (started()) return missing;
  for (const auto& d : drives_) {
    if (!d->ready.load(std::memory_order_relaxed)) missing.push_back(d->name);
  }
  for (const auto& j : jr3_) {
    if (!j.ready->load(std::memory_order_relaxed)) missing.push_back(j.name);
  }
  return missing;
}

std::vector<std::string> Controller::drive_failures() const {
  std::vector<std::string> failures;
  for (const auto& d : drives_) {
    if (auto why = d->node->describe_failure(); !why.empty()) failures.push_back(std::move(why));
  }
  return failures;
}

int Controller::drives_enabled() const noexcept {
  int n = 0;
  for (const auto& d : drives_) n += d->reached_operation.load(std::memory_order_relaxed) ? 1 : 0;
  return n;
}

void Controller::command(Drive& d, drv::Cia402Request r) noexcept {
  // Only on change: a repeated fault_reset would restart its rising edge every cycle.
  if (d.last_request == r) return;
  d.last_request = r;
  d.node->command(r);
}

void Controller::fill_inputs(std::int64_t now, bool overrun_limit) noexcept {
  in_.time_ns = now;
  in_.overrun_limit_reached = overrun_limit;
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    const drv::CanBusState state = buses_[b]->port->state();
    in_.bus_off[b] = state == drv::CanBusState::bus_off;
    if (b < ipc::kStatusBuses) {
      const drv::CanPortCounters c = buses_[b]->port->counters();
      counters_.bus_errors[b].store(bus_error_word(state, c.tx_error_count, c.rx_error_count),
                                    std::memory_order_relaxed);
    }
  }
  for (const auto& d : drives_) {
    const auto js = d->node->joint_state();
    const auto& s = d->node->status();
    auto& di = in_.devices[d->device].drives[d->joint];
    di.position = js.position;
    di.velocity = js.velocity;
    di.fresh = js.valid && js.cycles_since_update == 0;
    di.fault = s.fault || s.configuration_failed || s.phase == drv::DrivePhase::failed;
    di.emcy_active = s.emcy;
    di.heartbeat_lost = s.heartbeat_lost || s.not_operational || s.rebooted;
  }
  for (auto& j : jr3_) {
    const auto& s = j.node->status();
    auto& dev = in_.devices[j.device];
    for (std::size_t k = 0; k < 3; ++k) {
      dev.wrench[k] = s.wrench.force_n[k];
      dev.wrench[k + 3] = s.wrench.moment_nm[k];
    }
    dev.wrench_fresh = s.wrench_valid && s.counters.pairs != j.last_pairs;
    j.last_pairs = s.counters.pairs;
    dev.wrench_cycles_since_fresh = s.wrench_valid ? s.cycles_since_pair : s.cycles_since_pair + 1;
  }
  read_label(now);
  // A ThresholdUpdate is consumed only once the cycle runs: one that arrives during the start-up
  // hold (teleassist-classifier publishes its thresholds when it attaches, the lock-step runner
  // at tick 0) would otherwise be read and dropped, and the extraction would stay inactive.
  if (started()) {
    read_thresholds();
  } else {
    in_.thresholds.pending = false;
  }
  read_operator(now);
}

void Controller::read_label(std::int64_t now) noexcept {
  ipc::TaskLabel label;
  if (inbox_.label.read(label) == ipc::MailboxRead::fresh) {
    if (gate_.offer(label, now) == ipc::LabelVerdict::accepted) {
      counters_.labels_accepted.fetch_add(1, std::memory_order_relaxed);
      last_rejected_ = false;
      // Event to label only: a republished label answers a sample, not a symbol.
      if (const auto age_ns = ipc::event_to_label_ns(label, now)) {
        event_to_label_.add(static_cast<std::uint64_t>(*age_ns));
      }
    } else {
      counters_.labels_rejected.fetch_add(1, std::memory_order_relaxed);
      last_rejected_ = true;
    }
  }
  const ipc::TaskLabel* valid = gate_.valid_label(now);
  if (valid != nullptr) {
    in_.label.first = static_cast<classifier::Task>(valid->ranking[0]);
    in_.label.second = static_cast<classifier::Task>(valid->ranking[1]);
    in_.label.status = LabelStatus::fresh;
    current_label_ = valid->ranking[0];
  } else {
    in_.label.status = last_rejected_ ? LabelStatus::invalid : LabelStatus::stale;
    current_label_ = ipc::kNoLabel;
  }
  counters_.label_valid.store(valid != nullptr, std::memory_order_relaxed);
  counters_.active_task.store(current_label_, std::memory_order_relaxed);
}

void Controller::read_thresholds() noexcept {
  ipc::ThresholdUpdate u;
  in_.thresholds.pending = false;
  if (inbox_.thresholds.read(u, thresholds_seen_) != ipc::MailboxRead::fresh) return;
  in_.thresholds.pending = true;
  in_.thresholds.signals = u.signal_count;
  in_.thresholds.thresholds = u.thresholds_per_signal;
  in_.thresholds.has_hysteresis = u.has_hysteresis != 0;
  for (std::size_t s = 0; s < kSharedSignals; ++s) {
    in_.thresholds.hysteresis[s] = u.hysteresis[s];
  }
  for (std::size_t s = 0; s < kSharedSignals; ++s) {
    for (std::size_t g = 0; g < kSharedThresholds; ++g) {
      in_.thresholds.values[s][g] = u.thresholds[s][g];
    }
  }
  AgreementThresholdsInput& a = in_.thresholds.agreement;
  a.has_transportation = (u.agreement_present & ipc::kAgreementTransportation) != 0;
  a.transportation_force_n = u.agreement_transportation_force_n;
  a.has_positioning = (u.agreement_present & ipc::kAgreementPositioning) != 0;
  a.positioning_force_n = u.agreement_positioning_force_n;
  a.has_carrying = (u.agreement_present & ipc::kAgreementCarrying) != 0;
  a.carrying_acceleration_m_per_s2 = u.agreement_carrying_acceleration_m_per_s2;
}

void Controller::read_operator(std::int64_t now) noexcept {
  ipc::OperatorInput op;
  const auto r = inbox_.operator_input.read(op, operator_seen_);
  // The lease (docs/safety.md "Operator input lease"): the deadman of the last sample counts
  // only while a fresh sample arrived within safety.operator_input_lease_s. A console that died
  // (or a network that dropped it) with the deadman held thus releases it.
  if (r == ipc::MailboxRead::fresh) last_operator_ns_ = now;
  const bool received = r == ipc::MailboxRead::fresh || r == ipc::MailboxRead::same;
  const bool lease_valid = received && now - last_operator_ns_ <= operator_lease_ns_;
  counters_.operator_input_lease_valid.store(lease_valid, std::memory_order_relaxed);
  if (received) {
    in_.operator_input.deadman_held = lease_valid && op.deadman_pressed != 0;
    in_.operator_input.estop_active = op.estop_pressed != 0;
    in_.operator_input.grasp = op.gripper_closed != 0;
    in_.operator_input.ground_truth_task = op.ground_truth_task;
    // Recovery authentication (docs/safety.md "Hostile or broken local peers"). The first value
    // of a console instance is the counter's baseline (a restarted RT process must not replay
    // an old request; a restarted console starts again at 0; a second publisher alternating
    // with the first must request nothing); only an increase above the highest value that
    // instance sent is a recovery request. A lower value never lowers the baseline.
    if (!operator_baseline_ || op.console_instance != console_instance_) {
      if (operator_baseline_) counters_.console_changes.fetch_add(1, std::memory_order_relaxed);
      operator_baseline_ = true;
      console_instance_ = op.console_instance;
      recovery_seen_ = op.recovery_requests;
      counters_.console_instance.store(console_instance_, std::memory_order_relaxed);
    } else if (op.recovery_requests > recovery_seen_) {
      recovery_seen_ = op.recovery_requests;
      counters_.recovery_requests.fetch_add(1, std::memory_order_relaxed);
      cycle_.request_recovery();
    }
  } else if (r == ipc::MailboxRead::empty) {
    // No operator station yet: the deadman counts as held only where the config allows it.
    in_.operator_input.deadman_held = !config_.safety.require_deadman;
    in_.operator_input.estop_active = false;
    in_.operator_input.grasp = false;
    in_.operator_input.ground_truth_task = ipc::kNoLabel;
  }
}

void Controller::publish(std::int64_t now) noexcept {
  if (out_.safety_causes != 0) counters_.faults.fetch_add(1, std::memory_order_relaxed);
  const std::uint8_t assist = assistance_id(out_.assistance);
  counters_.active_assistance.store(assist, std::memory_order_relaxed);
  if (events_ != nullptr) {
    for (std::uint32_t e = 0; e < out_.event_count; ++e) {
      ipc::FeatureEventRecord r;
      r.sequence = event_sequence_++;
      r.timestamp_ns = out_.events[e].timestamp_ns;
      r.symbol = out_.events[e].symbol;
      r.active_assistance = assist;
      r.signal_count = static_cast<std::uint8_t>(out_.signal_count);
      for (std::size_t s = 0; s < kSharedSignals; ++s) {
        r.signal_values[s] = out_.signal_sample[s];
      }
      if (events_->push_event(r)) {
        gate_.note_event_sent(r.sequence, r.timestamp_ns);  // a label may answer only these
        counters_.events_sent.fetch_add(1, std::memory_order_relaxed);
      } else {
        counters_.events_dropped.fetch_add(1, std::memory_order_relaxed);
      }
    }
    if (out_.signal_count > 0) {
      ipc::SignalSampleRecord r;
      r.sequence = sample_sequence_++;
      r.timestamp_ns = now;
      for (std::size_t s = 0; s < kSharedSignals; ++s) {
        r.signal_values[s] = out_.signal_sample[s];
      }
      r.signal_count = static_cast<std::uint8_t>(out_.signal_count);
      r.active_assistance = assist;
      r.current_label = current_label_;
      if (events_->push_sample(r)) {
        gate_.note_sample_sent(r.sequence, r.timestamp_ns);  // a republished label answers these
      } else {
        counters_.samples_dropped.fetch_add(1, std::memory_order_relaxed);
      }
    }
  }
  out_.telemetry.cycle = out_.cycle;
  out_.telemetry.time_ns = now;
  if (!telemetry_writer_.push(out_.telemetry)) {
    counters_.telemetry_dropped.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace teleassist::rt_core
