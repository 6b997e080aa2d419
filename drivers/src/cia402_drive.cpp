#include "teleassist/drivers/cia402_drive.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <utility>

namespace teleassist::drivers {

namespace cia402 {
std::string_view to_string(State s) noexcept {
  switch (s) {
    case State::not_ready_to_switch_on:
      return "not ready to switch on";
    case State::switch_on_disabled:
      return "switch on disabled";
    case State::ready_to_switch_on:
      return "ready to switch on";
    case State::switched_on:
      return "switched on";
    case State::operation_enabled:
      return "operation enabled";
    case State::quick_stop_active:
      return "quick stop active";
    case State::fault_reaction_active:
      return "fault reaction active";
    case State::fault:
      return "fault";
    case State::unknown:
      break;
  }
  return "unknown";
}
std::string_view to_string(Command c) noexcept {
  switch (c) {
    case Command::none:
      return "none";
    case Command::shutdown:
      return "shutdown";
    case Command::switch_on:
      return "switch on";
    case Command::enable_operation:
      return "enable operation";
    case Command::disable_voltage:
      return "disable voltage";
    case Command::quick_stop:
      return "quick stop";
  }
  return "unknown";
}
}  // namespace cia402

std::string_view to_string(Cia402Request r) noexcept {
  switch (r) {
    case Cia402Request::disable:
      return "disable";
    case Cia402Request::enable:
      return "enable";
    case Cia402Request::quick_stop:
      return "quick_stop";
    case Cia402Request::hold:
      return "hold";
    case Cia402Request::fault_reset:
      return "fault_reset";
  }
  return "unknown";
}

std::string_view to_string(DrivePhase p) noexcept {
  switch (p) {
    case DrivePhase::reset:
      return "reset";
    case DrivePhase::configuring:
      return "configuring";
    case DrivePhase::operational:
      return "operational";
    case DrivePhase::failed:
      return "failed";
  }
  return "unknown";
}

namespace {
using canopen::cob_rpdo;
using canopen::cob_tpdo;
using canopen::kPdoCobIdInvalid;
using canopen::PdoMapEntry;
using canopen::PdoMapping;

std::int64_t to_ns(double s) noexcept {
  return static_cast<std::int64_t>(std::llround(s * 1e9));
}

PdoMapping mapping_of(std::initializer_list<PdoMapEntry> entries) noexcept {
  PdoMapping m;
  for (const auto& e : entries) m.entries[static_cast<std::size_t>(m.count++)] = e;
  return m;
}
}  // namespace

PdoMapping Cia402Drive::rpdo1_mapping() noexcept {
  return mapping_of({{cia402::kControlword, 0, 16}, {cia402::kTargetPosition, 0, 32}});
}
PdoMapping Cia402Drive::tpdo1_mapping() noexcept {
  return mapping_of({{cia402::kStatusword, 0, 16}, {cia402::kPositionActual, 0, 32}});
}
PdoMapping Cia402Drive::tpdo2_mapping() noexcept {
  return mapping_of({{cia402::kVelocityActual, 0, 32}});
}

Cia402Drive::Cia402Drive(const config::DriveParameters& parameters, double cycle_period_s)
    : params_(parameters),
      node_(parameters.node_id),
      cycle_period_s_(cycle_period_s),
      heartbeat_timeout_ns_(to_ns(parameters.heartbeat_timeout_s)),
      // A drive answers NMT reset communication within milliseconds; allow the longer of the
      // SDO and heartbeat timeouts before calling it absent.
      boot_timeout_ns_(to_ns(std::max(parameters.sdo_timeout_s, parameters.heartbeat_timeout_s))),
      nmt_start_timeout_ns_(to_ns(parameters.nmt_start_timeout_s)),
      sdo_(parameters.node_id, to_ns(parameters.sdo_timeout_s)) {
  if (node_ < canopen::kMinNodeId || node_ > canopen::kMaxNodeId) {
    throw std::invalid_argument(fmt::format("Cia402Drive: node id {} outside 1–127", node_));
  }
  if (!(parameters.counts_per_unit > 0.0) || !std::isfinite(parameters.counts_per_unit)) {
    throw std::invalid_argument("Cia402Drive: counts_per_unit must be finite and > 0");
  }
  if (!(cycle_period_s > 0.0) || cycle_period_s > 0.255) {
    throw std::invalid_argument("Cia402Drive: cycle period must be in (0, 0.255] s");
  }
  using Kind = ConfigStep::Kind;
  steps_[step_count_++] = {Kind::check_profile, 0x1000, 0, 4, 0};
  // The identity object (CiA 301 §7.5.2.20): the drive on this bus and node is the one the
  // configuration names (a swapped cable or a re-enumerated adapter drives the other arm).
  const std::pair<std::uint8_t, std::int64_t> identity[] = {
      {1, parameters.vendor_id}, {2, parameters.product_code}, {4, parameters.serial_number}};
  for (const auto& [sub, expected] : identity) {
    if (expected >= 0) {
      steps_[step_count_++] = {Kind::check_identity, 0x1018, sub, 4,
                               static_cast<std::uint32_t>(expected)};
    }
  }
  steps_[step_count_++] = {Kind::read_name, 0x1008, 0, 0, 0};
  // PDO mapping, CiA 301 §7.5.2.36: make the PDO invalid (COB-ID bit 31), clear sub-index 0,
  // write the entries, set sub-index 0 to their number, make the PDO valid again.
  const auto map_pdo = [&](std::uint16_t comm, std::uint16_t map, std::uint32_t cob,
                           const PdoMapping& m) {
    add_write(comm, 1, kPdoCobIdInvalid | cob, 4);
    add_write(map, 0, 0, 1);
    for (int i = 0; i < m.count; ++i) {
      add_write(map, static_cast<std::uint8_t>(i + 1),
                m.entries[static_cast<std::size_t>(i)].encoded(), 4);
    }
    add_write(map, 0, static_cast<std::uint32_t>(m.count), 1);
    add_write(comm, 2, 1, 1);  // transmission type 1: synchronous, every SYNC
    add_write(comm, 1, cob, 4);
  };
  map_pdo(0x1400, 0x1600, cob_rpdo(1, node_), rpdo1_mapping());
  map_pdo(0x1800, 0x1A00, cob_tpdo(1, node_), tpdo1_mapping());
  map_pdo(0x1801, 0x1A01, cob_tpdo(2, node_), tpdo2_mapping());
  // Unused PDOs off, so the drive sends nothing this driver does not read.
  for (int k = 2; k <= canopen::kPdoCount; ++k) {
    add_write(static_cast<std::uint16_t>(0x1400 + k - 1), 1, kPdoCobIdInvalid | cob_rpdo(k, node_),
              4);
  }
  for (int k = 3; k <= canopen::kPdoCount; ++k) {
    add_write(static_cast<std::uint16_t>(0x1800 + k - 1), 1, kPdoCobIdInvalid | cob_tpdo(k, node_),
              4);
  }
  const long heartbeat_ms = std::lround(parameters.heartbeat_period_s * 1000.0);
  if (heartbeat_ms < 1 || heartbeat_ms > 65535) {
    throw std::invalid_argument("Cia402Drive: heartbeat_period_s must be in [0.001, 65.535] s");
  }
  add_write(0x1017, 0, static_cast<std::uint32_t>(heartbeat_ms), 2);
  InterpolationPeriod ip;
  if (!interpolation_period(cycle_period_s, ip)) {
    throw std::invalid_argument(fmt::format(
        "Cia402Drive: cycle period {} µs has no exact 0x60C2 form (UNSIGNED8 mantissa · 10^n s, "
        "n in [-9, 0]); use a period such as 500 µs, 1 ms or 2 ms",
        cycle_period_s * 1e6));
  }
  add_write(cia402::kInterpolationTimePeriod, 1, ip.mantissa, 1);
  add_write(cia402::kInterpolationTimePeriod, 2,
            static_cast<std::uint8_t>(static_cast<std::uint32_t>(ip.exponent) & 0xFFU), 1);
  add_write(cia402::kModesOfOperation, 0,
            static_cast<std::uint8_t>(cia402::kModeCyclicSynchronousPosition), 1);
  steps_[step_count_++] = {Kind::check_mode, cia402::kModesOfOperationDisplay, 0, 1, 0};
}

bool Cia402Drive::interpolation_period(double period_s, InterpolationPeriod& out) noexcept {
  if (!(period_s > 0.0) || !std::isfinite(period_s)) return false;
  // Whole nanoseconds; then the exponent closest to 0 whose mantissa is exact and fits 0–255.
  const long long period_ns = std::llround(period_s * 1e9);
  if (period_ns <= 0) return false;
  long long unit_ns = 1'000'000'000;  // 10^0 s
  for (int exponent = 0; exponent >= -9; --exponent, unit_ns /= 10) {
    if (period_ns % unit_ns == 0 && period_ns / unit_ns <= 255) {
      out.mantissa = static_cast<std::uint8_t>(period_ns / unit_ns);
      out.exponent = static_cast<std::int8_t>(exponent);
      return true;
    }
  }
  return false;
}

void Cia402Drive::add_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                            std::uint8_t size) {
  if (step_count_ == kMaxSteps) throw std::logic_error("Cia402Drive: too many configuration steps");
  steps_[step_count_++] = {ConfigStep::Kind::write, index, sub, size, value};
}

