#pragma once
// Inputs and outputs of one control cycle [DESIGN §1, §4] (docs/cycle.md). Plain, trivially
// copyable, fixed capacity: the RT loop, the lock-step simulation and the tests fill the same
// structs, and a whole record can be copied into a ring or a recorder.

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "teleassist/classifier_service/feature_extraction.hpp"
#include "teleassist/classifier_service/task.hpp"
#include "teleassist/config/control.hpp"
#include "teleassist/rt_core/kinematics.hpp"
#include "teleassist/rt_core/safety_supervisor.hpp"

namespace teleassist::rt_core {

// Index of a device in the per-device arrays (the order of config::DevicesParameters).
inline constexpr std::size_t kMasterDevice = 0;
inline constexpr std::size_t kSlaveDevice = 1;
inline constexpr std::size_t kCycleDevices = 2;
inline constexpr std::size_t kMaxCycleJoints = static_cast<std::size_t>(kMaxJoints);
inline constexpr std::size_t kMaxCycleBuses = kMaxSafetyBuses;
inline constexpr std::size_t kMaxCycleSignals = static_cast<std::size_t>(classifier::kMaxSignals);
inline constexpr std::size_t kMaxCycleThresholds =
    static_cast<std::size_t>(classifier::kMaxThresholds);

using Vec3 = std::array<double, 3>;

// One CiA 402 drive as decoded from its TPDOs (statusword, 0x6064, 0x606C) this cycle.
struct DriveInput {
  double position = 0.0;     // rad or m (joint units)
  double velocity = 0.0;     // rad/s or m/s
  bool fresh = false;        // a TPDO arrived for this cycle (else position/velocity are ignored)
  bool fault = false;        // statusword fault / fault reaction active
  bool emcy_active = false;  // last EMCY had a non-zero error code
  bool heartbeat_lost = false;
};

struct DeviceInput {
  std::array<DriveInput, kMaxCycleJoints> drives{};  // one per joint, in joint order
  // Raw JR3 reading in the sensor frame: force N (0–2), moment N·m (3–5).
  std::array<double, 6> wrench{};
  bool wrench_fresh = false;                    // a new force/moment pair this cycle
  std::uint32_t wrench_cycles_since_fresh = 0;  // 0 when fresh
};

// The latest label from the mailbox. Validation (sequence, age, ranking) is the caller's
// LabelGate; here only its verdict.
struct LabelInput {
  classifier::Task first = classifier::Task::idle;   // T(1)
  classifier::Task second = classifier::Task::idle;  // T(2)
  LabelStatus status = LabelStatus::stale;
};

struct OperatorInput {
  bool deadman_held = false;
  bool estop_active = false;
  bool grasp = false;  // gripper closed and object held
  // The operator's ground-truth task (ipc::OperatorInput::ground_truth_task, 255 = none):
  // recorded in the telemetry only, never used for control.
  std::uint8_t ground_truth_task = 0xFF;
};

// Disagreement thresholds DT (AGR eq. 2) of the model file [AGR §2.5], replacing the configured
// agreement.* values; an unset member keeps the threshold in force. A set value must be finite
// and > 0.
struct AgreementThresholdsInput {
  bool has_transportation = false;
  double transportation_force_n = 0.0;  // on agreement.transportation.axes
  bool has_positioning = false;
  double positioning_force_n = 0.0;  // on agreement.positioning.axes
  bool has_carrying = false;
  Vec3 carrying_acceleration_m_per_s2{};  // per axis x, y, z

