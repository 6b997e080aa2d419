// `teleassist console [--config C]`: the operator console on a terminal (docs/cli.md). Plain
// termios and ANSI escapes, so it works in any terminal and over `ssh -t`; the logic (deadman by
// key auto-repeat, E-stop, recovery requests, the screen) is console_model.hpp.

#include <fmt/format.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

#include "commands.hpp"
#include "console_model.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/ipc/dds.hpp"

namespace teleassist::app {
namespace {

using namespace std::chrono_literals;

std::atomic<bool> g_console_stop{false};
extern "C" void on_console_signal(int /*signal*/) {
  g_console_stop.store(true, std::memory_order_relaxed);
}

struct ConsoleArgs {
  std::string config;
  int first_repeat_window_ms = 700;
  int repeat_window_ms = 200;
  double publish_rate_hz = 50.0;
};

// Raw keys in, the alternate screen out; restored on every way out of run_console.
class TerminalSession {
 public:
  TerminalSession() {
    if (::tcgetattr(STDIN_FILENO, &saved_) != 0) {
      throw std::runtime_error("cannot read the terminal's settings (tcgetattr)");
    }
    termios raw = saved_;
    // No line buffering, no echo, Ctrl-C as a key (the console quits with the deadman released
    // rather than dying), no flow control; output processing stays on.
    raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO | ISIG | IEXTEN);
    raw.c_iflag &= ~static_cast<tcflag_t>(IXON | ICRNL);
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    if (::tcsetattr(STDIN_FILENO, TCSANOW, &raw) != 0) {
      throw std::runtime_error("cannot put the terminal into raw mode (tcsetattr)");
    }
    std::fputs("\x1b[?1049h\x1b[?25l", stdout);  // alternate screen, cursor hidden
    std::fflush(stdout);
  }
  ~TerminalSession() {
    std::fputs("\x1b[?25h\x1b[?1049l", stdout);
    std::fflush(stdout);
    ::tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  TerminalSession(const TerminalSession&) = delete;
  TerminalSession& operator=(const TerminalSession&) = delete;
  TerminalSession(TerminalSession&&) = delete;
  TerminalSession& operator=(TerminalSession&&) = delete;

  static void draw(const std::string& screen) {
    std::string out = "\x1b[H";
    for (std::size_t b = 0; b < screen.size();) {
      std::size_t e = screen.find('\n', b);
      if (e == std::string::npos) e = screen.size();
      out.append(screen, b, e - b);
      out += "\x1b[K\n";  // clear the rest of the line
      b = e + 1;
    }
    out += "\x1b[J";  // and the rest of the screen
    std::fwrite(out.data(), 1, out.size(), stdout);
    std::fflush(stdout);
  }

 private:
  termios saved_{};
};

std::uint64_t new_console_instance() {
  std::random_device device;
  std::uint64_t v = 0;
  while (v == 0) v = (static_cast<std::uint64_t>(device()) << 32U) ^ device();
  return v;
}

int run_console(const ConsoleArgs& a) {
  if (a.first_repeat_window_ms < a.repeat_window_ms || a.repeat_window_ms < 20 ||
      a.first_repeat_window_ms > 2000) {
    throw std::invalid_argument(fmt::format(
        "--deadman-first-window-ms {} / --deadman-repeat-window-ms {}: expected 20 ≤ repeat "
        "window ≤ first window ≤ 2000 ms",
        a.first_repeat_window_ms, a.repeat_window_ms));
  }
  if (!(a.publish_rate_hz >= 10.0 && a.publish_rate_hz <= 1000.0)) {
    throw std::invalid_argument(
        fmt::format("--publish-rate-hz: expected 10 to 1000 Hz, got {}", a.publish_rate_hz));
  }
  std::string config_file = a.config;
  if (config_file.empty()) {
    const char* env = std::getenv("TELEASSIST_CONFIG");  // NOLINT(concurrency-mt-unsafe)
    if (env == nullptr || *env == '\0') {
      throw std::invalid_argument("no configuration: give --config or set TELEASSIST_CONFIG");
    }
    config_file = env;
  }
  const auto config = config::load_configuration(config_file);
  namespace dds = teleassist::ipc::dds;
  if (config.safety.console_writer != dds::kConsoleWriterIdentity) {
    // The controller drops every other writer's samples: this console's deadman, E-stop and
    // recovery key would do nothing while its screen says otherwise.
    throw std::invalid_argument(fmt::format(
        "{}: safety.console_writer is '{}': the controller accepts OperatorInput only from that "
        "writer, so this console ('{}') would be ignored; set safety.console_writer: {} "
        "(docs/safety.md \"Operator input lease\")",
        config_file, config.safety.console_writer, dds::kConsoleWriterIdentity,
        dds::kConsoleWriterIdentity));
  }
  if (::isatty(STDIN_FILENO) != 1 || ::isatty(STDOUT_FILENO) != 1) {
    throw std::invalid_argument(
        "the console needs a terminal on stdin and stdout (over ssh: ssh -t HOST teleassist "
        "console)");
  }

  const auto profile =
      config.ipc.dds.profile.empty() ? dds::default_profile() : config.ipc.dds.profile;
  dds::Domain domain(static_cast<std::uint32_t>(config.ipc.dds.domain_id), profile);
  dds::Participant participant(domain);
  dds::Writer<ipc::OperatorInput> writer(participant, dds::kConsoleWriterIdentity);
  dds::Reader<ipc::RtStatus> reader(participant);

  PanelSettings settings;
  settings.deadman.first_repeat_window = std::chrono::milliseconds(a.first_repeat_window_ms);
  settings.deadman.repeat_window = std::chrono::milliseconds(a.repeat_window_ms);
  settings.require_deadman = config.safety.require_deadman;
  OperatorPanel panel(settings, new_console_instance());
  // At least five samples per lease (docs/safety.md "Operator input lease"), so one or two lost
  // or late samples never let the controller's lease lapse while the deadman is held.
  const auto publish_period =
      std::chrono::duration_cast<ConsoleClock::duration>(std::chrono::duration<double>(
          std::min(1.0 / a.publish_rate_hz, config.safety.operator_input_lease_s / 5.0)));
  // Three status periods without one: the controller is gone (or the network is).
  const auto stale_after = std::max(
      500ms, std::chrono::milliseconds(static_cast<int>(3000.0 / config.ipc.dds.status_rate_hz)));
  const std::string heading = fmt::format(
      "teleassist console — {} — DDS domain {} — input every {:.0f} ms, lease {:.0f} ms",
      config_file, config.ipc.dds.domain_id,
      std::chrono::duration<double, std::milli>(publish_period).count(),
      config.safety.operator_input_lease_s * 1e3);

  struct sigaction sa {};
  sa.sa_handler = on_console_signal;
  sigemptyset(&sa.sa_mask);
  // SIGHUP: the ssh session or the terminal went away.
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(s, &sa, nullptr);

  TerminalSession terminal;
  StatusSeen seen;
  ConsoleClock::time_point status_arrival{};
  auto next_publish = ConsoleClock::now();
  auto next_draw = next_publish;
  bool quit = false;
  while (!quit && !g_console_stop.load(std::memory_order_relaxed)) {
    auto now = ConsoleClock::now();
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(
        std::min(next_publish, next_draw) - now);
    pollfd in{STDIN_FILENO, POLLIN, 0};
    const int ready = ::poll(&in, 1, static_cast<int>(std::max<std::int64_t>(0, wait.count())));
    now = ConsoleClock::now();
    if (ready > 0) {
      if ((in.revents & (POLLHUP | POLLERR)) != 0) break;
      std::array<char, 64> keys{};
      const ssize_t n = ::read(STDIN_FILENO, keys.data(), keys.size());
      for (ssize_t i = 0; i < n; ++i) {
        const char c = keys[static_cast<std::size_t>(i)];
        if (c == 'q' || c == 'Q' || c == '\x03' || c == '\x04') {  // Ctrl-C, Ctrl-D
          quit = true;
          break;
        }
        panel.key(console_key(c), now);
      }
    }
    std::array<ipc::RtStatus, 8> statuses;
    for (std::size_t k = reader.take(statuses); k > 0; k = reader.take(statuses)) {
      seen.status = statuses[k - 1];
      status_arrival = now;
    }
    if (now >= next_publish) {
      writer.write(panel.sample(now));
      next_publish += publish_period;
      if (next_publish <= now) next_publish = now + publish_period;  // a stall: no catch-up
    }
    if (now >= next_draw) {
      seen.age = std::chrono::duration_cast<std::chrono::milliseconds>(now - status_arrival);
      TerminalSession::draw(render_console(seen, panel, now, stale_after, heading));
      next_draw = now + 100ms;
    }
  }
  writer.write(panel.final_sample());
  // Reliable: give the sample time to reach the controller before the writer goes away.
  std::this_thread::sleep_for(100ms);
  return 0;
}

}  // namespace

void add_console_command(CLI::App& app, std::function<int()>& run) {
  auto a = std::make_shared<ConsoleArgs>();
  auto* console = app.add_subcommand(
      "console",
      "The operator console on this terminal (works over ssh -t): shows the controller's\n"
      "status (state, stop causes, why a recovery was refused, drives, label, assistance, DC,\n"
      "loop latency) and publishes the operator input: hold SPACE for the deadman (read from\n"
      "the keyboard's auto-repeat, see docs/cli.md), e = E-stop, u = release the E-stop,\n"
      "r = recovery request (then hold SPACE), g = gripper, q = quit (deadman released)");
  console->add_option("--config", a->config,
                      "configuration file (YAML); default: $TELEASSIST_CONFIG");
  console
      ->add_option("--deadman-first-window-ms", a->first_repeat_window_ms,
                   "how long the first press of SPACE holds the deadman: longer than the "
                   "keyboard's auto-repeat delay")
      ->capture_default_str();
  console
      ->add_option("--deadman-repeat-window-ms", a->repeat_window_ms,
                   "how long each auto-repeat holds it: the release is noticed this long after "
                   "SPACE is let go")
      ->capture_default_str();
  console
      ->add_option("--publish-rate-hz", a->publish_rate_hz,
                   "OperatorInput samples per second (each refreshes the controller's lease); "
                   "at least 5 per safety.operator_input_lease_s")
      ->capture_default_str();
  console->callback([&run, a] { run = [a] { return run_console(*a); }; });
}

}  // namespace teleassist::app
