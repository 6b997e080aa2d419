// Safety supervisor [DESIGN §4]; behaviour documented in docs/safety.md.
#include "teleassist/rt_core/safety_supervisor.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>

namespace teleassist::rt_core {

namespace {

constexpr std::string_view kCauseNames[kSafetyCauseCount] = {
    "non_finite",   "human_force", "environment_force", "velocity",   "workspace",
    "stale_sensor", "stale_drive", "drive_fault",       "drive_emcy", "heartbeat_loss",
    "bus_off",      "estop",       "deadman",           "overruns",
};

// Causes a CiA 402 fault reset can clear; recovery with only these present resets the drives.
// heartbeat_loss (also a drive not operational or rebooted) is latched in Cia402Drive until a
// fault reset (docs/cia402.md "fault_reset"): without it here, a drive whose heartbeat came back
// (a re-plugged connector, a bus-off longer than heartbeat_timeout_s) was refused for ever. A
// heartbeat still missing re-latches at once and the reset is refused.
constexpr SafetyCauseMask kResettable = mask(SafetyCause::drive_fault) |
                                        mask(SafetyCause::drive_emcy) |
                                        mask(SafetyCause::heartbeat_loss);

bool finite(const Eigen::Vector3d& v) noexcept {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

bool inside(const config::WorkspaceParameters& w, const Eigen::Vector3d& p) noexcept {
  const Eigen::Vector3d c(w.center_m[0], w.center_m[1], w.center_m[2]);
  if (w.shape == config::WorkspaceShape::sphere) return (p - c).norm() <= w.radius_m;
  for (Eigen::Index i = 0; i < 3; ++i) {
    if (std::abs(p[i] - c[i]) > w.half_extent_m[static_cast<std::size_t>(i)]) return false;
  }
  return true;
}

// Records `cause` (with the index that raised it) into the evaluation; the first cause is the
// lowest bit, so the order of the add() calls does not matter.
struct Collector {
  SafetyCauseMask causes = 0;
  SafetyCause first = SafetyCause::none;
  std::size_t first_index = 0;
  void add(SafetyCause cause, std::size_t index) noexcept {
    if ((causes & mask(cause)) == 0 && (first == SafetyCause::none || mask(cause) < mask(first))) {
      first = cause;
      first_index = index;
    }
    causes |= mask(cause);
  }
};

}  // namespace

std::string_view to_string(SafetyCause cause) noexcept {
  if (cause == SafetyCause::none) return "none";
  const auto bits = mask(cause);
  if (!std::has_single_bit(bits)) return "";
  const auto index = static_cast<std::size_t>(std::countr_zero(bits));
  return index < kSafetyCauseCount ? kCauseNames[index] : std::string_view{};
}

std::string describe_causes(SafetyCauseMask causes) {
  if (causes == 0) return "none";
  std::string out;
  for (std::size_t i = 0; i < kSafetyCauseCount; ++i) {
    if ((causes & (1U << i)) == 0) continue;
    if (!out.empty()) out += '|';
    out += kCauseNames[i];
  }
  return out;
}

std::string_view to_string(SafetyState state) noexcept {
  switch (state) {
    case SafetyState::running:
      return "running";
    case SafetyState::stopping:
      return "stopping";
    case SafetyState::stopped:
      return "stopped";
  }
  return "";
}

std::string_view to_string(DriveCommand command) noexcept {
  switch (command) {
    case DriveCommand::enable:
      return "enable";
    case DriveCommand::quick_stop:
      return "quick_stop";
    case DriveCommand::fault_reset:
      return "fault_reset";
  }
  return "";
}

std::string_view to_string(RecoveryResult result) noexcept {
  switch (result) {
    case RecoveryResult::none:
      return "none";
    case RecoveryResult::accepted:
      return "accepted";
    case RecoveryResult::pending:
      return "pending";
    case RecoveryResult::refused:
      return "refused";
    case RecoveryResult::not_stopped:
      return "not_stopped";
    case RecoveryResult::still_ramping:
      return "still_ramping";
  }
  return "";
}

SafetySupervisor::SafetySupervisor(const config::SafetyParameters& parameters,
                                   double sample_period_s)
    : params_(parameters), period_s_(sample_period_s), fault_reset_cycles_(0) {
  if (!(sample_period_s > 0.0) || !std::isfinite(sample_period_s)) {
    throw std::invalid_argument("SafetySupervisor: sample period must be finite and > 0");
  }
  fault_reset_cycles_ = static_cast<std::uint32_t>(
      std::max(1.0, std::ceil(params_.fault_reset_timeout_s / sample_period_s)));
}

SafetySupervisor::Evaluation SafetySupervisor::evaluate(const SafetyInputs& in) const noexcept {
  Collector c;
  for (std::size_t d = 0; d < kSafetyDevices; ++d) {
    const DeviceSafetyInputs& dev = in.devices[d];
    if (!dev.present) continue;
    if (!finite(dev.position_m) || !finite(dev.velocity_m_per_s) ||
        !finite(dev.commanded_velocity_m_per_s) || !finite(dev.force_n)) {
      // Limits of a non-finite value are meaningless; report only the NaN/Inf.
      c.add(SafetyCause::non_finite, d);
      continue;
    }
    const double force_limit = d == 0 ? params_.max_human_force_n : params_.max_environment_force_n;
    if (dev.force_n.norm() > force_limit) {
      c.add(d == 0 ? SafetyCause::human_force : SafetyCause::environment_force, d);
    }
    if (dev.velocity_m_per_s.norm() > params_.max_velocity_m_per_s ||
        dev.commanded_velocity_m_per_s.norm() > params_.max_velocity_m_per_s) {
      c.add(SafetyCause::velocity, d);
    }
    // The workspace must contain where a stop latched now would end: the ramp from the commanded
    // velocity v at a_stop covers at most |v|² / (2·a_stop) along v (a uniformly decelerated
    // stop). So the stop latches while the device can still come to rest inside, and a stopped
    // device is inside, where recovery is possible (issue 14's soak: a device stopped outside
    // could never be recovered).
    const auto& workspace = d == 0 ? params_.master_workspace : params_.slave_workspace;
    const double a_stop = params_.stop_deceleration_m_per_s2;
    const Eigen::Vector3d rest_m =
        a_stop > 0.0 ? Eigen::Vector3d(dev.position_m + dev.commanded_velocity_m_per_s *
                                                            dev.commanded_velocity_m_per_s.norm() /
                                                            (2.0 * a_stop))
                     : dev.position_m;
    if (!inside(workspace, dev.position_m) || !inside(workspace, rest_m)) {
      c.add(SafetyCause::workspace, d);
    }
  }
  for (std::size_t i = 0; i < in.checked_values.size(); ++i) {
    if (!std::isfinite(in.checked_values[i])) {
      c.add(SafetyCause::non_finite, i);
      break;
    }
  }
  const auto sensors = std::min(in.jr3_count, kMaxSafetyJr3Sensors);
  for (std::size_t i = 0; i < sensors; ++i) {
    if (in.jr3_cycles_since_fresh[i] >= static_cast<std::uint32_t>(params_.stale_sensor_cycles)) {
      c.add(SafetyCause::stale_sensor, i);
    }
  }
  const auto drives = std::min(in.drive_count, kMaxSafetyDrives);
  for (std::size_t i = 0; i < drives; ++i) {
    const DriveSafetyInputs& drive = in.drives[i];
    if (drive.cycles_since_tpdo >= static_cast<std::uint32_t>(params_.stale_drive_cycles)) {
      c.add(SafetyCause::stale_drive, i);
    }
    if (drive.fault) c.add(SafetyCause::drive_fault, i);
    if (drive.emcy_active) c.add(SafetyCause::drive_emcy, i);
    if (drive.heartbeat_lost) c.add(SafetyCause::heartbeat_loss, i);
  }
  const auto buses = std::min(in.bus_count, kMaxSafetyBuses);
  for (std::size_t i = 0; i < buses; ++i) {
    if (in.bus_off[i]) c.add(SafetyCause::bus_off, i);
  }
  if (in.estop_active) c.add(SafetyCause::estop, 0);
  if (params_.require_deadman && !in.deadman_held) c.add(SafetyCause::deadman, 0);
  if (in.overrun_limit_reached) c.add(SafetyCause::overruns, 0);
  return {c.causes, c.first, c.first_index};
}

void SafetySupervisor::latch(const Evaluation& e, const SafetyInputs& in) noexcept {
  record_ = {e.first, e.causes, e.causes, in.cycle, e.first_index};
  fault_reset_left_ = 0;
  // Ramp from the commanded velocity at the latch (capped at the limit) down to zero with the
  // configured deceleration; all devices share the ramp, so they come to rest together.
  double fastest = 0.0;
  bool all_finite = true;
  for (std::size_t d = 0; d < kSafetyDevices; ++d) {
    latch_velocity_[d].setZero();
    const DeviceSafetyInputs& dev = in.devices[d];
    if (!dev.present) continue;
    if (!finite(dev.commanded_velocity_m_per_s)) {
      all_finite = false;
      continue;
    }
    Eigen::Vector3d v = dev.commanded_velocity_m_per_s;
    const double speed = v.norm();
    if (speed > params_.max_velocity_m_per_s) v *= params_.max_velocity_m_per_s / speed;
    latch_velocity_[d] = v;
    fastest = std::max(fastest, v.norm());
  }
  if (!all_finite) {
    // Without a trustworthy velocity there is nothing to ramp from: hold at once.
    for (auto& v : latch_velocity_) v.setZero();
    fastest = 0.0;
  }
  const double ramp_s = fastest / params_.stop_deceleration_m_per_s2;
  ramp_cycles_ = static_cast<std::uint64_t>(std::ceil(ramp_s / period_s_));
  ramp_step_ = 0;
  out_.state = SafetyState::stopping;
}

void SafetySupervisor::publish_recovery(RecoveryResult result, SafetyCauseMask blocking,
                                        std::uint64_t cycle) noexcept {
  out_.recovery = {result, blocking, cycle};
  const std::uint64_t word = static_cast<std::uint64_t>(result) |
                             (static_cast<std::uint64_t>(blocking & 0xFFFFFFU) << 8U) |
                             ((cycle & 0xFFFFFFFFU) << 32U);
  recovery_word_.store(word, std::memory_order_release);
}

RecoveryStatus SafetySupervisor::last_recovery() const noexcept {
  const std::uint64_t word = recovery_word_.load(std::memory_order_acquire);
  return {static_cast<RecoveryResult>(word & 0xFFU),
          static_cast<SafetyCauseMask>((word >> 8U) & 0xFFFFFFU), word >> 32U};
}

void SafetySupervisor::handle_recovery(const Evaluation& e, std::uint64_t cycle) noexcept {
  const bool requested = recovery_requested_.exchange(false, std::memory_order_acq_rel);
  if (requested) {
    if (out_.state == SafetyState::running) {
      publish_recovery(RecoveryResult::not_stopped, 0, cycle);
      return;
    }
    if (out_.state == SafetyState::stopping) {
      publish_recovery(RecoveryResult::still_ramping, e.causes, cycle);
      return;
    }
    if (e.causes != 0 && (e.causes & ~kResettable) == 0) {
      // Only drive faults/EMCY/heartbeat loss remain: a fault reset may clear them; decide when it
      // has had time to act.
      fault_reset_left_ = fault_reset_cycles_;
      publish_recovery(RecoveryResult::pending, e.causes, cycle);
      return;
    }
    if (e.causes != 0) {
      publish_recovery(RecoveryResult::refused, e.causes, cycle);
      return;
    }
  } else if (fault_reset_left_ == 0) {
    return;
  }
  // Stopped and either a fresh request with no cause present, or a pending fault reset.
  if (e.causes == 0) {
    fault_reset_left_ = 0;
    out_.state = SafetyState::running;
    out_.resynchronise = true;
    publish_recovery(RecoveryResult::accepted, 0, cycle);
    return;
  }
  if ((e.causes & ~kResettable) != 0 || --fault_reset_left_ == 0) {
    fault_reset_left_ = 0;
    publish_recovery(RecoveryResult::refused, e.causes, cycle);
  }
}

const SafetyOutputs& SafetySupervisor::update(const SafetyInputs& in) noexcept {
  const Evaluation e = evaluate(in);
  out_.causes_present = e.causes;
  out_.resynchronise = false;
  // DESIGN §4: a label that is stale or invalid is not a stop; assistance falls back to none.
  out_.assistance_none = in.label != LabelStatus::fresh;

  if (out_.state == SafetyState::running && e.causes != 0) {
    latch(e, in);
  } else if (out_.state != SafetyState::running) {
    record_.causes_seen |= e.causes;
  }
  if (out_.state == SafetyState::stopping) {
    ++ramp_step_;
    if (ramp_step_ >= ramp_cycles_) out_.state = SafetyState::stopped;
  }
  handle_recovery(e, in.cycle);

  switch (out_.state) {
    case SafetyState::running:
      out_.velocity_scale = 1.0;
      out_.drive_command = DriveCommand::enable;
      for (auto& v : out_.stop_velocity_m_per_s) v.setZero();
      break;
    case SafetyState::stopping:
      out_.velocity_scale =
          1.0 - static_cast<double>(ramp_step_) / static_cast<double>(ramp_cycles_);
      out_.drive_command = DriveCommand::enable;
      for (std::size_t d = 0; d < kSafetyDevices; ++d) {
        out_.stop_velocity_m_per_s[d] = latch_velocity_[d] * out_.velocity_scale;
      }
      break;
    case SafetyState::stopped:
      out_.velocity_scale = 0.0;
      out_.drive_command =
          fault_reset_left_ > 0 ? DriveCommand::fault_reset : DriveCommand::quick_stop;
      for (auto& v : out_.stop_velocity_m_per_s) v.setZero();
      break;
  }
  return out_;
}

bool SafetySupervisor::check_joint_targets(std::span<const double> targets,
                                           std::uint64_t cycle) noexcept {
  for (std::size_t i = 0; i < targets.size(); ++i) {
    if (std::isfinite(targets[i])) continue;
    if (out_.state == SafetyState::running) {
      record_ = {SafetyCause::non_finite, mask(SafetyCause::non_finite),
                 mask(SafetyCause::non_finite), cycle, i};
    } else {
      record_.causes_seen |= mask(SafetyCause::non_finite);
    }
    fault_reset_left_ = 0;
    ramp_cycles_ = 0;
    ramp_step_ = 0;
    out_.state = SafetyState::stopped;
    out_.velocity_scale = 0.0;
    out_.drive_command = DriveCommand::quick_stop;
    out_.causes_present |= mask(SafetyCause::non_finite);
    for (auto& v : out_.stop_velocity_m_per_s) v.setZero();
    return false;
  }
  return true;
}

}  // namespace teleassist::rt_core
