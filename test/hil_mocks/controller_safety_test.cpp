// rt_core::Controller against the simulated nodes (HilNodeHost over mem: buses, ManualCanClock),
// driven tick by tick without the lock-step runner: recovery authentication (only an increase of
// the counter from one console instance is a request; docs/safety.md "Hostile or broken local
// peers") and the supervisor during the start-up hold (docs/cycle.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>

#include "teleassist/config/loader.hpp"
#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/hil_mocks/hil_node_host.hpp"
#include "teleassist/hil_mocks/lockstep.hpp"
#include "teleassist/rt_core/controller.hpp"
#include "teleassist/rt_core/status_publisher.hpp"

namespace teleassist::hil_mocks {
namespace {

namespace rt = teleassist::rt_core;

constexpr std::int64_t kStartNs = 1'000'000'000;
constexpr std::uint64_t kConsoleA = 0xA11CE;
constexpr std::uint64_t kConsoleB = 0xB0B;

struct Rig {
  Rig()
      : configuration(
            lockstep_configuration(config::load_configuration(std::string(TELEASSIST_SOURCE_DIR) +
                                                              "/config/sliding_object_1dof.yaml"),
                                   {})),
        period_ns(static_cast<std::int64_t>(1e9 * configuration.scenario.sample_period_s())),
        clock(kStartNs),
        now(kStartNs),
        host(std::make_unique<HilNodeHost>(configuration, clock)),
        controller(std::make_unique<rt::Controller>(configuration, clock, nullptr, 64)) {
    op.deadman_pressed = 1;
    op.console_instance = kConsoleA;
  }

  // One tick: the nodes, the operator input of this tick, the controller.
  void tick() {
    now += period_ns;
    clock.set_ns(now);
    host->step(now);
    ++op.sequence;
    if (publishing) controller->inbox().operator_input.write(op);
    controller->step(now, false);
    // Drain the telemetry ring (the recorder's job in teleassist-rt).
    rt::TelemetryRecord r;
    while (telemetry.pop(r)) {
    }
  }
  void ticks(int n) {
    for (int i = 0; i < n; ++i) tick();
  }
  bool run_until(const auto& done, int max_ticks) {
    for (int i = 0; i < max_ticks; ++i) {
      if (done()) return true;
      tick();
    }
    return done();
  }
  [[nodiscard]] rt::SafetyState state() const { return controller->last_outputs().safety_state; }
  [[nodiscard]] bool latched() const {
    return controller->counters().safe_stop_latched.load(std::memory_order_relaxed);
  }

