#pragma once
// The control cycle [DESIGN §1 "One code path, several runtimes", §4 cycle order]: one object,
// constructed non-RT from the configuration (everything allocated there), with an RT-safe
// step(inputs, outputs) over its preallocated workspace. The same object is driven by the RT
// loop, the lock-step simulation and the tests. Order, frames, sign conventions and the safe
// stop / recovery flow: docs/cycle.md.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

#include "teleassist/classifier_service/feature_extraction.hpp"
#include "teleassist/config/parameters.hpp"
#include "teleassist/rt_core/admittance.hpp"
#include "teleassist/rt_core/agreement.hpp"
#include "teleassist/rt_core/assistance.hpp"
#include "teleassist/rt_core/cycle_io.hpp"
#include "teleassist/rt_core/gravity_compensation.hpp"
#include "teleassist/rt_core/kinematics.hpp"
#include "teleassist/rt_core/safety_supervisor.hpp"

namespace teleassist::rt_core {

// Feature thresholds from outside the config (e.g. a model file's FeatureModel), as plain
// vectors so rt_core needs no model-file reader. Empty = use recognition.features.
// Lower end of every feature signal (all are norms): the lowest level's band starts here.
inline constexpr double kFeatureSignalMinimum = 0.0;

struct FeatureThresholds {
  std::vector<std::vector<double>> thresholds;  // D × (G − 1)
  std::vector<double> hysteresis;               // D, or empty
};

class ControlCycle {
 public:
  // Non-RT. Throws std::invalid_argument when the configuration cannot be run by the cycle
  // (more signals, joints or buses than the fixed capacities, thresholds of the wrong shape).
  // Without thresholds (neither here nor in recognition.features) the feature extraction is
  // inactive (samples but no events) until a ThresholdUpdateInput supplies them.
  explicit ControlCycle(const config::Configuration& configuration,
                        const FeatureThresholds& thresholds = {});
  ControlCycle(const ControlCycle&) = delete;
  ControlCycle& operator=(const ControlCycle&) = delete;
  ControlCycle(ControlCycle&&) = delete;
  ControlCycle& operator=(ControlCycle&&) = delete;
  ~ControlCycle() = default;

  // RT-safe (noexcept, no allocation, no lock). One cycle in the order of DESIGN §4. The first
  // call (and every call until the joint positions are finite) initialises like reset().
  void step(const CycleInputs& in, CycleOutputs& out) noexcept;

  // RT-safe. Aligns every setpoint to the measured poses in `in` (admittance states, held
  // orientations, IK seeds, joint targets = measured joint positions), blends nothing
  // (assistance none), resets agreement, correction and feature levels. Returns false and
  // changes nothing when a joint position is not finite.
  bool reset(const CycleInputs& in) noexcept;

  // RT-safe. One period of the start-up hold (Controller, before the first step()): the
  // supervisor evaluates what needs no running cycle — E-stop, bus-off, drive fault, EMCY and
  // heartbeat loss — and latches on it exactly as in a running cycle, so a stop cause seen
  // during start-up is recorded and must be recovered. Not evaluated during the hold: the
  // kinematic limits and stale data (nothing is followed yet), the deadman (the operator takes
  // the handle for the first cycle, which checks it) and overruns (the first periods fault in
  // pages). docs/cycle.md "Start-up hold".
  const SafetyOutputs& hold(const CycleInputs& in) noexcept;

  // Any thread, lock-free: forwarded to SafetySupervisor::request_recovery().
  void request_recovery() noexcept { supervisor_.request_recovery(); }
  // control.assistance.forced from the next cycle on: a forced task's law while an object is
  // held, blended in like any switch (the coupled-stability tests switch laws under load with
  // it). RT-safe; call from the thread that runs step().
  void force_assistance(config::ForcedAssistance forced) noexcept { forced_assistance_ = forced; }

  [[nodiscard]] bool initialised() const noexcept { return initialised_; }
  [[nodiscard]] double period_s() const noexcept { return period_s_; }
  [[nodiscard]] int dof(std::size_t device) const noexcept { return devices_[device].chain.dof(); }
  [[nodiscard]] const SerialChain& chain(std::size_t device) const noexcept {
    return devices_[device].chain;
  }
  // RT-safe; after a successful reset(). Takes each device's sensor bias from its current
  // reading, as the reading with the handle released at the zeroing pose: a JR3 zeroed
  // (ZERO_OFFS) with the tool mounted reads −w_load(R0) there, and without this the tool load
  // at R0 would appear as an external force (docs/control.md "Sensor zero"). Devices without a
  // fresh, finite reading keep their bias; returns how many devices took one.
  int capture_sensor_bias(const CycleInputs& in) noexcept;
  // Non-RT configuration of the sensor bias (e.g. from a reading taken unloaded at start-up).
  [[nodiscard]] GravityCompensation& gravity_compensation(std::size_t device) noexcept {
    return devices_[device].gravity;
  }
  [[nodiscard]] const SafetySupervisor& supervisor() const noexcept { return supervisor_; }
  [[nodiscard]] const BilateralAdmittance& admittance() const noexcept { return admittance_; }
  // The time-domain passivity observer over the measured forces and velocities of every cycle.
  [[nodiscard]] const PassivityObserver& passivity() const noexcept { return passivity_; }
  [[nodiscard]] const AssistanceBlender& blender() const noexcept { return blender_; }
  [[nodiscard]] const classifier::FeatureExtractor& features() const noexcept { return extractor_; }
  [[nodiscard]] const CorrectionStateMachine& correction() const noexcept { return correction_; }
  [[nodiscard]] const AgreementCriterion& agreement() const noexcept { return agreement_; }
  // Rejected threshold updates since construction.
  [[nodiscard]] std::uint64_t rejected_threshold_updates() const noexcept {
    return rejected_thresholds_;
  }

