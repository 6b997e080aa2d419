#pragma once
// The operator console's logic (`teleassist console`, docs/cli.md), apart from the terminal and
// DDS so that it can be tested with made-up key times and statuses:
//   DeadmanKey       the deadman held while key presses keep arriving (terminals send no key-up)
//   OperatorPanel    the console's OperatorInput: deadman, latching E-stop, recovery requests
//   render_console   the screen, from the newest RtStatus and the panel
// Non-RT code.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "teleassist/ipc/messages.hpp"

namespace teleassist::app {

using ConsoleClock = std::chrono::steady_clock;

// A terminal delivers key presses only: a held key is its first press, then, after the
// keyboard's auto-repeat delay, repeats at the auto-repeat rate, and nothing when it is let go.
// The deadman counts as held from a press until `first_repeat_window` after it while the repeats
// have not started, and until `repeat_window` after the latest press once they have. Letting go
// of the key is therefore noticed `repeat_window` after the last repeat (the release latency);
// a key with no repeat at all (a single tap) holds the deadman for `first_repeat_window`.
struct DeadmanWindows {
  // Longer than the auto-repeat delay (X11 660 ms, GNOME/macOS 500 ms, Linux VT 250 ms).
  std::chrono::milliseconds first_repeat_window{700};
  // Longer than the auto-repeat interval (25–40 Hz: 25–40 ms) plus the jitter of the link (ssh).
  std::chrono::milliseconds repeat_window{200};
};

class DeadmanKey {
 public:
  explicit DeadmanKey(DeadmanWindows windows) : windows_(windows) {}
  // A press (or auto-repeat) of the deadman key arrived at `t`.
  void press(ConsoleClock::time_point t);
  // Another key arrived: the terminal repeats only the last key pressed, so the deadman key's
  // repeats have ended; the deadman is released at once.
  void release();
  [[nodiscard]] bool held(ConsoleClock::time_point t) const { return t < held_until_; }
  // Since when it has been held without a break (meaningful while held()).
  [[nodiscard]] ConsoleClock::time_point held_since() const { return held_since_; }

 private:
  DeadmanWindows windows_;
  ConsoleClock::time_point held_until_{};
  ConsoleClock::time_point held_since_{};
};

// What the operator did, one key each (the keys are bound in console.cpp).
enum class ConsoleKey : std::uint8_t {
  deadman,        // hold: the deadman/enable switch
  estop,          // the E-stop: latches pressed until released with estop_release
  estop_release,  // the E-stop button pulled back out (the stop itself stays latched)
  recovery,       // ask for a recovery of the latched stop
  gripper,        // toggles the gripper command
  other,          // any other key (it ends the deadman key's auto-repeat)
};

// The console's part of OperatorInput. A recovery request needs the deadman held (a released
// deadman is itself a stop cause with safety.require_deadman, so a request without it would be
// refused): the recovery key arms a request, which is sent once the deadman has been held for
// `recovery_hold`, so that the controller has seen the held deadman before the request. An armed
// request not sent within `recovery_arm_timeout` is dropped.
struct PanelSettings {
  DeadmanWindows deadman;
  bool require_deadman = true;  // safety.require_deadman of the configuration
  std::chrono::milliseconds recovery_hold{250};
  std::chrono::milliseconds recovery_arm_timeout{10'000};
};

class OperatorPanel {
 public:
  // `console_instance`: this console's run (never 0), sent with every sample.
  OperatorPanel(PanelSettings settings, std::uint64_t console_instance);

  void key(ConsoleKey k, ConsoleClock::time_point t);
  // The sample to publish at `t`: a fresh sequence number each call (the controller's lease
  // counts only fresh samples), the deadman as held at `t`, an armed recovery sent when due.
  [[nodiscard]] ipc::OperatorInput sample(ConsoleClock::time_point t);
  // The sample to publish when the console ends: deadman released, E-stop as it is.
  [[nodiscard]] ipc::OperatorInput final_sample();

  [[nodiscard]] bool deadman_held(ConsoleClock::time_point t) const { return deadman_.held(t); }
  [[nodiscard]] bool estop_pressed() const { return estop_; }
  [[nodiscard]] bool gripper_closed() const { return gripper_; }
  [[nodiscard]] bool recovery_armed() const { return armed_.has_value(); }
  [[nodiscard]] std::uint64_t recovery_requests() const { return recovery_requests_; }
  [[nodiscard]] std::uint64_t console_instance() const { return console_instance_; }
  [[nodiscard]] const PanelSettings& settings() const { return settings_; }

 private:
  PanelSettings settings_;
  DeadmanKey deadman_;
  std::uint64_t console_instance_;
  std::uint64_t sequence_ = 0;
  std::uint64_t recovery_requests_ = 0;
  bool estop_ = false;
  bool gripper_ = false;
  std::optional<ConsoleClock::time_point> armed_;
};

// Reads a key byte sequence as a ConsoleKey: space = deadman, 'e' = E-stop, 'u' = E-stop
// release, 'r' = recovery, 'g' = gripper; 'q' and Ctrl-C are the console's own (quit).
[[nodiscard]] ConsoleKey console_key(char c);

// The newest RtStatus and how old it is.
struct StatusSeen {
  std::optional<ipc::RtStatus> status;
  std::chrono::milliseconds age{0};  // since it arrived
};

// The screen (plain text lines; the terminal code adds the ANSI clear/home sequences).
// `stale_after`: a status older than this is shown as lost (the controller stopped publishing).
[[nodiscard]] std::string render_console(const StatusSeen& seen, const OperatorPanel& panel,
                                         ConsoleClock::time_point now,
                                         std::chrono::milliseconds stale_after,
                                         const std::string& heading);

}  // namespace teleassist::app
