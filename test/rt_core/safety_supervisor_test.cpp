// SafetySupervisor: every stop trigger latches a safe stop with the right cause, the velocities
// ramp to zero, the drives get quick stop, recovery is refused while the cause persists and
// accepted after the explicit command once it is gone; labels never stop; nothing allocates.
#include "teleassist/rt_core/safety_supervisor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"

namespace teleassist::rt_core {
namespace {

constexpr double kPeriod = 0.001;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

config::SafetyParameters parameters() {
  config::SafetyParameters p;  // defaults: 150 N / 200 N / 1 m/s / box ±0.5 m / 10 cycles
  p.stop_deceleration_m_per_s2 = 5.0;
  p.fault_reset_timeout_s = 0.05;  // 50 cycles
  return p;
}

// Two devices at rest at the workspace centre, the master commanded at 0.5 m/s in x (so a stop
// has something to ramp), 2 JR3s, 14 drives and 4 buses all fresh, deadman held.
SafetyInputs nominal() {
  SafetyInputs in;
  for (auto& d : in.devices) d.present = true;
  in.devices[0].commanded_velocity_m_per_s = Eigen::Vector3d(0.5, 0.0, 0.0);
  in.devices[0].velocity_m_per_s = Eigen::Vector3d(0.5, 0.0, 0.0);
  in.devices[0].force_n = Eigen::Vector3d(0.0, 0.0, 10.0);
  in.jr3_count = 2;
  in.drive_count = 14;
  in.bus_count = 4;
  in.deadman_held = true;
  return in;
}

struct Trigger {
  std::string name;
  std::function<void(SafetyInputs&)> inject;
  SafetyCause cause;
  std::size_t index;
};

void PrintTo(const Trigger& t, std::ostream* os) {
  *os << t.name;
}

std::vector<Trigger> triggers() {
  return {
      {"non_finite_position", [](SafetyInputs& in) { in.devices[1].position_m.y() = kNan; },
       SafetyCause::non_finite, 1},
      {"non_finite_checked_value",
       [](SafetyInputs& in) {
         static const std::array<double, 3> values{0.1, std::numeric_limits<double>::infinity(),
                                                   0.3};
         in.checked_values = values;
       },
       SafetyCause::non_finite, 1},
      {"human_force",
       [](SafetyInputs& in) {
         in.devices[0].force_n = {0.0, 120.0, 100.0};
       },
       SafetyCause::human_force, 0},
      {"environment_force",
       [](SafetyInputs& in) {
         in.devices[1].force_n = {0.0, 0.0, -201.0};
       },
       SafetyCause::environment_force, 1},
      {"measured_velocity",
       [](SafetyInputs& in) {
         in.devices[1].velocity_m_per_s = {0.8, 0.8, 0};
       },
       SafetyCause::velocity, 1},
      {"commanded_velocity",
       [](SafetyInputs& in) {
         in.devices[0].commanded_velocity_m_per_s = {1.5, 0.0, 0.0};
       },
       SafetyCause::velocity, 0},
      {"workspace",
       [](SafetyInputs& in) {
         in.devices[1].position_m = {0.0, 0.0, 0.51};
       },
       SafetyCause::workspace, 1},
      {"stale_jr3", [](SafetyInputs& in) { in.jr3_cycles_since_fresh[1] = 10; },
       SafetyCause::stale_sensor, 1},
      {"stale_drive", [](SafetyInputs& in) { in.drives[7].cycles_since_tpdo = 10; },
       SafetyCause::stale_drive, 7},
      {"drive_fault", [](SafetyInputs& in) { in.drives[3].fault = true; }, SafetyCause::drive_fault,
       3},
      {"emcy", [](SafetyInputs& in) { in.drives[13].emcy_active = true; }, SafetyCause::drive_emcy,
       13},
      {"heartbeat_loss", [](SafetyInputs& in) { in.drives[0].heartbeat_lost = true; },
       SafetyCause::heartbeat_loss, 0},
      {"bus_off", [](SafetyInputs& in) { in.bus_off[2] = true; }, SafetyCause::bus_off, 2},
      {"estop", [](SafetyInputs& in) { in.estop_active = true; }, SafetyCause::estop, 0},
      {"deadman", [](SafetyInputs& in) { in.deadman_held = false; }, SafetyCause::deadman, 0},
      {"overruns", [](SafetyInputs& in) { in.overrun_limit_reached = true; }, SafetyCause::overruns,
       0},
  };
}

// Runs `count` cycles with `in`, advancing the cycle number.
const SafetyOutputs& run(SafetySupervisor& s, SafetyInputs& in, int count) {
  for (int i = 0; i < count; ++i) {
    s.update(in);
    ++in.cycle;
  }
  return s.outputs();
}

class SafetyTrigger : public ::testing::TestWithParam<Trigger> {};

TEST_P(SafetyTrigger, LatchesRampsQuickStopsAndRecoversOnlyWhenClear) {
  const Trigger& t = GetParam();
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  EXPECT_EQ(run(s, in, 10).state, SafetyState::running);
  EXPECT_EQ(s.outputs().drive_command, DriveCommand::enable);
  EXPECT_EQ(s.outputs().velocity_scale, 1.0);

  SafetyInputs bad = in;
  t.inject(bad);
  const std::uint64_t latch_cycle = bad.cycle;
  const SafetyOutputs& first = s.update(bad);
  ++bad.cycle;
  EXPECT_NE(first.state, SafetyState::running);
  EXPECT_NE(first.causes_present & mask(t.cause), 0U);
  EXPECT_EQ(s.stop_record().first_cause, t.cause)
      << describe_causes(s.stop_record().causes_at_latch);
  EXPECT_EQ(s.stop_record().first_cause_index, t.index);
  EXPECT_EQ(s.stop_record().cycle, latch_cycle);

  // The velocity scale falls monotonically to 0; then the drives get quick stop.
  double previous = first.velocity_scale;
  EXPECT_LT(previous, 1.0);
  int cycles = 0;
  while (s.outputs().state == SafetyState::stopping && cycles < 10000) {
    s.update(bad);
    ++bad.cycle;
    EXPECT_LE(s.outputs().velocity_scale, previous);
    EXPECT_EQ(s.outputs().drive_command, s.outputs().state == SafetyState::stopping
                                             ? DriveCommand::enable
                                             : DriveCommand::quick_stop);
    previous = s.outputs().velocity_scale;
    ++cycles;
  }
  ASSERT_EQ(s.outputs().state, SafetyState::stopped);
  // Ramp from ≤ 1 m/s (capped) at 5 m/s²: at most 200 cycles.
  EXPECT_LE(cycles, 200);
  EXPECT_EQ(s.outputs().velocity_scale, 0.0);
  EXPECT_EQ(s.outputs().stop_velocity_m_per_s[0].norm(), 0.0);
  EXPECT_EQ(s.outputs().drive_command, DriveCommand::quick_stop);

  // Latched: stays stopped without a request.
  run(s, bad, 100);
  EXPECT_EQ(s.outputs().state, SafetyState::stopped);

  // Recovery refused while the cause is present (drive faults/EMCY/heartbeat loss: after the
  // fault reset).
  s.request_recovery();
  s.update(bad);
  ++bad.cycle;
  if (t.cause == SafetyCause::drive_fault || t.cause == SafetyCause::drive_emcy ||
      t.cause == SafetyCause::heartbeat_loss) {
    EXPECT_EQ(s.outputs().recovery.result, RecoveryResult::pending);
    EXPECT_EQ(s.outputs().drive_command, DriveCommand::fault_reset);
    run(s, bad, 60);
  }
  EXPECT_EQ(s.outputs().recovery.result, RecoveryResult::refused);
  EXPECT_NE(s.outputs().recovery.blocking_causes & mask(t.cause), 0U);
  EXPECT_EQ(s.last_recovery().result, RecoveryResult::refused);
  EXPECT_EQ(s.outputs().state, SafetyState::stopped);
  EXPECT_EQ(s.outputs().drive_command, DriveCommand::quick_stop);

  // Cause gone: still stopped until the explicit command, then accepted.
  in.cycle = bad.cycle;
  run(s, in, 50);
  EXPECT_EQ(s.outputs().state, SafetyState::stopped);
  EXPECT_EQ(s.outputs().causes_present, 0U);
  s.request_recovery();
  s.update(in);
  ++in.cycle;
  EXPECT_EQ(s.outputs().state, SafetyState::running);
  EXPECT_EQ(s.outputs().recovery.result, RecoveryResult::accepted);
  EXPECT_TRUE(s.outputs().resynchronise);
  EXPECT_EQ(s.outputs().drive_command, DriveCommand::enable);
  EXPECT_EQ(s.outputs().velocity_scale, 1.0);
  s.update(in);
  EXPECT_FALSE(s.outputs().resynchronise);
  // The record of the last stop stays for post-mortem.
  EXPECT_EQ(s.stop_record().first_cause, t.cause);
}

INSTANTIATE_TEST_SUITE_P(EveryTrigger, SafetyTrigger, ::testing::ValuesIn(triggers()),
                         [](const auto& param_info) { return param_info.param.name; });

TEST(SafetySupervisor, RampDeceleratesAtTheConfiguredRate) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  in.devices[1].commanded_velocity_m_per_s = {0.0, -0.3, 0.0};
  run(s, in, 5);
  in.estop_active = true;
  std::vector<Eigen::Vector3d> master;
  std::vector<Eigen::Vector3d> slave;
  while (s.update(in).state == SafetyState::stopping) {
    master.push_back(s.outputs().stop_velocity_m_per_s[0]);
    slave.push_back(s.outputs().stop_velocity_m_per_s[1]);
    ++in.cycle;
  }
  // 0.5 m/s at 5 m/s² = 0.1 s = 100 cycles: 99 ramp cycles with a velocity > 0, then stopped.
  ASSERT_EQ(master.size(), 99U);
  EXPECT_NEAR(master.front().x(), 0.5 - 0.005, 1e-12);
  for (std::size_t k = 1; k < master.size(); ++k) {
    EXPECT_NEAR(master[k - 1].x() - master[k].x(), 5.0 * kPeriod, 1e-12);
    EXPECT_EQ(master[k].y(), 0.0);
    // Both devices share the ramp and keep their direction.
    EXPECT_NEAR(slave[k].y() / master[k].x(), -0.6, 1e-9);
  }
  EXPECT_EQ(s.outputs().state, SafetyState::stopped);
  EXPECT_EQ(s.outputs().drive_command, DriveCommand::quick_stop);
}

TEST(SafetySupervisor, NonFiniteCommandStopsWithoutARamp) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  run(s, in, 3);
  in.devices[0].commanded_velocity_m_per_s.x() = kNan;
  EXPECT_EQ(s.update(in).state, SafetyState::stopped);
  EXPECT_EQ(s.outputs().drive_command, DriveCommand::quick_stop);
  EXPECT_EQ(s.stop_record().first_cause, SafetyCause::non_finite);
}