  config::Configuration configuration;
  std::int64_t period_ns;
  drivers::ManualCanClock clock;
  std::int64_t now;
  std::unique_ptr<HilNodeHost> host;
  std::unique_ptr<rt::Controller> controller;
  ipc::SpscRingReader<rt::TelemetryRecord> telemetry{controller->telemetry().reader()};
  ipc::OperatorInput op{};
  bool publishing = true;  // false: the console is dead, its last sample stays in the mailbox
};

// Starts the cycle, latches an E-stop stop, releases the E-stop and waits until the ramp has
// ended (state stopped): a recovery request would now be accepted.
void latch_and_release_estop(Rig& rig) {
  ASSERT_TRUE(rig.run_until([&] { return rig.controller->started(); }, 3000));
  rig.ticks(50);
  ASSERT_EQ(rig.state(), rt::SafetyState::running);
  rig.op.estop_pressed = 1;
  rig.ticks(5);
  ASSERT_TRUE(rig.latched());
  rig.op.estop_pressed = 0;
  ASSERT_TRUE(rig.run_until([&] { return rig.state() == rt::SafetyState::stopped; }, 5000));
  rig.ticks(20);
  ASSERT_TRUE(rig.latched());
}

TEST(ControllerRecovery, AnIncreaseFromTheSameConsoleRecovers) {
  Rig rig;
  rig.op.recovery_requests = 5;  // the baseline: a start never replays an old request
  latch_and_release_estop(rig);
  rig.op.recovery_requests = 6;
  EXPECT_TRUE(rig.run_until([&] { return rig.state() == rt::SafetyState::running; }, 500));
  EXPECT_EQ(rig.controller->counters().recovery_requests.load(), 1U);
}

TEST(ControllerRecovery, ARestartedConsoleWhoseCounterIsBackToZeroDoesNotRecover) {
  Rig rig;
  rig.op.recovery_requests = 5;
  latch_and_release_estop(rig);
  // The console restarts: a new instance, its counter from 0. Nobody asked for a recovery.
  rig.op.console_instance = kConsoleB;
  rig.op.recovery_requests = 0;
  rig.ticks(500);
  EXPECT_TRUE(rig.latched());
  EXPECT_NE(rig.state(), rt::SafetyState::running);
  EXPECT_EQ(rig.controller->counters().console_changes.load(), 1U);
  // The restarted console's first request (0 → 1) does recover.
  rig.op.recovery_requests = 1;
  EXPECT_TRUE(rig.run_until([&] { return rig.state() == rt::SafetyState::running; }, 500));
}

TEST(ControllerRecovery, TwoAlternatingPublishersRequestNothing) {
  Rig rig;
  rig.op.recovery_requests = 5;
  latch_and_release_estop(rig);
  // A second publisher (another console, a stale HIL process) with its own counter alternates
  // with the first; every value is a baseline of its instance, none an increase.
  for (int i = 0; i < 200; ++i) {
    rig.op.console_instance = i % 2 == 0 ? kConsoleB : kConsoleA;
    rig.op.recovery_requests = i % 2 == 0 ? 9 : 5;
    rig.tick();
  }
  EXPECT_TRUE(rig.latched());
  EXPECT_NE(rig.state(), rt::SafetyState::running);
  EXPECT_EQ(rig.controller->counters().recovery_requests.load(), 0U);
}

TEST(ControllerRecovery, ACounterGoingBackWithinOneInstanceIsNoRequest) {
  Rig rig;
  rig.op.recovery_requests = 5;
  latch_and_release_estop(rig);
  // 5 → 3 → 5 from the same instance: the baseline stays at the highest value seen.
  for (int i = 0; i < 100; ++i) {
    rig.op.recovery_requests = i % 2 == 0 ? 3 : 5;
    rig.tick();
  }
  EXPECT_TRUE(rig.latched());
  EXPECT_EQ(rig.controller->counters().recovery_requests.load(), 0U);
}

// ---- The supervisor during the start-up hold ---------------------------------------------------

// An E-stop pressed and released while the drives are still booting: before, the hold did not
// look at it, so the cycle started as if nothing had happened. Now it latches and is recorded.
TEST(ControllerStartUpHold, AnEstopDuringTheHoldLatchesAStop) {
  Rig rig;
  rig.op.estop_pressed = 1;
  rig.ticks(20);
  ASSERT_FALSE(rig.controller->started());  // still in the hold
  rig.op.estop_pressed = 0;
  ASSERT_TRUE(rig.run_until([&] { return rig.controller->started(); }, 3000));
  rig.ticks(20);
  EXPECT_TRUE(rig.latched());
  EXPECT_EQ(static_cast<rt::SafetyCause>(rig.controller->counters().first_cause.load()),
            rt::SafetyCause::estop);
  // Recovered like any stop.
  rig.op.recovery_requests = 1;
  EXPECT_TRUE(rig.run_until([&] { return rig.state() == rt::SafetyState::running; }, 1000));
}

// While a stop cause is present in the hold, no drive is enabled (before: enabled at once, and
// the cycle started), and the stop and its cause are visible in the counters.
TEST(ControllerStartUpHold, DrivesStayInQuickStopWhileACauseIsPresent) {
  Rig rig;
  rig.op.estop_pressed = 1;
  rig.ticks(1500);  // far longer than a clean start takes (ACleanStartRuns)
  EXPECT_EQ(rig.controller->drives_enabled(), 0);
  EXPECT_FALSE(rig.controller->started());
  EXPECT_TRUE(rig.latched());
  EXPECT_EQ(static_cast<rt::SafetyCause>(rig.controller->counters().first_cause.load()),
            rt::SafetyCause::estop);
  // Released: the drives enable at their position, the cycle starts stopped.
  rig.op.estop_pressed = 0;
  ASSERT_TRUE(rig.run_until([&] { return rig.controller->started(); }, 3000));
  EXPECT_TRUE(rig.latched());
}

// Without a cause the hold enables the drives and the cycle starts running, as before.
TEST(ControllerStartUpHold, ACleanStartRuns) {
  Rig rig;
  ASSERT_TRUE(rig.run_until([&] { return rig.controller->started(); }, 3000));
  rig.ticks(50);
  EXPECT_FALSE(rig.latched());
  EXPECT_EQ(rig.controller->drives_enabled(), static_cast<int>(rig.controller->drive_count()));
}

// ---- The operator input lease (docs/safety.md "Operator input lease") -------------------------

// A console that dies with the deadman held: its last sample says "held" for ever. Before, the
// robot stayed enabled; now the deadman is released once the lease has run out.
TEST(ControllerOperatorLease, AConsoleThatStopsPublishingReleasesTheDeadmanAfterTheLease) {
  Rig rig;
  ASSERT_TRUE(rig.run_until([&] { return rig.controller->started(); }, 3000));
  rig.ticks(50);
  ASSERT_EQ(rig.state(), rt::SafetyState::running);
  ASSERT_TRUE(rig.controller->counters().operator_input_lease_valid.load());
  const auto lease_ticks = static_cast<int>(std::llround(
      rig.configuration.safety.operator_input_lease_s * 1e9 / static_cast<double>(rig.period_ns)));
  rig.publishing = false;  // deadman_pressed = 1 stays in the mailbox
  rig.ticks(lease_ticks - 1);
  EXPECT_EQ(rig.state(), rt::SafetyState::running) << "within the lease";
  EXPECT_TRUE(rig.controller->counters().operator_input_lease_valid.load());
  rig.ticks(2);
  EXPECT_TRUE(rig.latched()) << "the lease ran out";
  EXPECT_FALSE(rig.controller->counters().operator_input_lease_valid.load());
  EXPECT_EQ(static_cast<rt::SafetyCause>(rig.controller->counters().first_cause.load()),
            rt::SafetyCause::deadman);
  // The console is back: the deadman counts again, and the stop recovers on request.
  rig.publishing = true;
  ASSERT_TRUE(rig.run_until([&] { return rig.state() == rt::SafetyState::stopped; }, 5000));
  rig.op.recovery_requests = 1;
  EXPECT_TRUE(rig.run_until([&] { return rig.state() == rt::SafetyState::running; }, 500));
}

// A sample every tick keeps the lease: in a long run the lease never lapses and the deadman is
// never a cause (the scenario's operator may well trip another limit meanwhile).
TEST(ControllerOperatorLease, AFreshSampleEveryPeriodKeepsTheLease) {
  Rig rig;
  ASSERT_TRUE(rig.run_until([&] { return rig.controller->started(); }, 3000));
  for (int i = 0; i < 1000; ++i) {
    rig.tick();
    ASSERT_TRUE(rig.controller->counters().operator_input_lease_valid.load()) << "tick " << i;
    ASSERT_EQ(rig.controller->last_outputs().safety_causes & rt::mask(rt::SafetyCause::deadman), 0U)
        << "tick " << i;
  }
}

// ---- RtStatus: why the robot stopped and why a recovery was refused -----------------------------

// The stop record, the supervisor's state, the refused recovery with its blocking causes, the
// drives and the accepted console are all in the RtStatus (before: safe_stop_latched only).
TEST(ControllerStatus, RtStatusCarriesTheStopRecordTheRefusedRecoveryAndTheConsole) {
  Rig rig;
  rt::CycleStatistics statistics(rig.period_ns);
  rt::StatisticsSnapshot scratch;
  ASSERT_TRUE(rig.run_until([&] { return rig.controller->started(); }, 3000));
  rig.ticks(50);
  const auto running = rt::build_status(*rig.controller, statistics, scratch, 1);
  EXPECT_EQ(running.safety_state, static_cast<std::uint8_t>(rt::SafetyState::running));
  EXPECT_EQ(running.first_stop_cause, 0U);
  EXPECT_EQ(running.drives_configured, rig.controller->drive_count());
  EXPECT_EQ(running.drives_enabled, rig.controller->drive_count());
  EXPECT_EQ(running.operator_input_lease_valid, 1);
  EXPECT_EQ(running.console_instance, kConsoleA);
  EXPECT_EQ(running.operator_input_rejected, 0U);
  EXPECT_EQ(running.agreement_mode, 0);
  // The 1-DOF scenario starts with assistance none (no label yet): no DC.
  EXPECT_TRUE(std::isnan(running.agreement_dc));

  // An E-stop held through the stop: the recovery request is refused with estop blocking.
  rig.op.estop_pressed = 1;
  ASSERT_TRUE(rig.run_until([&] { return rig.state() == rt::SafetyState::stopped; }, 5000));
  rig.op.recovery_requests = 1;
  ASSERT_TRUE(rig.run_until(
      [&] { return rig.controller->last_outputs().recovery == rt::RecoveryResult::refused; }, 100));
  rig.ticks(2);
  const auto stopped = rt::build_status(*rig.controller, statistics, scratch, 2);
  const auto estop = rt::mask(rt::SafetyCause::estop);
  EXPECT_EQ(stopped.safe_stop_latched, 1);
  EXPECT_EQ(stopped.safety_state, static_cast<std::uint8_t>(rt::SafetyState::stopped));
  EXPECT_EQ(stopped.first_stop_cause, estop);
  EXPECT_EQ(stopped.stop_causes_at_latch & estop, estop);
  EXPECT_EQ(stopped.stop_causes_seen & estop, estop);
  EXPECT_GT(stopped.stop_cycle, 0U);
  EXPECT_EQ(stopped.recovery_result, static_cast<std::uint8_t>(rt::RecoveryResult::refused));
  EXPECT_EQ(stopped.recovery_blocking_causes, estop);
  EXPECT_GT(stopped.recovery_cycle, stopped.stop_cycle);
  EXPECT_EQ(stopped.console_instance, kConsoleA);
}

// RtStatus carries every bus's controller state and TEC/REC as the error frames reported them
// (linux/can/error.h: CAN_ERR_CRTL warning/passive in data[1], CAN_ERR_CNT TEC data[6], REC
// data[7]); the other bus stays error-active at 0/0.
TEST(ControllerStatus, EachBusesErrorStateAndCountersAreInTheStatus) {
  Rig rig;
  rt::CycleStatistics statistics(rig.period_ns);
  rt::StatisticsSnapshot scratch;
  ASSERT_TRUE(rig.run_until([&] { return rig.controller->started(); }, 3000));
  ASSERT_GE(rig.controller->bus_count(), 2U);
  const auto clean = rt::build_status(*rig.controller, statistics, scratch, 1);
  EXPECT_EQ(clean.bus_count, rig.controller->bus_count());
  EXPECT_EQ(clean.bus_state[0], 0);
  EXPECT_EQ(clean.bus_tx_errors[0], 0);
  ASSERT_TRUE(rig.host->inject_error_frame(
      1, drivers::make_can_error_frame(drivers::kCanErrCrtl | drivers::kCanErrCnt,
                                       drivers::kCanErrCrtlTxPassive, 131, 7)));
  rig.ticks(3);
  const auto passive = rt::build_status(*rig.controller, statistics, scratch, 2);
  EXPECT_EQ(passive.bus_state[1], static_cast<std::uint8_t>(drivers::CanBusState::error_passive));
  EXPECT_EQ(passive.bus_tx_errors[1], 131);
  EXPECT_EQ(passive.bus_rx_errors[1], 7);
  EXPECT_EQ(passive.bus_state[0], static_cast<std::uint8_t>(drivers::CanBusState::error_active));
  EXPECT_EQ(passive.bus_tx_errors[0], 0);
  EXPECT_EQ(passive.bus_rx_errors[0], 0);
}

// max_wakeup_latency_ns is the largest wake-up latency of the cycles since the previous status.
TEST(ControllerStatus, TheWakeUpLatencyIsTheMaximumSinceThePreviousStatus) {
  Rig rig;
  rt::CycleStatistics statistics(rig.period_ns);
  rt::StatisticsSnapshot scratch;
  auto record = [&](std::int64_t wake_ns) {
    rt::CycleSample sample;
    sample.wake_latency_ns = wake_ns;
    statistics.record(sample);
  };
  record(40'000);
  record(120'000);
  record(7'000);
  EXPECT_EQ(rt::build_status(*rig.controller, statistics, scratch, 1).max_wakeup_latency_ns,
            120'000);
  record(9'000);
  record(3'000);
  EXPECT_EQ(rt::build_status(*rig.controller, statistics, scratch, 2).max_wakeup_latency_ns, 9'000);
  // No cycle since: nothing to report (not the previous window's value again).
  EXPECT_EQ(rt::build_status(*rig.controller, statistics, scratch, 3).max_wakeup_latency_ns, 0);
}

}  // namespace
}  // namespace teleassist::hil_mocks