 private:
  struct Device {
    Device(const config::DeviceParameters& parameters,
           const std::array<double, 3>& gravity_m_per_s2,
           const config::RotationalAdmittanceParameters& rotation, double period_s);

    SerialChain chain;
    KinematicsData data;
    Jacobian jacobian;
    DlsIkSolver ik;
    GravityCompensation gravity;
    RotationalAdmittance rotation;
    IkTask ik_task;
    // Projection onto the directions the device can move: identity, or a aᵀ for a single
    // prismatic joint along a (the 1-DOF device: "norms of the single axis").
    Eigen::Matrix3d projection = Eigen::Matrix3d::Identity();
    Eigen::Vector3d workspace_reference = Eigen::Vector3d::Zero();
    JointVector q;       // last fresh measured positions
    JointVector qd;      // last fresh measured velocities
    JointVector target;  // last joint targets sent
    JointVector seed;    // IK seed (last solution)
    JointVector solution;
    Eigen::Vector3d position = Eigen::Vector3d::Zero();  // measured tool origin, base frame
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // J·q̇, linear part
    Eigen::Vector3d desired_position = Eigen::Vector3d::Zero();
    Eigen::Vector3d desired_velocity = Eigen::Vector3d::Zero();
    Wrench wrench_base = Wrench::Zero();  // compensated, base axes, moment about the tool origin
    std::array<std::uint32_t, kMaxCycleJoints> cycles_since_tpdo{};
  };

  void measure(const CycleInputs& in) noexcept;
  void extract_features(const CycleInputs& in, CycleOutputs& out) noexcept;
  void apply_thresholds(const ThresholdUpdateInput& update, CycleOutputs& out) noexcept;
  // δ of every signal = min(requested δ, classifier::hysteresis_bound of its thresholds in
  // force): a δ of a band or more freezes a level (THMS eq. 1–2; docs/cycle.md).
  void bound_hysteresis() noexcept;
  [[nodiscard]] TaskRanking ranking(const CycleInputs& in) noexcept;
  void fill_safety_inputs(const CycleInputs& in) noexcept;
  void solve_ik(CycleOutputs& out) noexcept;
  void write_outputs(const CycleInputs& in, CycleOutputs& out) noexcept;
  void align(const CycleInputs& in) noexcept;

  double period_s_;
  bool idle_from_grasp_;
  config::TaskAssistanceParameters task_assistance_;
  config::ForcedAssistance forced_assistance_;
  std::array<config::FeatureSignal, kMaxCycleSignals> signals_{};
  int signal_count_ = 0;
  int thresholds_per_signal_ = 0;
  std::size_t bus_count_ = 0;

  std::array<Device, kCycleDevices> devices_;
  BilateralAdmittance admittance_;
  PassivityObserver passivity_;
  AssistanceBlender blender_;
  AgreementCriterion agreement_;
  CorrectionStateMachine correction_;
  bool features_active_ = false;  // before extractor_: make_extractor() sets it
  classifier::FeatureExtractor extractor_;
  SafetySupervisor supervisor_;

  // Per-cycle workspace.
  SafetyInputs safety_in_;
  static constexpr std::size_t kCheckedValues = kCycleDevices * (2 * kMaxCycleJoints + 6);
  std::array<double, kCheckedValues> checked_{};
  std::size_t checked_count_ = 0;
  std::array<double, 2 * kMaxCycleJoints> target_values_{};
  std::array<double, kMaxCycleSignals> sample_{};
  // δ per signal as configured or last sent, before bound_hysteresis().
  std::array<double, kMaxCycleSignals> requested_hysteresis_{};
  Eigen::Vector3d human_force_ = Eigen::Vector3d::Zero();        // f_h
  Eigen::Vector3d environment_force_ = Eigen::Vector3d::Zero();  // f_e
  Eigen::Vector3d torque_ = Eigen::Vector3d::Zero();             // τ_h − τ_e

  std::uint64_t cycle_ = 0;
  bool initialised_ = false;
  bool grasp_ = false;
  bool targets_valid_ = false;
  classifier::Task raw_task_ = classifier::Task::idle;
  std::uint64_t rejected_thresholds_ = 0;
};

}  // namespace teleassist::rt_core