TEST(SafetySupervisor, NonFiniteJointTargetsStopAtOnce) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  run(s, in, 3);
  const std::array<double, 7> good{0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
  EXPECT_TRUE(s.check_joint_targets(good, 3));
  EXPECT_EQ(s.state(), SafetyState::running);
  std::array<double, 7> bad = good;
  bad[5] = -std::numeric_limits<double>::infinity();
  EXPECT_FALSE(s.check_joint_targets(bad, 3));
  EXPECT_EQ(s.state(), SafetyState::stopped);
  EXPECT_EQ(s.outputs().drive_command, DriveCommand::quick_stop);
  EXPECT_EQ(s.stop_record().first_cause, SafetyCause::non_finite);
  EXPECT_EQ(s.stop_record().first_cause_index, 5U);
  EXPECT_EQ(s.stop_record().cycle, 3U);
  // Latched although the next cycle is clean; recovery works once requested.
  run(s, in, 10);
  EXPECT_EQ(s.state(), SafetyState::stopped);
  s.request_recovery();
  EXPECT_EQ(s.update(in).state, SafetyState::running);
}

TEST(SafetySupervisor, TransientCauseStaysLatched) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  in.bus_off[0] = true;
  s.update(in);
  in.bus_off[0] = false;
  run(s, in, 1000);
  EXPECT_EQ(s.state(), SafetyState::stopped);
  EXPECT_EQ(s.outputs().causes_present, 0U);
  EXPECT_EQ(s.stop_record().first_cause, SafetyCause::bus_off);
}