bool Cia402Drive::accepts(const CanFrame& frame) const noexcept {
  if (frame.extended() || frame.error()) return false;
  const canopen::CobId cob = canopen::classify_cob_id(frame.identifier());
  if (cob.node != node_) return false;
  switch (cob.function) {
    case canopen::FunctionCode::emcy:
    case canopen::FunctionCode::tpdo:
    case canopen::FunctionCode::sdo_response:
    case canopen::FunctionCode::heartbeat:
      return true;
    default:
      return false;
  }
}

void Cia402Drive::on_frame(const CanFrame& frame, std::int64_t now_ns) noexcept {
  const canopen::CobId cob = canopen::classify_cob_id(frame.identifier());
  switch (cob.function) {
    case canopen::FunctionCode::heartbeat:
      on_heartbeat(frame, now_ns);
      return;
    case canopen::FunctionCode::emcy:
      on_emcy(frame);
      return;
    case canopen::FunctionCode::sdo_response: {
      const auto before = sdo_.counters();
      sdo_.on_response(frame, now_ns);
      const auto& after = sdo_.counters();
      status_.counters.malformed += after.malformed - before.malformed;
      status_.counters.unexpected += after.unexpected - before.unexpected;
      return;
    }
    case canopen::FunctionCode::tpdo:
      if (status_.phase != DrivePhase::operational) {
        ++status_.counters.unexpected;
        return;
      }
      if (cob.pdo == 1) {
        on_tpdo1(frame);
      } else if (cob.pdo == 2) {
        on_tpdo2(frame);
      } else {
        ++status_.counters.unexpected;  // TPDO3/4 are disabled by the configuration
      }
      return;
    default:
      ++status_.counters.unexpected;
      return;
  }
}