  // Every set value finite and > 0. RT-safe.
  [[nodiscard]] bool valid() const noexcept;
};

// New feature thresholds (and optionally hysteresis) and agreement thresholds to apply before
// this cycle's sample (DESIGN §7: "applied between samples"). Exactly G − 1 strictly increasing
// thresholds per signal for all D signals (or signals = thresholds = 0: no feature thresholds in
// this update) and valid agreement thresholds, or the whole update is rejected and counted.
struct ThresholdUpdateInput {
  bool pending = false;
  std::int32_t signals = 0;     // must equal D (or 0 with thresholds 0)
  std::int32_t thresholds = 0;  // per signal, must equal G − 1
  std::array<std::array<double, kMaxCycleThresholds>, kMaxCycleSignals> values{};
  bool has_hysteresis = false;
  std::array<double, kMaxCycleSignals> hysteresis{};
  AgreementThresholdsInput agreement;
};

struct CycleInputs {
  std::int64_t time_ns = 0;  // CLOCK_MONOTONIC (or simulated) time of this cycle
  std::array<DeviceInput, kCycleDevices> devices{};
  std::array<bool, kMaxCycleBuses> bus_off{};  // per configured bus (can.buses order)
  LabelInput label;
  OperatorInput operator_input;
  ThresholdUpdateInput thresholds;
  bool overrun_limit_reached = false;  // CycleTiming::overrun_limit_reached
};

// One record for the telemetry ring / recorder (DESIGN §8 recordings).
struct TelemetryRecord {
  std::uint64_t cycle = 0;
  std::int64_t time_ns = 0;
  classifier::Task raw_task = classifier::Task::idle;        // T(1) as used (idle when no grasp)
  classifier::Task corrected_task = classifier::Task::idle;  // correction state machine output
  config::AssistanceLaw assistance = config::AssistanceLaw::none;  // active (blend target)
  double blend_weight = 1.0;                                       // weight of the active law
  bool disagreement = false;                                       // DC
  LabelStatus label_status = LabelStatus::stale;
  Vec3 human_force_n{};        // f_h, base frame
  Vec3 environment_force_n{};  // f_e, base frame
  Vec3 master_position_m{};    // measured
  Vec3 master_velocity_m_per_s{};
  Vec3 slave_position_m{};
  Vec3 slave_velocity_m_per_s{};
  Vec3 master_command_velocity_m_per_s{};  // desired (admittance, shaped) velocities
  Vec3 slave_command_velocity_m_per_s{};
  double master_port_energy_j = 0.0;  // passivity observer (PassivityObserver)
  double network_energy_j = 0.0;
  double scaled_network_energy_j = 0.0;  // scale-aware (PassivityObserver::scaled_network_energy_j)
  Vec3 interactive_force_n{};            // f_i (AGR eq. 1)
  Vec3 interactive_acceleration_m_per_s2{};  // CA criterion input, low-passed
  bool grasp = false;
  std::uint8_t ground_truth_task = 0xFF;  // OperatorInput::ground_truth_task of this cycle
  std::int32_t signal_count = 0;          // D
  std::array<double, kMaxCycleSignals> signals{};
  std::uint32_t symbol_count = 0;  // feature events this cycle
  std::array<classifier::Symbol, kMaxCycleSignals> symbols{};
  SafetyState safety_state = SafetyState::running;
  SafetyCauseMask safety_causes = 0;
};

struct DeviceOutput {
  std::array<double, kMaxCycleJoints> joint_targets{};  // CSP targets (0x607A), joint units
  std::int32_t joints = 0;
  Vec3 desired_position_m{};  // the pose IK solved for (tool frame, base frame)
  Vec3 desired_velocity_m_per_s{};
  IkStatus ik_status = IkStatus::invalid_input;
};

struct CycleOutputs {
  std::uint64_t cycle = 0;
  std::array<DeviceOutput, kCycleDevices> devices{};
  // false: the targets failed check_joint_targets (or IK gave nothing usable); the previous
  // targets are repeated and the supervisor has latched a stop.
  bool targets_valid = false;
  DriveCommand drive_command = DriveCommand::quick_stop;
  bool hold = false;  // safe stop: desired poses frozen or ramping
  classifier::Task raw_task = classifier::Task::idle;
  classifier::Task corrected_task = classifier::Task::idle;
  config::AssistanceLaw assistance = config::AssistanceLaw::none;
  double blend_weight = 1.0;
  bool disagreement = false;
  Vec3 interactive_force_n{};
  Vec3 interactive_acceleration_m_per_s2{};
  // Blended assistance terms that acted this cycle.
  Vec3 assistance_force_n{};
  Vec3 master_added_mass_kg{};
  Vec3 master_added_damping_ns_per_m{};
  Vec3 slave_added_mass_kg{};
  Vec3 slave_added_damping_ns_per_m{};
  Vec3 slave_velocity_scale{};
  bool field_registered = false;
  // Feature events of this cycle (for the event ring) and the D signal values (sample ring).
  classifier::FeatureEventBuffer events{};
  std::uint32_t event_count = 0;
  std::array<double, kMaxCycleSignals> signal_sample{};
  std::int32_t signal_count = 0;
  bool features_active = false;      // thresholds known (else no events, samples only)
  bool thresholds_applied = false;   // an update was applied this cycle
  bool thresholds_rejected = false;  // an update was invalid and ignored
  SafetyState safety_state = SafetyState::stopped;
  SafetyCauseMask safety_causes = 0;            // present this cycle
  SafetyCause first_cause = SafetyCause::none;  // of the latched stop (stop record)
  RecoveryResult recovery = RecoveryResult::none;
  bool resynchronised = false;  // setpoints re-aligned to the measured poses this cycle
  TelemetryRecord telemetry;
};

static_assert(std::is_trivially_copyable_v<CycleInputs>);
static_assert(std::is_trivially_copyable_v<CycleOutputs>);
static_assert(std::is_trivially_copyable_v<TelemetryRecord>);

}  // namespace teleassist::rt_core