TEST(SafetySupervisor, FirstCauseIsTheLowestBitAndLaterCausesAreCollected) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  in.estop_active = true;
  in.jr3_cycles_since_fresh[0] = 50;
  s.update(in);
  ++in.cycle;
  EXPECT_EQ(s.stop_record().first_cause, SafetyCause::stale_sensor);
  EXPECT_EQ(s.stop_record().causes_at_latch,
            mask(SafetyCause::stale_sensor) | mask(SafetyCause::estop));
  in.bus_off[3] = true;
  run(s, in, 2);
  EXPECT_EQ(s.stop_record().causes_seen, mask(SafetyCause::stale_sensor) |
                                             mask(SafetyCause::estop) | mask(SafetyCause::bus_off));
  EXPECT_EQ(s.stop_record().causes_at_latch,
            mask(SafetyCause::stale_sensor) | mask(SafetyCause::estop));
  EXPECT_EQ(describe_causes(s.stop_record().causes_seen), "stale_sensor|bus_off|estop");
}

TEST(SafetySupervisor, StaleLimitsAreCyclesInARow) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  in.jr3_cycles_since_fresh[0] = 9;
  in.drives[13].cycles_since_tpdo = 9;
  run(s, in, 100);
  EXPECT_EQ(s.state(), SafetyState::running);
  in.drives[13].cycles_since_tpdo = 10;
  s.update(in);
  EXPECT_EQ(s.stop_record().first_cause, SafetyCause::stale_drive);
}