void Cia402Drive::on_tpdo1(const CanFrame& frame) noexcept {
  if (canopen::check_classic(frame, 6, 6) != canopen::Malformed::none) {
    ++status_.counters.malformed;
    return;
  }
  const auto p = frame.payload();
  status_.statusword = static_cast<std::uint16_t>(canopen::read_le(p.first(2)));
  actual_counts_ = static_cast<std::int32_t>(canopen::read_le(p.subspan(2, 4)));
  status_.state = cia402::decode_statusword(status_.statusword);
  // CSP (CiA 402 §6.4.2): bit 13 = following error, a reason to stop.
  if (status_.state == cia402::State::operation_enabled &&
      (status_.statusword & cia402::sw::kFollowingError) != 0 && !status_.following_error) {
    status_.following_error = true;
    disturbance();
  }
  status_.cycles_since_tpdo = 0;
  status_.stale = false;
  ++tpdo_seq_;
  ++status_.counters.tpdo1;
  valid_ = true;
  const bool fault = status_.state == cia402::State::fault ||
                     status_.state == cia402::State::fault_reaction_active;
  if (fault && !status_.fault) disturbance();
  // A following error stops like a drive fault (the controller stops on `fault`).
  status_.fault = fault || status_.following_error;
  // Not enabled, or (CSP bit 12 = 0) enabled but ignoring the target: no live targets; the
  // first one after bit 12 is set is the actual position.
  if (status_.state != cia402::State::operation_enabled || !follows_target()) {
    status_.live = false;
    resync_ = true;
  }
}

