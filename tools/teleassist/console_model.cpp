// The operator console's logic (console_model.hpp); the terminal and DDS are in console.cpp.

#include "console_model.hpp"

#include <fmt/format.h>

#include <cmath>
#include <string_view>

#include "teleassist/classifier_service/task.hpp"
#include "teleassist/rt_core/safety_supervisor.hpp"

namespace teleassist::app {

namespace rt = teleassist::rt_core;

void DeadmanKey::press(ConsoleClock::time_point t) {
  if (!held(t)) {
    held_since_ = t;
    held_until_ = t + windows_.first_repeat_window;
    return;
  }
  // A repeat: from now on the release is noticed repeat_window after the last press. A repeat
  // earlier than the first window's end never shortens the hold below the repeat window.
  held_until_ = t + windows_.repeat_window;
}

void DeadmanKey::release() {
  held_until_ = {};
}

OperatorPanel::OperatorPanel(PanelSettings settings, std::uint64_t console_instance)
    : settings_(settings), deadman_(settings.deadman), console_instance_(console_instance) {}

void OperatorPanel::key(ConsoleKey k, ConsoleClock::time_point t) {
  if (k == ConsoleKey::deadman) {
    deadman_.press(t);
    return;
  }
  deadman_.release();
  switch (k) {
    case ConsoleKey::estop:
      estop_ = true;
      break;
    case ConsoleKey::estop_release:
      estop_ = false;
      break;
    case ConsoleKey::recovery:
      armed_ = t;
      break;
    case ConsoleKey::gripper:
      gripper_ = !gripper_;
      break;
    case ConsoleKey::deadman:
    case ConsoleKey::other:
      break;
  }
}

ipc::OperatorInput OperatorPanel::sample(ConsoleClock::time_point t) {
  const bool held = deadman_.held(t);
  if (armed_) {
    if (t - *armed_ > settings_.recovery_arm_timeout) {
      armed_.reset();
    } else if (!settings_.require_deadman ||
               (held && t - deadman_.held_since() >= settings_.recovery_hold &&
                deadman_.held_since() >= *armed_)) {
      // The deadman hold that sends the request began after the key: a deadman held since
      // before would mean the recovery key's press ended its auto-repeat (key() released it).
      ++recovery_requests_;
      armed_.reset();
    }
  }
  ipc::OperatorInput in;
  in.sequence = ++sequence_;
  in.deadman_pressed = held ? 1 : 0;
  in.gripper_closed = gripper_ ? 1 : 0;
  in.estop_pressed = estop_ ? 1 : 0;
  in.ground_truth_task = ipc::kNoLabel;
  in.recovery_requests = recovery_requests_;
  in.console_instance = console_instance_;
  return in;
}

ipc::OperatorInput OperatorPanel::final_sample() {
  deadman_.release();
  armed_.reset();
  return sample(ConsoleClock::time_point{});
}

ConsoleKey console_key(char c) {
  switch (c) {
    case ' ':
      return ConsoleKey::deadman;
    case 'e':
    case 'E':
      return ConsoleKey::estop;
    case 'u':
    case 'U':
      return ConsoleKey::estop_release;
    case 'r':
    case 'R':
      return ConsoleKey::recovery;
    case 'g':
    case 'G':
      return ConsoleKey::gripper;
    default:
      return ConsoleKey::other;
  }
}

namespace {

std::string_view task_name(std::uint8_t task) {
  if (task == ipc::kNoLabel || task >= classifier::kTaskCount) return "none";
  return classifier::to_string(static_cast<classifier::Task>(task));
}

std::string_view assistance_name(std::uint8_t assistance) {
  if (assistance >= ipc::kAssistanceCount) return "?";
  return classifier::to_string(static_cast<classifier::Assistance>(assistance));
}

std::string_view safety_state_name(std::uint8_t state) {
  switch (state) {
    case 0:
      return "RUNNING";
    case 1:
      return "STOPPING (safe-stop ramp)";
    case 2:
      return "STOPPED (safe stop latched)";
    default:
      return "?";
  }
}

std::string cause_name(std::uint32_t cause) {
  const std::string_view name = rt::to_string(static_cast<rt::SafetyCause>(cause));
  return name.empty() ? fmt::format("0x{:x}", cause) : std::string(name);
}

std::string microseconds(std::int64_t ns) {
  return fmt::format("{:.0f} µs", static_cast<double>(ns) / 1000.0);
}

// What the operator has to do about a refused recovery, per blocking cause.
std::string recovery_hint(std::uint32_t blocking) {
  using C = rt::SafetyCause;
  if ((blocking & rt::mask(C::estop)) != 0) return "release the E-stop (u), then r";
  if ((blocking & rt::mask(C::deadman)) != 0) return "press r, then hold SPACE";
  return "clear the cause, then r and hold SPACE";
}

// Each bus's controller state and error counters; anything but error-active in capitals.
std::string bus_line(const ipc::RtStatus& s) {
  static constexpr std::array<const char*, 4> kStates{"error-active", "ERROR-WARNING",
                                                      "ERROR-PASSIVE", "BUS-OFF"};
  std::string out = "CAN buses:   ";
  if (s.bus_count == 0) return out + " -";
  for (std::size_t b = 0; b < std::min<std::size_t>(s.bus_count, ipc::kStatusBuses); ++b) {
    const char* state = s.bus_state[b] < kStates.size() ? kStates[s.bus_state[b]] : "?";
    out += fmt::format("{} {}: {} TEC {} REC {}", b == 0 ? "" : ";", b, state, s.bus_tx_errors[b],
                       s.bus_rx_errors[b]);
  }
  return out;
}

std::string recovery_line(const ipc::RtStatus& s) {
  const auto result = static_cast<rt::RecoveryResult>(s.recovery_result);
  if (result == rt::RecoveryResult::none) return "Recovery:     none requested";
  if (result == rt::RecoveryResult::refused) {
    return fmt::format("Recovery:     REFUSED at cycle {}, still present: {} — {}",
                       s.recovery_cycle, rt::describe_causes(s.recovery_blocking_causes),
                       recovery_hint(s.recovery_blocking_causes));
  }
  return fmt::format("Recovery:     {} (cycle {})", rt::to_string(result), s.recovery_cycle);
}

}  // namespace

std::string render_console(const StatusSeen& seen, const OperatorPanel& panel,
                           ConsoleClock::time_point now, std::chrono::milliseconds stale_after,
                           const std::string& heading) {
  std::string out = heading + "\n\n";
  if (!seen.status) {
    out += "Controller:   NO STATUS yet from teleassist-rt (is it running on this domain?)\n";
  } else {
    const ipc::RtStatus& s = *seen.status;
    if (seen.age > stale_after) {
      out += fmt::format("Controller:   STATUS LOST: none for {:.1f} s (last below)\n",
                         static_cast<double>(seen.age.count()) / 1000.0);
    } else {
      out += fmt::format("Controller:   live, status #{}, cycle {}\n", s.sequence, s.cycles);
    }
    out += fmt::format("State:        {}\n", safety_state_name(s.safety_state));
    if (s.first_stop_cause != 0) {
      out += fmt::format("First cause:  {} (index {}, cycle {}){}\n",
                         cause_name(s.first_stop_cause), s.stop_cause_index, s.stop_cycle,
                         s.safety_state == 0 ? " — the last stop, recovered" : "");
      out += fmt::format("Causes:       at latch {}; seen since {}\n",
                         rt::describe_causes(s.stop_causes_at_latch),
                         rt::describe_causes(s.stop_causes_seen));
    } else {
      out += "First cause:  none\n";
    }
    out += recovery_line(s) + "\n";
    out += fmt::format("Drives:       {}/{} enabled\n", s.drives_enabled, s.drives_configured);
    out += bus_line(s) + "\n";
    out += fmt::format("Label:        {}{}   assistance {}\n", task_name(s.active_task),
                       s.label_valid != 0 ? "" : " (no valid label)",
                       assistance_name(s.active_assistance));
    if (std::isnan(s.agreement_dc)) {
      out += "Agreement:    DC -\n";
    } else {
      out += fmt::format("Agreement:    DC {:.2f} ({})\n", s.agreement_dc,
                         s.agreement_mode == 1 ? "correction" : "normal");
    }
    out += fmt::format("Loop:         max cycle {}, max wake-up latency {}, overruns {}\n",
                       microseconds(s.max_cycle_time_ns), microseconds(s.max_wakeup_latency_ns),
                       s.overruns);
    out += fmt::format("Input lease:  {}; accepted console {}{}; foreign samples rejected {}\n",
                       s.operator_input_lease_valid != 0 ? "valid" : "EXPIRED",
                       s.console_instance == panel.console_instance() ? "this one " : "",
                       fmt::format("0x{:x}", s.console_instance), s.operator_input_rejected);
  }
  out += "\n";
  out += fmt::format("This console: instance 0x{:x}   DEADMAN {}   E-STOP {}   gripper {}\n",
                     panel.console_instance(), panel.deadman_held(now) ? "HELD" : "released",
                     panel.estop_pressed() ? "PRESSED" : "released",
                     panel.gripper_closed() ? "closed" : "open");
  out += fmt::format("              recovery requests sent {}{}\n", panel.recovery_requests(),
                     panel.recovery_armed() ? "; one ARMED: hold SPACE to send it" : "");
  out +=
      "Keys:         hold SPACE = deadman (by key auto-repeat)   e = E-stop   u = release E-stop\n"
      "              r = recovery (then hold SPACE)   g = gripper   q = quit (deadman released)\n";
  return out;
}

}  // namespace teleassist::app
