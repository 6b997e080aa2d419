#pragma once
// Safety supervisor limits [DESIGN §4]: force, velocity and workspace limits, freshness limits
// for sensor and drive data, the safe-stop ramp and the overrun limit. Plain data, SI units;
// ranges are checked by the `safety` section of the loader (section_safety.cpp) and listed in
// docs/configuration.md. What the supervisor does with them: docs/safety.md.

#include <array>
#include <string>
#include <string_view>

#include "teleassist/config/enum_names.hpp"

namespace teleassist::config {

enum class WorkspaceShape { box, sphere };
inline constexpr EnumName<WorkspaceShape> kWorkspaceShapeNames[] = {
    {WorkspaceShape::box, "box"},
    {WorkspaceShape::sphere, "sphere"},
};

// Where a device's end-effector may be, in the world frame of its kinematic chain.
struct WorkspaceParameters {
  WorkspaceShape shape = WorkspaceShape::box;
  std::array<double, 3> center_m = {0.0, 0.0, 0.0};
  std::array<double, 3> half_extent_m = {0.5, 0.5, 0.5};  // box only: per axis, each > 0
  double radius_m = 0.5;                                  // sphere only: > 0
  friend bool operator==(const WorkspaceParameters&, const WorkspaceParameters&) = default;
};

struct SafetyParameters {
  // Norm limits; above them the supervisor latches a safe stop. The seeds give none: the
  // defaults are well above the forces of the experiments (AGR DT 17.8/19.8 N) and below what
  // a 7-DOF arm's JR3 full scale and the operator can take.
  double max_human_force_n = 150.0;        // |f_h|, N; > 0
  double max_environment_force_n = 200.0;  // |f_e|, N; > 0
  double max_velocity_m_per_s = 1.0;       // |ẋ| measured and commanded, per device; > 0
  WorkspaceParameters master_workspace;
  WorkspaceParameters slave_workspace;
  // Cycles without a fresh JR3 force/moment pair (per sensor) or a TPDO (per drive) before a
  // stop; [1, 100000]. The drivers' own can.*.stale_cycles only mark data as stale.
  int stale_sensor_cycles = 10;
  int stale_drive_cycles = 10;
  // Safe stop: commanded Cartesian velocities ramp to zero with this deceleration, then the
  // drives get quick stop; > 0.
  double stop_deceleration_m_per_s2 = 5.0;
  // Consecutive RT-loop overruns that trigger a safe stop; [1, 100000].
  int max_consecutive_overruns = 10;
  // DESIGN §4: a released deadman is a latched safe stop. false = the setup has no deadman
  // input (simulation, HIL without an operator panel); the input is then ignored.
  bool require_deadman = true;
  // Operator input lease (docs/safety.md "Operator input lease"): the deadman/enable and E-stop
  // of the last OperatorInput count only for this long after it arrived; without a fresh
  // sample the deadman is released (a deadman stop when require_deadman). [0.002, 10] s.
  double operator_input_lease_s = 0.1;
  // The only OperatorInput writer accepted: the identity it carries in its DDS USER_DATA QoS
  // (teleassist console: "teleassist-console", teleassist-hil: "teleassist-hil"). Samples of
  // any other writer are rejected and counted (RtStatus::operator_input_rejected).
  // 1-64 characters of [A-Za-z0-9._-].
  std::string console_writer = "teleassist-console";
  // teleassist-rt: how long the start-up hold may wait for every configured drive to follow
  // targets and every JR3 to deliver wrenches; then it names the missing nodes and exits 1
  // (docs/safety.md "Start-up timeout"). [1, 3600] s.
  double startup_timeout_s = 30.0;
  // After a recovery request while only drive faults/EMCY remain, the drives get fault reset
  // for at most this long before the recovery is refused; (0, 10].
  double fault_reset_timeout_s = 0.5;
  friend bool operator==(const SafetyParameters&, const SafetyParameters&) = default;
};

[[nodiscard]] constexpr std::string_view to_string(WorkspaceShape v) noexcept {
  return enum_name<WorkspaceShape>(kWorkspaceShapeNames, v);
}

}  // namespace teleassist::config