TEST(SafetySupervisor, EntriesBeyondTheCountsAreIgnored) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  in.drive_count = 2;
  in.drives[2].fault = true;
  in.bus_count = 1;
  in.bus_off[1] = true;
  in.devices[1].present = false;
  in.devices[1].position_m = {9.0, 9.0, 9.0};
  run(s, in, 10);
  EXPECT_EQ(s.state(), SafetyState::running);
}

TEST(SafetySupervisor, StaleOrInvalidLabelFallsBackToAssistanceNoneWithoutAStop) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  EXPECT_FALSE(s.update(in).assistance_none);
  in.label = LabelStatus::stale;
  EXPECT_TRUE(run(s, in, 1000).assistance_none);
  EXPECT_EQ(s.state(), SafetyState::running);
  EXPECT_EQ(s.outputs().causes_present, 0U);
  in.label = LabelStatus::invalid;
  EXPECT_TRUE(s.update(in).assistance_none);
  EXPECT_EQ(s.state(), SafetyState::running);
  in.label = LabelStatus::fresh;
  EXPECT_FALSE(s.update(in).assistance_none);
}

TEST(SafetySupervisor, DeadmanIsIgnoredWhenNotRequired) {
  config::SafetyParameters p = parameters();
  p.require_deadman = false;
  SafetySupervisor s(p, kPeriod);
  SafetyInputs in = nominal();
  in.deadman_held = false;
  run(s, in, 100);
  EXPECT_EQ(s.state(), SafetyState::running);
}

TEST(SafetySupervisor, SphereWorkspace) {
  config::SafetyParameters p = parameters();
  p.master_workspace.shape = config::WorkspaceShape::sphere;
  p.master_workspace.center_m = {0.2, 0.0, 0.4};
  p.master_workspace.radius_m = 0.1;
  SafetySupervisor s(p, kPeriod);
  SafetyInputs in = nominal();
  in.devices[0].commanded_velocity_m_per_s.setZero();        // at rest: the position alone decides
  in.devices[0].position_m = {0.2 + 0.07, 0.0, 0.4 + 0.07};  // 0.099 m from the centre
  run(s, in, 10);
  EXPECT_EQ(s.state(), SafetyState::running);
  in.devices[0].position_m = {0.2 + 0.08, 0.0, 0.4 + 0.07};  // 0.106 m
  s.update(in);
  EXPECT_EQ(s.stop_record().first_cause, SafetyCause::workspace);
  EXPECT_EQ(s.stop_record().first_cause_index, 0U);
}

