#pragma once
// Safety supervisor [DESIGN §4]: checks every cycle's measured and commanded values against the
// limits of the `safety` config section and latches a safe stop on the first violation.
//
// States: running → (any stop trigger) → stopping (commanded velocities ramp to zero with
// safety.stop_deceleration_m_per_s2) → stopped (drives in quick stop). The stop stays latched
// until request_recovery() is called from outside the loop and no cause is present any more.
// Stale or invalid labels are not a stop: the output tells the cycle to use assistance none.
// Behaviour, causes and the recovery procedure: docs/safety.md.
//
// RT contract: update(), check_joint_targets() and request_recovery() are noexcept, allocate
// nothing, take no lock; the constructor is non-RT.

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "teleassist/config/safety.hpp"

namespace teleassist::rt_core {

// Fixed capacities of SafetyInputs (two 10-joint arms plus grippers, one JR3 per device plus
// spares, up to 8 buses per device: config/hard_drive.yaml uses 14).
inline constexpr std::size_t kMaxSafetyJr3Sensors = 4;
inline constexpr std::size_t kMaxSafetyDrives = 24;
inline constexpr std::size_t kMaxSafetyBuses = 16;
inline constexpr std::size_t kSafetyDevices = 2;  // index = config::DeviceRole (master, slave)

// One bit per stop trigger. The first cause of a stop is the lowest set bit among the causes
// found in the cycle that latched it.
enum class SafetyCause : std::uint32_t {
  none = 0,
  non_finite = 1U << 0,         // a measured or commanded value is NaN/Inf
  human_force = 1U << 1,        // |f_h| > max_human_force_n
  environment_force = 1U << 2,  // |f_e| > max_environment_force_n
  velocity = 1U << 3,           // |ẋ| (measured or commanded) > max_velocity_m_per_s
  workspace = 1U << 4,          // end-effector outside its workspace
  stale_sensor = 1U << 5,       // no fresh JR3 force/moment pair for stale_sensor_cycles
  stale_drive = 1U << 6,        // no TPDO from a drive for stale_drive_cycles
  drive_fault = 1U << 7,        // CiA 402 statusword in fault / fault reaction active
  drive_emcy = 1U << 8,         // an EMCY with a non-zero error code is active
  heartbeat_loss = 1U << 9,     // drive heartbeat timed out
  bus_off = 1U << 10,           // a CAN controller is bus-off
  estop = 1U << 11,             // E-stop input active
  deadman = 1U << 12,           // operator deadman/enable not held (safety.require_deadman)
  overruns = 1U << 13,          // max_consecutive_overruns RT-loop overruns in a row
};
inline constexpr std::size_t kSafetyCauseCount = 14;

using SafetyCauseMask = std::uint32_t;
[[nodiscard]] constexpr SafetyCauseMask mask(SafetyCause c) noexcept {
  return static_cast<SafetyCauseMask>(c);
}
// "human_force", "bus_off", ...; "none" for none, "" for a value that is not a single cause.
[[nodiscard]] std::string_view to_string(SafetyCause cause) noexcept;
// "human_force|bus_off", "none" for 0. Non-RT (allocates).
[[nodiscard]] std::string describe_causes(SafetyCauseMask causes);

// Whether the label mailbox held a usable label this cycle (DESIGN §4: not a stop).
enum class LabelStatus : std::uint8_t { fresh, stale, invalid };

struct DeviceSafetyInputs {
  bool present = false;  // false: the setup has no such device (1-DOF scenario: no slave)
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();        // end-effector, world frame
  Eigen::Vector3d velocity_m_per_s = Eigen::Vector3d::Zero();  // measured
  Eigen::Vector3d commanded_velocity_m_per_s = Eigen::Vector3d::Zero();  // admittance output
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();  // gravity-compensated JR3 force
};

struct DriveSafetyInputs {
  std::uint32_t cycles_since_tpdo = 0;  // 0 = a TPDO arrived for this cycle
  bool fault = false;                   // CiA 402 fault or fault reaction active
  bool emcy_active = false;             // last EMCY had a non-zero error code
  bool heartbeat_lost = false;
};

// Everything the supervisor looks at, filled by the cycle. Counts say how many entries of the
// fixed arrays are used.
struct SafetyInputs {
  std::uint64_t cycle = 0;
  // devices[0] = master (its force is f_h), devices[1] = slave (its force is f_e).
  std::array<DeviceSafetyInputs, kSafetyDevices> devices{};
  // Further measured/commanded values to finite-check (joint positions, velocities, ...);
  // may be empty. Non-owning: valid for the duration of update().
  std::span<const double> checked_values{};
  std::array<std::uint32_t, kMaxSafetyJr3Sensors> jr3_cycles_since_fresh{};
  std::size_t jr3_count = 0;
  std::array<DriveSafetyInputs, kMaxSafetyDrives> drives{};
  std::size_t drive_count = 0;
  std::array<bool, kMaxSafetyBuses> bus_off{};
  std::size_t bus_count = 0;
  bool estop_active = false;
  bool deadman_held = false;
  bool overrun_limit_reached = false;  // from RtLoop (CycleTiming::overrun_limit_reached)
  LabelStatus label = LabelStatus::fresh;
};

enum class SafetyState : std::uint8_t { running, stopping, stopped };
[[nodiscard]] std::string_view to_string(SafetyState state) noexcept;

// What the drives are told this cycle.
enum class DriveCommand : std::uint8_t {
  enable,       // operation enabled, follow the (scaled) setpoints
  quick_stop,   // controlword quick stop (0x02): hold with the drive's quick-stop ramp
  fault_reset,  // stopped, recovery pending: rising edge of controlword bit 7
};
[[nodiscard]] std::string_view to_string(DriveCommand command) noexcept;

enum class RecoveryResult : std::uint8_t {
  none,          // no request handled yet
  accepted,      // the stop was cleared; the cycle re-synchronises its setpoints
  pending,       // drive fault reset in progress
  refused,       // a cause is still present (see RecoveryStatus::blocking_causes)
  not_stopped,   // nothing to recover (running)
  still_ramping  // the stop ramp has not finished yet
};
[[nodiscard]] std::string_view to_string(RecoveryResult result) noexcept;

struct RecoveryStatus {
  RecoveryResult result = RecoveryResult::none;
  SafetyCauseMask blocking_causes = 0;  // refused: the causes still present
  std::uint64_t cycle = 0;              // when it was decided
};

// The latched stop record (post-mortem).
struct SafeStopRecord {
  SafetyCause first_cause = SafetyCause::none;
  SafetyCauseMask causes_at_latch = 0;  // every cause found in the latching cycle
  SafetyCauseMask causes_seen = 0;      // every cause seen since the latch
  std::uint64_t cycle = 0;              // the latching cycle
  // Which device, JR3 sensor, drive or bus raised first_cause; for a non-finite element of
  // checked_values or of the joint targets, its element index (0 when not indexed).
  std::size_t first_cause_index = 0;
};

struct SafetyOutputs {
  SafetyState state = SafetyState::running;
  DriveCommand drive_command = DriveCommand::enable;
  // 1 while running; ramps linearly to 0 while stopping; 0 when stopped. The cycle ignores the
  // force inputs while stopping and commands stop_velocity_m_per_s (velocity at the latch ×
  // velocity_scale), so the devices decelerate and hold position.
  double velocity_scale = 1.0;
  std::array<Eigen::Vector3d, kSafetyDevices> stop_velocity_m_per_s{Eigen::Vector3d::Zero(),
                                                                    Eigen::Vector3d::Zero()};
  SafetyCauseMask causes_present = 0;  // this cycle's triggers (also while stopped)
  bool assistance_none = false;        // label stale/invalid: fall back to assistance none
  bool resynchronise = false;          // recovery accepted this cycle: reset setpoints to measured
  RecoveryStatus recovery;             // last recovery decision
};

class SafetySupervisor {
 public:
  // sample_period_s: the cycle period (ramp and fault-reset timing). Non-RT.
  SafetySupervisor(const config::SafetyParameters& parameters, double sample_period_s);