bool Cia402Drive::follows_target() const noexcept {
  return (status_.statusword & cia402::sw::kFollowsCommand) != 0;
}

void Cia402Drive::on_tpdo2(const CanFrame& frame) noexcept {
  if (canopen::check_classic(frame, 4, 4) != canopen::Malformed::none) {
    ++status_.counters.malformed;
    return;
  }
  velocity_counts_ = static_cast<std::int32_t>(canopen::read_le(frame.payload().first(4)));
  ++status_.counters.tpdo2;
}

void Cia402Drive::on_heartbeat(const CanFrame& frame, std::int64_t now_ns) noexcept {
  const canopen::HeartbeatMessage hb = canopen::decode_heartbeat(frame);
  if (hb.error != canopen::Malformed::none) {
    ++status_.counters.malformed;
    return;
  }
  ++status_.counters.heartbeats;
  status_.nmt_state = hb.state;
  if (hb.state == canopen::NmtState::operational) seen_operational_ = true;
  last_heartbeat_ns_ = now_ns;
  if (hb.state == canopen::NmtState::boot_up) {
    if (status_.phase == DrivePhase::reset) {
      if (reset_sent_) boot_seen_ = true;  // earlier ones are from before our reset
      return;
    }
    // The drive restarted on its own: its PDO mapping and mode are gone. Reconfigure, but do
    // not re-enable by itself (an explicit enable after the fault reset).
    ++status_.counters.reboots;
    status_.rebooted = true;
    status_.request = Cia402Request::disable;
    disturbance();
    const bool was_failed = status_.phase == DrivePhase::failed;
    if (!was_failed) {
      restart();
      status_.rebooted = true;
    }
    return;
  }
  // CiA 301 sets no limit on the transition after NMT start: a drive still pre-operational is
  // latched only after nmt_start_timeout_s; stopped, or not operational once it was, at once
  // (another master stopped it, or it dropped out on its own).
  const bool still_starting = !seen_operational_ &&
                              hb.state == canopen::NmtState::pre_operational &&
                              now_ns - start_sent_ns_ <= nmt_start_timeout_ns_;
  if (status_.phase == DrivePhase::operational && !start_pending_ &&
      hb.state != canopen::NmtState::operational && !status_.not_operational && !still_starting) {
    status_.not_operational = true;
    disturbance();
  }
}

void Cia402Drive::on_emcy(const CanFrame& frame) noexcept {
  const canopen::EmcyMessage e = canopen::decode_emcy(frame);
  if (e.error != canopen::Malformed::none) {
    ++status_.counters.malformed;
    return;
  }
  ++status_.counters.emcy;
  status_.last_emcy = e;
  // 0x0000 announces that the drive's errors are gone; it does not clear the latch.
  if (e.error_code != 0) status_.emcy = true;
}

void Cia402Drive::disturbance() noexcept {
  resync_ = true;
  resync_mark_ = tpdo_seq_;
  status_.live = false;
}

void Cia402Drive::fail(std::string_view why, std::uint16_t index, std::uint8_t sub) noexcept {
  status_.phase = DrivePhase::failed;
  status_.configuration_failed = true;
  status_.failure = why;
  status_.failed_index = index;
  status_.failed_sub_index = sub;
  status_.live = false;
}

void Cia402Drive::restart() noexcept {
  const auto counters = status_.counters;
  const auto name = status_.device_name;
  status_ = Cia402DriveStatus{};
  status_.counters = counters;
  status_.device_name = name;
  sdo_.reset();
  step_ = 0;
  step_started_ = false;
  reset_sent_ = false;
  boot_seen_ = false;
  start_pending_ = true;
  valid_ = false;
  disturbance();
}

bool Cia402Drive::set_target(double position) noexcept {
  // The bus may have gone off since the last cycle: such a target could only be sent late.
  if (port_ != nullptr && port_->state() == CanBusState::bus_off) disturbance();
  // Stale (no TPDO in this cycle's receive for stale_cycles cycles): the actual position the
  // target was computed from is old.
  if (!status_.live || status_.stale || !std::isfinite(position)) {
    ++status_.counters.setpoints_dropped;
    return false;
  }
  target_counts_ = to_counts(position);
  return true;
}

