#pragma once
// The HIL plant [DESIGN §8, docs/hil.md]: the two devices (master, slave) from the same
// kinematics config as the controller, the environment of the configured scenario acting on the
// slave's tool, the operator model acting on the master's tool, and the ground truth (the
// scenario's phase at every sample).
//
// Per 1 ms tick the plant takes the joint positions and velocities the simulated drives measure,
// computes FK of the tool and sensor frames, the operator's force f_h on the master tool and the
// environment's force on the slave tool (base frame), and turns each into what the JR3 measures:
//   w_sensor = ( Rᵀ(f + m_tool·g),  c × Rᵀ(m_tool·g) + (p_tool − p_sensor)_S × Rᵀ f )
// with R = R_base_sensor, c the tool load's centre of mass (sensor frame) — the model of
// rt_core::GravityCompensation, so the controller's compensation returns f (test: PlantSensor).
// The sensor reads the force the tool exerts on it, so a force f applied to the tool reads +Rᵀf.
//
// RT contract: step() is noexcept and allocation-free (test: PlantRt.StepAllocatesNothing);
// construction allocates and may throw std::invalid_argument.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>

#include "teleassist/config/parameters.hpp"
#include "teleassist/hil_mocks/profile_wrench.hpp"
#include "teleassist/ipc/messages.hpp"
#include "teleassist/rt_core/cycle_io.hpp"

namespace teleassist::hil_mocks {

struct PlantJointState {  // measured by the simulated drives this tick
  std::array<std::array<double, rt_core::kMaxCycleJoints>, 2> position{};  // [device][joint]
  std::array<std::array<double, rt_core::kMaxCycleJoints>, 2> velocity{};
};

struct PlantOutputs {  // one 1 ms tick
  // Per device (rt_core::kMasterDevice / kSlaveDevice), sensor frame, incl. the tool weight:
  // what the JR3 measures.
  std::array<ProfileWrench, 2> sensor_wrench{};
  ipc::OperatorInput operator_input{};             // deadman, gripper, ground_truth_task
  std::uint8_t ground_truth_task = ipc::kNoLabel;  // ipc::TaskId of the phase, kNoLabel outside
  std::int32_t phase_index = -1;                   // index into the scenario's phases, -1 outside
  std::array<double, 3> human_force_n{};           // f_h on the master tool, base frame
  std::array<double, 3> environment_force_n{};  // environment's force on the slave tool, base frame
  std::array<double, 3> reference_position_m{};  // operator's reference (master tool)
  std::array<double, 3> master_position_m{};     // FK of the master tool
  std::array<double, 3> slave_position_m{};      // FK of the slave tool
  std::array<double, 3> object_position_m{};     // grasp point of the (current) object
  bool grasped = false;                          // the object moves with the slave tool
  bool in_slot = false;                          // hard drive: the drive is inside the rack slot
  bool finished = false;                         // last phase done (+ end_rest_s)
};

// One phase of a scenario (built at construction from the seeded timing). The operator switches
// to the phase's task, like AGR §3's joystick, when the previous task's motion ends: the
// ground truth changes at start_s, the operator holds still for hold_s (the settle of the
// previous goal, before moving on) and then moves for motion_s.
struct PlantPhase {
  ipc::TaskId task = ipc::TaskId::idle;  // ground truth
  const char* name = "";                 // e.g. "pull_out"
  double start_s = 0.0;                  // since the start of step() time: the intention switch
  double hold_s = 0.0;                   // still, before the motion (simulation.*.settle_s)
  double motion_s = 0.0;                 // min-jerk duration (all of a phase's moves)
  double end_s = 0.0;                    // = start_s + hold_s + motion_s: the next phase's start
  int corrections = 0;                   // positioning: small moves towards the goal (else 0)
};

class Plant {
 public:
  // Non-RT: builds the devices' kinematics (rt_core::SerialChain from config.devices), the
  // environment of config.simulation.scenario and the operator of the selected profile; phase
  // timing randomised from `seed` (deterministic per seed). Throws std::invalid_argument when
  // the configuration has no simulation section, the scenario does not match scenario.name, the
  // selected profile is missing, or the geometry leaves the devices' reach / safety workspace.
  Plant(const config::Configuration& config, std::uint64_t seed);
  // As above with the operator profile `profile` instead of simulation.operator.profile.
  Plant(const config::Configuration& config, std::uint64_t seed, std::string_view profile);
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;
  Plant(Plant&&) noexcept;
  Plant& operator=(Plant&&) noexcept;

  // RT-safe (noexcept, no allocation). One tick at `t_s` seconds since the start (monotonic;
  // the first call sets the initial state from `joints`).
  void step(double t_s, const PlantJointState& joints, PlantOutputs& out) noexcept;

  [[nodiscard]] bool finished() const noexcept;
  [[nodiscard]] std::size_t phase_count() const noexcept;
  [[nodiscard]] const PlantPhase& phase(std::size_t i) const noexcept;
  [[nodiscard]] double nominal_duration_s() const noexcept;  // for progress/timeouts
  [[nodiscard]] const config::OperatorProfile& operator_profile() const noexcept;
  [[nodiscard]] config::SimulationScenario scenario() const noexcept;
  // FK of the device's tool origin at its home joint positions (base frame).
  [[nodiscard]] std::array<double, 3> home_tool_position(std::size_t device) const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace teleassist::hil_mocks
