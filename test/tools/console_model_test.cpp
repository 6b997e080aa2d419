// The operator console's logic (tools/teleassist/console_model.hpp) with made-up key times and
// statuses: the deadman follows key auto-repeat, a recovery request goes out only with the
// deadman held, every sample has a fresh sequence, and the screen names the stop's causes and
// why a recovery was refused.
#include "console_model.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "teleassist/rt_core/safety_supervisor.hpp"

namespace teleassist::app {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using ::testing::Not;
namespace rt = teleassist::rt_core;

constexpr ConsoleClock::time_point t0 = ConsoleClock::time_point{} + 1000s;

DeadmanWindows windows() {
  return {.first_repeat_window = 700ms, .repeat_window = 200ms};
}

TEST(ConsoleDeadman, HeldFromTheFirstPressUntilTheAutoRepeatDelayWindowEnds) {
  DeadmanKey key(windows());
  EXPECT_FALSE(key.held(t0));
  key.press(t0);
  EXPECT_TRUE(key.held(t0));
  EXPECT_TRUE(key.held(t0 + 699ms));   // the keyboard's repeat delay has not passed yet
  EXPECT_FALSE(key.held(t0 + 700ms));  // a tap: no repeats came
}

TEST(ConsoleDeadman, RepeatsKeepItHeldAndItIsReleasedTheRepeatWindowAfterTheLastOne) {
  DeadmanKey key(windows());
  key.press(t0);
  // X11's defaults: the first repeat 660 ms after the press, then every 40 ms.
  auto t = t0 + 660ms;
  for (int i = 0; i < 50; ++i, t += 40ms) {
    key.press(t);
    EXPECT_TRUE(key.held(t + 39ms));
  }
  const auto last = t - 40ms;
  EXPECT_TRUE(key.held(last + 199ms));
  EXPECT_FALSE(key.held(last + 200ms));  // let go: noticed within the repeat window
  EXPECT_EQ(key.held_since(), t0);
}

TEST(ConsoleDeadman, AGapLongerThanTheRepeatWindowIsARelease) {
  DeadmanKey key(windows());
  key.press(t0);
  key.press(t0 + 500ms);                    // repeats began
  key.press(t0 + 800ms);                    // 300 ms gap > 200 ms window: it had been released
  EXPECT_EQ(key.held_since(), t0 + 800ms);  // a new hold, with the long first window again
  EXPECT_TRUE(key.held(t0 + 1400ms));
}

TEST(ConsoleDeadman, AnotherKeyEndsTheAutoRepeatSoItReleasesTheDeadmanAtOnce) {
  OperatorPanel panel({.deadman = windows()}, 7);
  panel.key(ConsoleKey::deadman, t0);
  panel.key(ConsoleKey::deadman, t0 + 500ms);
  EXPECT_TRUE(panel.deadman_held(t0 + 510ms));
  panel.key(ConsoleKey::gripper, t0 + 520ms);
  EXPECT_FALSE(panel.deadman_held(t0 + 520ms));
  EXPECT_EQ(panel.sample(t0 + 520ms).deadman_pressed, 0);
}

TEST(ConsolePanel, EverySampleHasAFreshSequenceAndTheConsoleInstance) {
  OperatorPanel panel({.deadman = windows()}, 0xabcdef);
  const auto a = panel.sample(t0);
  const auto b = panel.sample(t0);
  EXPECT_EQ(b.sequence, a.sequence + 1);
  EXPECT_EQ(a.console_instance, 0xabcdefU);
  EXPECT_EQ(a.deadman_pressed, 0);
  EXPECT_EQ(a.estop_pressed, 0);
  EXPECT_EQ(a.ground_truth_task, ipc::kNoLabel);
}

TEST(ConsolePanel, TheEstopLatchesUntilReleasedAndReleasesTheDeadman) {
  OperatorPanel panel({.deadman = windows()}, 1);
  panel.key(ConsoleKey::deadman, t0);
  panel.key(ConsoleKey::estop, t0 + 10ms);
  const auto pressed = panel.sample(t0 + 20ms);
  EXPECT_EQ(pressed.estop_pressed, 1);
  EXPECT_EQ(pressed.deadman_pressed, 0);
  EXPECT_EQ(panel.sample(t0 + 10s).estop_pressed, 1);  // no key: still pressed
  panel.key(ConsoleKey::estop_release, t0 + 11s);
  EXPECT_EQ(panel.sample(t0 + 11s).estop_pressed, 0);
  // Quitting keeps a pressed E-stop pressed.
  panel.key(ConsoleKey::estop, t0 + 12s);
  EXPECT_EQ(panel.final_sample().estop_pressed, 1);
}

TEST(ConsolePanel, ARecoveryRequestGoesOutOnceTheDeadmanHasBeenHeldAfterTheKey) {
  OperatorPanel panel({.deadman = windows(), .recovery_hold = 250ms}, 1);
  panel.key(ConsoleKey::recovery, t0);
  EXPECT_TRUE(panel.recovery_armed());
  EXPECT_EQ(panel.sample(t0 + 1s).recovery_requests, 0U);  // no deadman: not sent
  panel.key(ConsoleKey::deadman, t0 + 2s);
  panel.key(ConsoleKey::deadman, t0 + 2s + 100ms);
  EXPECT_EQ(panel.sample(t0 + 2s + 200ms).recovery_requests, 0U);  // held 200 ms < 250 ms
  panel.key(ConsoleKey::deadman, t0 + 2s + 240ms);
  const auto sent = panel.sample(t0 + 2s + 260ms);
  EXPECT_EQ(sent.recovery_requests, 1U);
  EXPECT_EQ(sent.deadman_pressed, 1);
  EXPECT_FALSE(panel.recovery_armed());
  // One request per key press.
  panel.key(ConsoleKey::deadman, t0 + 2s + 400ms);
  EXPECT_EQ(panel.sample(t0 + 2s + 450ms).recovery_requests, 1U);
}

TEST(ConsolePanel, AnArmedRecoveryExpires) {
  OperatorPanel panel({.deadman = windows(), .recovery_arm_timeout = 5s}, 1);
  panel.key(ConsoleKey::recovery, t0);
  (void)panel.sample(t0 + 6s);
  EXPECT_FALSE(panel.recovery_armed());
  panel.key(ConsoleKey::deadman, t0 + 7s);
  EXPECT_EQ(panel.sample(t0 + 7s + 500ms).recovery_requests, 0U);
}

TEST(ConsolePanel, WithoutTheDeadmanRequirementARecoveryIsSentAtOnce) {
  OperatorPanel panel({.deadman = windows(), .require_deadman = false}, 1);
  panel.key(ConsoleKey::recovery, t0);
  EXPECT_EQ(panel.sample(t0).recovery_requests, 1U);
}

TEST(ConsolePanel, QuittingReleasesTheDeadman) {
  OperatorPanel panel({.deadman = windows()}, 1);
  panel.key(ConsoleKey::deadman, t0);
  EXPECT_EQ(panel.final_sample().deadman_pressed, 0);
}

TEST(ConsoleKeys, TheKeyBindings) {
  EXPECT_EQ(console_key(' '), ConsoleKey::deadman);
  EXPECT_EQ(console_key('e'), ConsoleKey::estop);
  EXPECT_EQ(console_key('u'), ConsoleKey::estop_release);
  EXPECT_EQ(console_key('r'), ConsoleKey::recovery);
  EXPECT_EQ(console_key('g'), ConsoleKey::gripper);
  EXPECT_EQ(console_key('x'), ConsoleKey::other);
}

ipc::RtStatus stopped_by_deadman() {
  ipc::RtStatus s;
  s.sequence = 42;
  s.cycles = 5000;
  s.safe_stop_latched = 1;
  s.safety_state = 2;
  s.first_stop_cause = rt::mask(rt::SafetyCause::deadman);
  s.stop_causes_at_latch = rt::mask(rt::SafetyCause::deadman);
  s.stop_causes_seen = rt::mask(rt::SafetyCause::deadman) | rt::mask(rt::SafetyCause::estop);
  s.stop_cycle = 4000;
  s.recovery_result = static_cast<std::uint8_t>(rt::RecoveryResult::refused);
  s.recovery_blocking_causes = rt::mask(rt::SafetyCause::estop);
  s.recovery_cycle = 4900;
  s.drives_enabled = 1;
  s.drives_configured = 2;
  s.agreement_dc = std::numeric_limits<double>::quiet_NaN();
  s.max_wakeup_latency_ns = 57'000;
  s.max_cycle_time_ns = 120'000;
  s.operator_input_lease_valid = 1;
  s.operator_input_rejected = 3;
  s.console_instance = 9;
  s.active_task = ipc::kNoLabel;
  return s;
}

TEST(ConsoleScreen, AStopShowsItsCausesByNameAndWhyTheRecoveryWasRefused) {
  OperatorPanel panel({.deadman = windows()}, 9);
  const std::string screen =
      render_console({stopped_by_deadman(), 100ms}, panel, t0, 1000ms, "heading");
  EXPECT_THAT(screen, HasSubstr("State:        STOPPED (safe stop latched)"));
  EXPECT_THAT(screen, HasSubstr("First cause:  deadman"));
  EXPECT_THAT(screen, HasSubstr("seen since estop|deadman"));
  EXPECT_THAT(
      screen,
      HasSubstr(
          "Recovery:     REFUSED at cycle 4900, still present: estop — release the E-stop (u)"));
  EXPECT_THAT(screen, HasSubstr("Drives:       1/2 enabled"));
  EXPECT_THAT(screen, HasSubstr("DC -"));
  EXPECT_THAT(screen, HasSubstr("max wake-up latency 57 µs"));
  EXPECT_THAT(screen, HasSubstr("accepted console this one 0x9; foreign samples rejected 3"));
  EXPECT_THAT(screen, HasSubstr("DEADMAN released"));
}

TEST(ConsoleScreen, ARunningControllerWithALabelAndTheAgreement) {
  OperatorPanel panel({.deadman = windows()}, 9);
  panel.key(ConsoleKey::deadman, t0);
  ipc::RtStatus s = stopped_by_deadman();
  s.safe_stop_latched = 0;
  s.safety_state = 0;
  s.recovery_result = static_cast<std::uint8_t>(rt::RecoveryResult::accepted);
  s.label_valid = 1;
  s.active_task = 2;
  s.active_assistance = 2;
  s.agreement_dc = 0.25;
  s.agreement_mode = 1;
  const std::string screen = render_console({s, 10ms}, panel, t0, 1000ms, "heading");
  EXPECT_THAT(screen, HasSubstr("State:        RUNNING"));
  EXPECT_THAT(screen, HasSubstr("Recovery:     accepted (cycle 4900)"));
  EXPECT_THAT(screen, Not(HasSubstr("REFUSED")));
  EXPECT_THAT(screen, HasSubstr("Label:        positioning   assistance positioning"));
  EXPECT_THAT(screen, HasSubstr("DC 0.25 (correction)"));
  EXPECT_THAT(screen, HasSubstr("DEADMAN HELD"));
}

// Each CAN bus's controller state with TEC/REC, anything but error-active in capitals.
TEST(ConsoleScreen, ShowsEachBusesErrorStateAndCounters) {
  OperatorPanel panel({.deadman = windows()}, 9);
  ipc::RtStatus s = stopped_by_deadman();
  s.bus_count = 2;
  s.bus_state[1] = 2;
  s.bus_tx_errors[1] = 131;
  s.bus_rx_errors[1] = 4;
  const std::string screen = render_console({s, 10ms}, panel, t0, 1000ms, "heading");
  EXPECT_THAT(
      screen,
      HasSubstr("CAN buses:    0: error-active TEC 0 REC 0; 1: ERROR-PASSIVE TEC 131 REC 4"));
}

TEST(ConsoleScreen, ALostOrMissingStatusIsSaid) {
  OperatorPanel panel({.deadman = windows()}, 9);
  EXPECT_THAT(render_console({}, panel, t0, 1000ms, "h"), HasSubstr("NO STATUS yet"));
  EXPECT_THAT(render_console({stopped_by_deadman(), 2500ms}, panel, t0, 1000ms, "h"),
              HasSubstr("STATUS LOST: none for 2.5 s"));
}

}  // namespace
}  // namespace teleassist::app