void Cia402Drive::command(Cia402Request request) noexcept {
  if (request == status_.request) return;
  if (request == Cia402Request::hold) hold_counts_ = actual_counts_;
  if (request == Cia402Request::fault_reset) fault_reset_cycle_ = 0;
  if (request != Cia402Request::enable) disturbance();
  status_.request = request;
}

std::int32_t Cia402Drive::to_counts(double position) const noexcept {
  const double c = std::round(position * params_.counts_per_unit);
  constexpr double kMax = std::numeric_limits<std::int32_t>::max();
  constexpr double kMin = std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(std::clamp(c, kMin, kMax));
}

Cia402JointState Cia402Drive::joint_state() const noexcept {
  Cia402JointState j;
  j.position = static_cast<double>(actual_counts_) / params_.counts_per_unit;
  j.velocity = static_cast<double>(velocity_counts_) / params_.counts_per_unit;
  j.cycles_since_update = status_.cycles_since_tpdo;
  j.valid = valid_;
  j.stale = status_.stale;
  return j;
}

void Cia402Drive::on_cycle(std::int64_t now_ns, CanPort& tx) noexcept {
  port_ = &tx;
  status_.bus_off = tx.state() == CanBusState::bus_off;
  if (status_.bus_off) {
    ++status_.counters.bus_off_cycles;
    disturbance();  // nothing we queue now may reach the drive later
  }
  switch (status_.phase) {
    case DrivePhase::reset:
      cycle_reset(now_ns, tx);
      break;
    case DrivePhase::configuring:
      cycle_configuring(now_ns, tx);
      break;
    case DrivePhase::operational:
      cycle_operational(now_ns, tx);
      break;
    case DrivePhase::failed:
      break;
  }
}

void Cia402Drive::cycle_reset(std::int64_t now_ns, CanPort& tx) noexcept {
  if (!reset_sent_) {
    if (status_.bus_off) return;
    if (tx.send(canopen::encode_nmt(canopen::NmtCommand::reset_communication, node_)) !=
        CanIo::ok) {
      ++status_.counters.tx_busy;
      return;
    }
    reset_sent_ = true;
    boot_seen_ = false;
    reset_deadline_ns_ = now_ns + boot_timeout_ns_;
    return;
  }
  if (boot_seen_) {
    // Boot-up means pre-operational already; the explicit command also covers drives that
    // skip the boot-up message after a communication reset.
    if (tx.send(canopen::encode_nmt(canopen::NmtCommand::enter_pre_operational, node_)) !=
        CanIo::ok) {
      ++status_.counters.tx_busy;
      return;
    }
    status_.phase = DrivePhase::configuring;
    step_ = 0;
    step_started_ = false;
    cycle_configuring(now_ns, tx);
    return;
  }
  if (now_ns > reset_deadline_ns_) fail("no boot-up after NMT reset communication", 0, 0);
}

void Cia402Drive::start_step() noexcept {
  const ConfigStep& s = steps_[step_];
  bool ok = false;
  if (s.kind == ConfigStep::Kind::write) {
    std::array<std::uint8_t, 4> bytes{};
    canopen::write_le(s.value, bytes);
    ok = sdo_.start_download(s.index, s.sub, std::span(bytes).first(s.size));
  } else {
    // 0x1008 is informative: a name longer than the buffer is kept truncated, not aborted.
    ok = sdo_.start_upload(s.index, s.sub, s.kind == ConfigStep::Kind::read_name);
  }
  step_started_ = ok;
}