  // RT-safe. One cycle: evaluates the triggers, advances the stop ramp, handles a pending
  // recovery request.
  const SafetyOutputs& update(const SafetyInputs& inputs) noexcept;

  // RT-safe. The last element of the output conditioning chain (after IK): a non-finite joint
  // target latches a non_finite stop at once (no ramp: the IK output cannot be trusted), so
  // the drives get quick stop. Returns whether the targets may be sent.
  bool check_joint_targets(std::span<const double> targets, std::uint64_t cycle) noexcept;

  // Any thread, lock-free: ask to clear the latched stop at the next update().
  void request_recovery() noexcept { recovery_requested_.store(true, std::memory_order_release); }
  // Any thread: the last recovery decision (lock-free copy).
  [[nodiscard]] RecoveryStatus last_recovery() const noexcept;

  // The RT thread's view (not synchronised; other threads use last_recovery()).
  [[nodiscard]] const SafetyOutputs& outputs() const noexcept { return out_; }
  [[nodiscard]] const SafeStopRecord& stop_record() const noexcept { return record_; }
  [[nodiscard]] SafetyState state() const noexcept { return out_.state; }
  [[nodiscard]] const config::SafetyParameters& parameters() const noexcept { return params_; }

 private:
  struct Evaluation {
    SafetyCauseMask causes = 0;
    SafetyCause first = SafetyCause::none;
    std::size_t first_index = 0;
  };
  [[nodiscard]] Evaluation evaluate(const SafetyInputs& in) const noexcept;
  void latch(const Evaluation& e, const SafetyInputs& in) noexcept;
  void handle_recovery(const Evaluation& e, std::uint64_t cycle) noexcept;
  void publish_recovery(RecoveryResult result, SafetyCauseMask blocking,
                        std::uint64_t cycle) noexcept;

  config::SafetyParameters params_;
  double period_s_;
  std::uint32_t fault_reset_cycles_;
  SafetyOutputs out_;
  SafeStopRecord record_;
  std::uint64_t ramp_cycles_ = 0;  // length of the current stop ramp
  std::uint64_t ramp_step_ = 0;    // cycles since the latch
  std::array<Eigen::Vector3d, kSafetyDevices> latch_velocity_{Eigen::Vector3d::Zero(),
                                                              Eigen::Vector3d::Zero()};
  std::uint32_t fault_reset_left_ = 0;  // > 0: recovery pending with fault reset
  std::atomic<bool> recovery_requested_{false};
  // result (8 bits) | blocking causes (24 bits) | cycle (32 low bits), for lock-free reading.
  std::atomic<std::uint64_t> recovery_word_{0};
};

}  // namespace teleassist::rt_core
