// rt_core::Controller against the simulated nodes (HilNodeHost over mem: buses, ManualCanClock),
// driven tick by tick without the lock-step runner: recovery authentication (only an increase of
// the counter from one console instance is a request; docs/safety.md "Hostile or broken local
// peers") and the supervisor during the start-up hold (docs/cycle.md).
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>

#include "teleassist/config/loader.hpp"
#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/hil_mocks/hil_node_host.hpp"
#include "teleassist/hil_mocks/lockstep.hpp"
#include "teleassist/rt_core/controller.hpp"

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
    controller->inbox().operator_input.write(op);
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

}  // namespace
}  // namespace teleassist::hil_mocks