bool Cia402Drive::finish_step() noexcept {
  const ConfigStep& s = steps_[step_];
  const canopen::SdoTransferState st = sdo_.state();
  if (st == canopen::SdoTransferState::aborted || st == canopen::SdoTransferState::timed_out) {
    status_.last_sdo_abort = sdo_.abort_code();
    if (s.kind == ConfigStep::Kind::read_name && sdo_.aborted_by_server()) {
      return true;  // 0x1008 is optional (CiA 301)
    }
    fail(st == canopen::SdoTransferState::timed_out ? "SDO timeout"
         : sdo_.aborted_by_server()                 ? "SDO abort from the drive"
                                                    : "SDO aborted by the driver",
         s.index, s.sub);
    return false;
  }
  const auto data = sdo_.data();
  switch (s.kind) {
    case ConfigStep::Kind::write:
      break;
    case ConfigStep::Kind::check_profile:
      // UNSIGNED32: 4 bytes, indicated or not.
      if (data.size() != 4 || (canopen::read_le(data) & 0xFFFFU) != cia402::kDeviceProfile402) {
        fail("device type 0x1000 is not a CiA 402 drive", s.index, s.sub);
        return false;
      }
      break;
    case ConfigStep::Kind::check_identity:
      if (data.size() != 4 || canopen::read_le(data) != s.value) {
        status_.identity_expected = s.value;
        status_.identity_read = data.size() == 4 ? canopen::read_le(data) : 0;
        fail(
            "identity 0x1018 differs from the configuration (another drive on this bus and "
            "node: check the cabling and the interface names)",
            s.index, s.sub);
        return false;
      }
      break;
    case ConfigStep::Kind::read_name: {
      const std::size_t n = std::min(data.size(), status_.device_name.size() - 1);
      std::fill(status_.device_name.begin(), status_.device_name.end(), '\0');
      for (std::size_t i = 0; i < n; ++i) status_.device_name[i] = static_cast<char>(data[i]);
      break;
    }
    case ConfigStep::Kind::check_mode:
      // INTEGER8: one byte, or the first of 4 when the size is not indicated (CiA 301
      // §7.2.4.3.6 allows e = 1, s = 0).
      if ((sdo_.size_indicated() ? data.size() != 1 : data.empty()) ||
          static_cast<std::int8_t>(data[0]) != cia402::kModeCyclicSynchronousPosition) {
        fail("mode of operation display 0x6061 is not 8 (CSP)", s.index, s.sub);
        return false;
      }
      break;
  }
  return true;
}

void Cia402Drive::cycle_configuring(std::int64_t now_ns, CanPort& tx) noexcept {
  if (step_started_) {
    const canopen::SdoTransferState st = sdo_.state();
    if (st != canopen::SdoTransferState::busy) {
      if (!finish_step()) {
        sdo_.on_cycle(now_ns, tx);  // sends the client's own abort, if any
        return;
      }
      sdo_.reset();
      ++step_;
      step_started_ = false;
    }
  }
  if (step_ == step_count_) {
    status_.phase = DrivePhase::operational;
    start_pending_ = true;
    cycle_operational(now_ns, tx);
    return;
  }
  if (!step_started_) start_step();
  sdo_.on_cycle(now_ns, tx);
  if (sdo_.state() == canopen::SdoTransferState::timed_out) {
    finish_step();
  }
}

std::uint16_t Cia402Drive::controlword_for_request() noexcept {
  using cia402::State;
  const State s = status_.state;
  switch (status_.request) {
    case Cia402Request::disable:
      return cia402::cw::kDisableVoltage;
    case Cia402Request::quick_stop:
      return cia402::cw::kQuickStopCmd;
    case Cia402Request::enable:
    case Cia402Request::hold:
      return cia402::controlword_towards_enabled(s);
    case Cia402Request::fault_reset: {
      // Bit 7 low for one cycle, then high: the drive resets on the rising edge only.
      ++fault_reset_cycle_;
      if (fault_reset_cycle_ == 1) return cia402::cw::kDisableVoltage;
      const bool still_fault = s == State::fault || s == State::fault_reaction_active;
      // Give the drive the TPDO round trip (two cycles) plus the staleness budget to leave fault.
      if (!still_fault && fault_reset_cycle_ > 2) {
        status_.emcy = false;
        status_.heartbeat_lost = false;
        status_.not_operational = false;
        status_.following_error = false;
        status_.rebooted = false;
        status_.request = Cia402Request::disable;
        return cia402::cw::kDisableVoltage;
      }
      if (fault_reset_cycle_ > params_.stale_cycles + 3) {
        ++status_.counters.fault_reset_failures;
        status_.request = Cia402Request::disable;
        return cia402::cw::kDisableVoltage;
      }
      return cia402::cw::kFaultReset;
    }
  }
  return cia402::cw::kDisableVoltage;
}