// The workspace stop latches while the device can still come to rest inside (issue 14: a device
// that had left the workspace could not be recovered): the position the ramp ends at, p + v·|v| /
// (2·a_stop) along the commanded velocity, is what must be inside.
TEST(SafetySupervisor, AWorkspaceStopLatchesWhileTheRampCanStillEndInside) {
  SafetySupervisor s(parameters(), kPeriod);  // box ±0.5 m, 5 m/s²: 0.5 m/s needs 25 mm
  SafetyInputs in = nominal();
  in.devices[0].position_m = {0.40, 0.0, 0.0};
  double furthest_m = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const SafetyOutputs& out = s.update(in);
    // The drives follow the command exactly: the admittance's 0.5 m/s, then the ramp.
    const Eigen::Vector3d v = out.state == SafetyState::running
                                  ? Eigen::Vector3d(0.5, 0.0, 0.0)
                                  : Eigen::Vector3d(out.stop_velocity_m_per_s[0]);
    in.devices[0].commanded_velocity_m_per_s = v;
    in.devices[0].velocity_m_per_s = v;
    in.devices[0].position_m += kPeriod * v;
    furthest_m = std::max(furthest_m, in.devices[0].position_m.x());
    ++in.cycle;
  }
  EXPECT_EQ(s.state(), SafetyState::stopped);
  EXPECT_EQ(s.stop_record().first_cause, SafetyCause::workspace);
  EXPECT_LE(furthest_m, 0.5);
  // At rest inside the workspace nothing blocks the recovery.
  EXPECT_EQ(s.outputs().causes_present, 0U);
  s.request_recovery();
  s.update(in);
  EXPECT_EQ(s.last_recovery().result, RecoveryResult::accepted);
  EXPECT_EQ(s.state(), SafetyState::running);

  // Moving away from the near wall, or slowly enough to stop before it, is no stop.
  SafetySupervisor away(parameters(), kPeriod);
  in = nominal();
  in.devices[0].position_m = {0.49, 0.0, 0.0};
  in.devices[0].commanded_velocity_m_per_s = {-0.5, 0.0, 0.0};
  run(away, in, 10);
  EXPECT_EQ(away.state(), SafetyState::running);
  in.devices[0].commanded_velocity_m_per_s = {0.2, 0.0, 0.0};  // 4 mm to rest
  run(away, in, 10);
  EXPECT_EQ(away.state(), SafetyState::running);
  in.devices[0].commanded_velocity_m_per_s = {0.5, 0.0, 0.0};  // 25 mm to rest
  away.update(in);
  EXPECT_EQ(away.stop_record().first_cause, SafetyCause::workspace);
}

TEST(SafetySupervisor, RecoveryRequestsOutsideStoppedAreAnswered) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  s.request_recovery();
  s.update(in);
  ++in.cycle;
  EXPECT_EQ(s.outputs().recovery.result, RecoveryResult::not_stopped);
  EXPECT_EQ(s.state(), SafetyState::running);
  in.estop_active = true;
  run(s, in, 2);
  in.estop_active = false;
  s.request_recovery();
  s.update(in);
  EXPECT_EQ(s.state(), SafetyState::stopping);
  EXPECT_EQ(s.outputs().recovery.result, RecoveryResult::still_ramping);
  EXPECT_EQ(s.last_recovery().result, RecoveryResult::still_ramping);
}