void Cia402Drive::cycle_operational(std::int64_t now_ns, CanPort& tx) noexcept {
  if (start_pending_) {
    if (status_.bus_off) return;
    if (tx.send(canopen::encode_nmt(canopen::NmtCommand::start, node_)) != CanIo::ok) {
      ++status_.counters.tx_busy;
      return;
    }
    start_pending_ = false;
    start_sent_ns_ = now_ns;
    seen_operational_ = false;
    last_heartbeat_ns_ = now_ns;  // the consumer timeout starts with the NMT start
    return;
  }
  if (now_ns - last_heartbeat_ns_ > heartbeat_timeout_ns_ && !status_.heartbeat_lost) {
    status_.heartbeat_lost = true;
    disturbance();
  }
  // Staleness as this cycle's control step saw it (0 after a TPDO read in this cycle's
  // receive): only that may forget the target. Then count this cycle into what the next
  // control step sees unless a TPDO arrives (status_.stale, reset by the TPDO).
  const bool stale_now = status_.cycles_since_tpdo >= params_.stale_cycles;
  if (stale_now && !stale_seen_) disturbance();  // resume only from a fresh actual position
  stale_seen_ = stale_now;
  if (status_.cycles_since_tpdo < std::numeric_limits<int>::max()) ++status_.cycles_since_tpdo;
  status_.stale = status_.cycles_since_tpdo >= params_.stale_cycles;
  if (status_.bus_off) return;

  // No RPDO until the drive has reported its position after the last disturbance: the first
  // target after a recovery is that actual position, never an old setpoint.
  if (tpdo_seq_ == resync_mark_) return;

  const std::uint16_t controlword = controlword_for_request();
  const bool enabled = status_.state == cia402::State::operation_enabled;
  std::int32_t target = actual_counts_;
  if (status_.request == Cia402Request::hold && enabled) {
    target = hold_counts_;
  } else if (status_.request == Cia402Request::enable && enabled && follows_target() && !resync_) {
    target = target_counts_;
  }
  std::array<std::uint8_t, 6> b{};
  canopen::write_le(controlword, std::span(b).first(2));
  canopen::write_le(static_cast<std::uint32_t>(target), std::span(b).subspan(2, 4));
  if (tx.send(make_can_frame(cob_rpdo(1, node_), b)) != CanIo::ok) {
    ++status_.counters.tx_busy;
    disturbance();  // a lost setpoint is not sent late either
    return;
  }
  status_.controlword = controlword;
  ++status_.counters.rpdo_sent;
  if (status_.request == Cia402Request::enable && enabled && follows_target() && !stale_now &&
      !status_.heartbeat_lost && !status_.following_error) {
    if (resync_) {
      // This RPDO carried the actual position; live targets continue from it.
      target_counts_ = target;
      resync_ = false;
    }
    status_.live = true;
  } else {
    status_.live = false;
    resync_ = true;
  }
}

std::string Cia402Drive::describe_failure() const {
  if (!status_.configuration_failed) return {};
  std::string s = fmt::format("drive node {} on bus '{}': {}", node_, params_.bus, status_.failure);
  if (status_.failed_index != 0) {
    s += fmt::format(" at object 0x{:04X}:{:02X}", status_.failed_index, status_.failed_sub_index);
  }
  if (status_.failed_index == 0x1018 && status_.last_sdo_abort == 0) {
    s += fmt::format(" (expected 0x{:08X}, the drive answered 0x{:08X})", status_.identity_expected,
                     status_.identity_read);
  }
  if (status_.last_sdo_abort != 0) {
    s += fmt::format(" (abort 0x{:08X}: {})", status_.last_sdo_abort,
                     canopen::sdo_abort_text(status_.last_sdo_abort));
  }
  return s;
}

void SyncProducer::on_cycle(std::int64_t /*now_ns*/, CanPort& tx) noexcept {
  if (tx.send(canopen::encode_sync()) == CanIo::ok) {
    ++sent_;
  } else {
    ++failed_;
  }
}

}  // namespace teleassist::drivers