// A drive fault (with its EMCY) and a lost heartbeat are cleared by the fault reset that a
// recovery with only them present sends. A drive whose heartbeat was lost (a pulled connector, a
// bus-off longer than heartbeat_timeout_s) keeps `heartbeat_lost` latched in its driver until a
// fault reset clears it (docs/cia402.md); before, its recovery was refused for ever once the
// heartbeat was back (found by scripts/soak.sh).
TEST(SafetySupervisor, AFaultResetRecoversDriveFaultsAndHeartbeatLoss) {
  struct Case {
    const char* name;
    void (*set)(DriveSafetyInputs&, bool);
  };
  const Case cases[] = {
      {"drive fault",
       [](DriveSafetyInputs& d, bool on) {
         d.fault = on;
         d.emcy_active = on;
       }},
      {"heartbeat loss", [](DriveSafetyInputs& d, bool on) { d.heartbeat_lost = on; }},
  };
  for (const auto& c : cases) {
    SafetySupervisor s(parameters(), kPeriod);
    SafetyInputs in = nominal();
    c.set(in.drives[4], true);
    run(s, in, 300);
    ASSERT_EQ(s.state(), SafetyState::stopped) << c.name;
    s.request_recovery();
    run(s, in, 5);
    EXPECT_EQ(s.outputs().recovery.result, RecoveryResult::pending) << c.name;
    EXPECT_EQ(s.outputs().drive_command, DriveCommand::fault_reset) << c.name;
    // The drive (its driver) answers the fault reset.
    c.set(in.drives[4], false);
    s.update(in);
    EXPECT_EQ(s.state(), SafetyState::running) << c.name;
    EXPECT_EQ(s.outputs().recovery.result, RecoveryResult::accepted) << c.name;
  }
}

TEST(SafetySupervisor, PendingFaultResetIsRefusedWhenAnotherCauseAppears) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  in.drives[4].fault = true;
  run(s, in, 300);
  s.request_recovery();
  run(s, in, 2);
  ASSERT_EQ(s.outputs().recovery.result, RecoveryResult::pending);
  in.estop_active = true;
  s.update(in);
  EXPECT_EQ(s.outputs().recovery.result, RecoveryResult::refused);
  EXPECT_EQ(s.outputs().recovery.blocking_causes,
            mask(SafetyCause::drive_fault) | mask(SafetyCause::estop));
  EXPECT_EQ(s.outputs().drive_command, DriveCommand::quick_stop);
}

TEST(SafetySupervisor, RecoveryCanBeRequestedFromAnotherThread) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  in.estop_active = true;
  run(s, in, 300);
  in.estop_active = false;
  std::thread operator_panel([&s] { s.request_recovery(); });
  operator_panel.join();
  s.update(in);
  EXPECT_EQ(s.state(), SafetyState::running);
  EXPECT_EQ(s.last_recovery().result, RecoveryResult::accepted);
  EXPECT_EQ(s.last_recovery().cycle, in.cycle);
}

TEST(SafetySupervisor, CycleAllocatesNothing) {
  SafetySupervisor s(parameters(), kPeriod);
  SafetyInputs in = nominal();
  const std::array<double, 4> joints{0.0, 0.1, 0.2, 0.3};
  in.checked_values = joints;
  std::size_t allocations = 0;
  {
    test::AllocationCounter counter;
    for (int round = 0; round < 20; ++round) {
      run(s, in, 50);
      in.drives[1].fault = round % 2 == 0;
      in.label = round % 3 == 0 ? LabelStatus::stale : LabelStatus::fresh;
      run(s, in, 250);
      s.request_recovery();
      run(s, in, 80);
      in.drives[1].fault = false;
      s.request_recovery();
      run(s, in, 1);
      (void)s.check_joint_targets(joints, in.cycle);
      (void)s.last_recovery();
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_EQ(s.state(), SafetyState::running);
}

TEST(SafetySupervisor, CauseNames) {
  EXPECT_EQ(to_string(SafetyCause::heartbeat_loss), "heartbeat_loss");
  EXPECT_EQ(to_string(SafetyCause::none), "none");
  EXPECT_EQ(to_string(static_cast<SafetyCause>(3U)), "");
  EXPECT_EQ(describe_causes(0), "none");
  EXPECT_EQ(to_string(SafetyState::stopping), "stopping");
  EXPECT_EQ(to_string(DriveCommand::fault_reset), "fault_reset");
  EXPECT_EQ(to_string(RecoveryResult::still_ramping), "still_ramping");
}

TEST(SafetySupervisor, RejectsABadPeriod) {
  EXPECT_THROW(SafetySupervisor(parameters(), 0.0), std::invalid_argument);
  EXPECT_THROW(SafetySupervisor(parameters(), kNan), std::invalid_argument);
}

}  // namespace
}  // namespace teleassist::rt_core
