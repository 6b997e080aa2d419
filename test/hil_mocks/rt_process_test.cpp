// The real teleassist-rt against the real teleassist-hil on shm: buses of this test only: the
// controller process configures and enables the simulated drives, runs its cycle for a few
// seconds and writes its statistics (no allocation in the RT thread after start); bad arguments
// exit 2. Bounds are loose: the machine is shared, timing is not what is tested here.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/ptrace.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "hil_process_fixture.hpp"
#include "teleassist/drivers/shm_can_port.hpp"
#include "teleassist/ipc/recording.hpp"

namespace teleassist::hil_mocks {
namespace {

using test::replace_all;
using test::Result;
using test::slurp;
namespace fs = std::filesystem;
using test::json_value;

class RtProcess : public test::HilProcessFixture {
 protected:
  void SetUp() override {
    stream_ = "/ta-rt-" + std::to_string(::getpid()) + "-events";
    prepare_rt(1000);
  }
  // The test's config, with `max_overruns` as safety.max_consecutive_overruns.
  void prepare_rt(int max_overruns) {
    prepare("rt", "rt.yaml",
            {// No operator station in this test: the deadman must not be required to enable the
             // drives.
             {"require_deadman: true", "require_deadman: false"},
             // teleassist-hil runs no plant here (a force profile only), so no ground friction
             // holds the 1-DOF file's undamped 3 kg admittance: the JR3's residual zero offset
             // (a few counts, ≈ 0.06 N, after ZERO_OFFS) would drift it into the workspace
             // stop within about 7 s. Rendered damping stands in for the plant's friction.
             {"damping_ns_per_m: 0.0", "damping_ns_per_m: 300.0"},
             {"stale_sensor_cycles: 10", "stale_sensor_cycles: 500"},
             {"stale_drive_cycles: 10", "stale_drive_cycles: 500"},
             {"max_consecutive_overruns: 10",
              "max_consecutive_overruns: " + std::to_string(max_overruns)},
             {"name: /teleassist-events", "name: " + stream_}});
  }
  void TearDown() override {
    test::HilProcessFixture::TearDown();
    ::shm_unlink(stream_.c_str());
  }
  // Runs teleassist-rt with `args`.
  [[nodiscard]] Result run_rt(const std::string& args) const {
    return run(std::string(TELEASSIST_RT) + " " + args);
  }

  std::string stream_;
};

TEST_F(RtProcess, RunsAgainstTheHilProcessEnablesTheDrivesAndWritesStatistics) {
  // No operator push: nothing may move, so any safe stop would be a wiring fault (a stale
  // sensor or drive, a bus-off, a non-finite value).
  spawn_hil({"--duration", "12", "--push-amplitude", "0"});
  const fs::path stats = dir_ / "stats.json";
  const fs::path recording = dir_ / "rt.csv";
  const Result r = run_rt("--config " + config_.string() + " --rt-policy warn --duration 3 " +
                          "--stats-json " + stats.string() + " --record " + recording.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Nothing moved: the master stays within 5 mm of home. Before the fixture rendered damping
  // (SetUp), the JR3's residual zero offset (≈ 0.06 N after ZERO_OFFS) accelerated the
  // undamped 3 kg mass by 9 cm in these 3 s, and in 7 s to the workspace stop.
  double max_offset_m = 0.0;
  for (const auto& row : ipc::read_recording(recording)) {
    max_offset_m = std::max(max_offset_m, std::abs(row.master_position_m[0]));
  }
  EXPECT_LT(max_offset_m, 0.005);
  ASSERT_TRUE(fs::exists(stats)) << r.err;
  const std::string json = slurp(stats);

  const auto cycles = json_value(json, "cycles");
  ASSERT_TRUE(cycles) << json;
  // 3 s at 1 kHz; loose: missed periods on a loaded machine are skipped, not caught up.
  EXPECT_GT(std::stoull(*cycles), 1000U) << json;
  EXPECT_LE(std::stoull(*cycles), 3100U) << json;
  EXPECT_TRUE(json_value(json, "overruns")) << json;
  EXPECT_EQ(json_value(json, "allocations_after_start"), "0") << json;
  EXPECT_EQ(json_value(json, "drives"), "2") << json;
  EXPECT_EQ(json_value(json, "drives_enabled"), "2") << r.err << json;
  EXPECT_EQ(json_value(json, "cycle_started"), "true") << json;
  EXPECT_EQ(json_value(json, "faults"), "0") << json;
  EXPECT_EQ(json_value(json, "safe_stop_cycles"), "0") << json;
  EXPECT_EQ(json_value(json, "safe_stop_cause"), "\"none\"") << json;
  for (const char* key : {"labels_received", "labels_rejected", "events_sent", "events_dropped",
                          "faults", "telemetry_records"}) {
    EXPECT_TRUE(json_value(json, key)) << key << '\n' << json;
  }
  // The recorder drained one telemetry record per cycle the control cycle ran.
  EXPECT_GT(std::stoull(*json_value(json, "telemetry_records")), 0U) << json;
  EXPECT_EQ(json_value(json, "telemetry_dropped"), "0") << json;

  ::kill(child_, SIGTERM);
  EXPECT_EQ(wait_child(), 0);
}

// Issue 16 item 1: `teleassist-hil --inject jr3-frozen@5` (the JR3s repeat their last pair with
// the same counter) ends in a stale-sensor stop of the RT process that began after the freeze
// (stale_sensor_cycles is 500 here for the shared machine; the cycle-exact bound is
// Jr3FrozenHil.LockstepStopsWithinStaleSensorCyclesOfTheInjection).
TEST_F(RtProcess, AnInjectedJr3FreezeEndsInAStaleSensorStop) {
  spawn_hil({"--duration", "20", "--push-amplitude", "0", "--inject", "jr3-frozen@5"});
  const fs::path stats = dir_ / "stats.json";
  const Result r = run_rt("--config " + config_.string() + " --rt-policy warn --duration 9 " +
                          "--stats-json " + stats.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string json = slurp(stats);
  EXPECT_EQ(json_value(json, "cycle_started"), "true") << json;
  EXPECT_EQ(json_value(json, "safe_stop_cause"), "\"stale_sensor\"") << json;
  const auto cycles = json_value(json, "cycles");
  const auto stopped = json_value(json, "safe_stop_cycles");
  ASSERT_TRUE(cycles && stopped) << json;
  EXPECT_GT(std::stoull(*stopped), 0U) << json;
  // Running for seconds before the stop: it came with the freeze, not at start-up.
  EXPECT_GT(std::stoull(*cycles) - std::stoull(*stopped), 2000U) << json;
  // The journal says why (issue 17 item 5): logged by the main thread, not the RT thread.
  EXPECT_NE(r.err.find("safe stop latched at cycle"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("first cause stale_sensor"), std::string::npos) << r.err;
  EXPECT_NE(json.find("\"stop_causes_seen\": \""), std::string::npos) << json;
  ::kill(child_, SIGTERM);
  EXPECT_EQ(wait_child(), 0);
}

TEST_F(RtProcess, SigtermStopsTheControllerWithExitZero) {
  spawn_hil({"--duration", "12"});
  const fs::path stats = dir_ / "stats.json";
  // The shell's `timeout` delivers SIGTERM after 2 s; teleassist-rt then safe-stops and exits 0.
  const std::string cmd = "timeout --preserve-status -s TERM 2 " + std::string(TELEASSIST_RT) +
                          " --config " + config_.string() + " --rt-policy warn --stats-json " +
                          stats.string() + " >" + (dir_ / "rt.out").string() + " 2>" +
                          (dir_ / "rt.err").string();
  const int status = std::system(cmd.c_str());  // NOLINT(concurrency-mt-unsafe)
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << slurp(dir_ / "rt.err");
  const auto cycles = json_value(slurp(stats), "cycles");
  ASSERT_TRUE(cycles);
  EXPECT_GT(std::stoull(*cycles), 100U);
}

// Drives and JR3s absent (no teleassist-hil): before, the start-up hold waited for ever and a
// SIGTERM ended it with exit 0 and 0/2 drives. Now safety.startup_timeout_s ends it with exit 1
// naming every missing node.
TEST_F(RtProcess, MissingNodesEndTheStartUpWithExitOneNamingThem) {
  std::string text = slurp(config_);
  text = replace_all(text, "  fault_reset_timeout_s: 0.5\n",
                     "  fault_reset_timeout_s: 0.5\n  startup_timeout_s: 2\n");
  std::ofstream(config_) << text;
  const fs::path stats = dir_ / "stats.json";
  const Result r = run_rt("--config " + config_.string() + " --rt-policy warn --duration 30 " +
                          "--stats-json " + stats.string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("start-up timeout: after 2 s (safety.startup_timeout_s)"), std::string::npos)
      << r.err;
  for (const char* node : {"master joint 0 drive (bus", "slave joint 0 drive (bus",
                           "master JR3 (bus", "slave JR3 (bus"}) {
    EXPECT_NE(r.err.find(node), std::string::npos) << node << '\n' << r.err;
  }
  const std::string json = slurp(stats);
  EXPECT_EQ(json_value(json, "cycle_started"), "false") << json;
  EXPECT_EQ(json_value(json, "final"), "true") << json;
}

// The statistics file is there while the controller runs (a crash leaves a recent one) and
// names the process that wrote it.
TEST_F(RtProcess, TheStatisticsFileIsWrittenWhileRunningWithThePid) {
  spawn_hil({"--duration", "20", "--push-amplitude", "0"});
  const fs::path stats = dir_ / "stats.json";
  const pid_t rt = spawn("rt", {TELEASSIST_RT, "--config", config_.string(), "--rt-policy", "warn",
                                "--duration", "15", "--stats-json", stats.string()});
  ASSERT_GT(rt, 0);
  std::string json;
  for (int i = 0; i < 200 && json_value(json, "cycle_started") != "true"; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    json = slurp(stats);
  }
  EXPECT_EQ(json_value(json, "pid"), std::to_string(rt)) << json;
  EXPECT_EQ(json_value(json, "final"), "false") << json;
  EXPECT_EQ(json_value(json, "cycle_started"), "true") << json;
  ::kill(rt, SIGTERM);
  EXPECT_EQ(wait_for(rt), 0) << slurp(dir_ / "rt.err");
  EXPECT_EQ(json_value(slurp(stats), "final"), "true");
}

// Under systemd (Type=notify, WatchdogSec=): READY=1 once the loop runs, WATCHDOG=1 at half the
// interval while the cycle counter advances, STOPPING=1 at the end — over the NOTIFY_SOCKET
// datagram protocol, here a socket of this test.
// A fake systemd: the NOTIFY_SOCKET datagram socket teleassist-rt reports to (sd_notify(3)),
// with each message's arrival time.
class NotifySocket {
 public:
  using Clock = std::chrono::steady_clock;
  struct Message {
    std::string text;
    Clock::time_point at;
  };
  explicit NotifySocket(const fs::path& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    bound_ =
        fd_ >= 0 && ::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0;
  }
  ~NotifySocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  [[nodiscard]] bool bound() const noexcept { return bound_; }
  // Spawns teleassist-rt with NOTIFY_SOCKET and WATCHDOG_USEC set for it only.
  template <class Spawn>
  pid_t spawn_watched(const char* watchdog_usec, Spawn spawn) {
    ::setenv("NOTIFY_SOCKET", path_.c_str(), 1);  // NOLINT(concurrency-mt-unsafe)
    ::setenv("WATCHDOG_USEC", watchdog_usec, 1);  // NOLINT(concurrency-mt-unsafe)
    const pid_t pid = spawn();
    ::unsetenv("NOTIFY_SOCKET");  // NOLINT(concurrency-mt-unsafe)
    ::unsetenv("WATCHDOG_USEC");  // NOLINT(concurrency-mt-unsafe)
    return pid;
  }
  // Collects messages until `done()` or STOPPING=1 or `timeout`.
  template <class Done>
  void collect(Clock::duration timeout, Done done) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline && !done() &&
           (messages.empty() || messages.back().text != "STOPPING=1")) {
      char buffer[256];
      const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
      if (n > 0) {
        messages.push_back({std::string(buffer, static_cast<std::size_t>(n)), Clock::now()});
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
  }
  void collect(Clock::duration timeout) {
    collect(timeout, [] { return false; });
  }
  [[nodiscard]] std::ptrdiff_t pets(Clock::time_point from, Clock::time_point to) const {
    return std::count_if(messages.begin(), messages.end(), [&](const Message& m) {
      return m.text == "WATCHDOG=1" && m.at >= from && m.at < to;
    });
  }
  std::vector<Message> messages;

 private:
  fs::path path_;
  int fd_ = -1;
  bool bound_ = false;
};

TEST_F(RtProcess, TellsSystemdReadyAndPetsTheWatchdogWhileTheLoopRuns) {
  NotifySocket systemd(dir_ / "notify.sock");
  ASSERT_TRUE(systemd.bound());
  spawn_hil({"--duration", "20", "--push-amplitude", "0"});
  const pid_t rt = systemd.spawn_watched("200000", [&] {
    return spawn("rt", {TELEASSIST_RT, "--config", config_.string(), "--rt-policy", "warn",
                        "--duration", "3"});
  });
  ASSERT_GT(rt, 0);
  systemd.collect(std::chrono::seconds(30));
  EXPECT_EQ(wait_for(rt), 0) << slurp(dir_ / "rt.err");
  ASSERT_FALSE(systemd.messages.empty());
  EXPECT_EQ(systemd.messages.front().text, "READY=1");
  EXPECT_EQ(systemd.messages.back().text, "STOPPING=1");
  const auto pets =
      systemd.pets(NotifySocket::Clock::time_point::min(), NotifySocket::Clock::time_point::max());
  // 3 s at one pet per 100 ms: reported; at least a few (the machine is shared).
  std::printf("watchdog pets in 3 s at WATCHDOG_USEC=200000: %td\n", pets);
  EXPECT_GE(pets, 5);
}

// The RT thread alone stalls (ptrace-stopped: the rest of the process, with the thread that
// pets, runs on): the cycle counter stands still, so the pets stop, and systemd's WatchdogSec=
// would run out; they resume when the loop does. A pet that ignored the counter (a timer only)
// would go on petting through the stall.
TEST_F(RtProcess, AStalledRtLoopStopsTheWatchdogPets) {
  using Clock = NotifySocket::Clock;
  NotifySocket systemd(dir_ / "notify.sock");
  ASSERT_TRUE(systemd.bound());
  spawn_hil({"--duration", "30", "--push-amplitude", "0"});
  const pid_t rt = systemd.spawn_watched("200000", [&] {
    return spawn("rt", {TELEASSIST_RT, "--config", config_.string(), "--rt-policy", "warn",
                        "--duration", "8"});
  });
  ASSERT_GT(rt, 0);
  systemd.collect(std::chrono::seconds(40), [&] {
    return systemd.pets(Clock::time_point::min(), Clock::time_point::max()) >= 5;
  });
  ASSERT_GE(systemd.pets(Clock::time_point::min(), Clock::time_point::max()), 5)
      << slurp(dir_ / "rt.err");
  const std::optional<pid_t> loop = test::thread_named(rt, "rt-loop");
  ASSERT_TRUE(loop) << "no thread named rt-loop in teleassist-rt";
  // Stop that thread only (PTRACE_INTERRUPT stops one tracee; a signal would stop them all).
  ASSERT_EQ(::ptrace(PTRACE_SEIZE, *loop, nullptr, nullptr), 0)
      << std::error_code(errno, std::generic_category()).message();
  ASSERT_EQ(::ptrace(PTRACE_INTERRUPT, *loop, nullptr, nullptr), 0)
      << std::error_code(errno, std::generic_category()).message();
  int status = 0;
  ASSERT_EQ(::waitpid(*loop, &status, __WALL), *loop);
  const auto stalled_at = Clock::now();
  systemd.collect(std::chrono::milliseconds(1500));
  const auto resumed_at = Clock::now();
  ASSERT_EQ(::ptrace(PTRACE_DETACH, *loop, nullptr, nullptr), 0)
      << std::error_code(errno, std::generic_category()).message();
  systemd.collect(std::chrono::seconds(30));
  EXPECT_EQ(wait_for(rt), 0) << slurp(dir_ / "rt.err");
  // A pet already sent when the thread stopped may arrive just after: 150 ms of margin, the
  // stall lasts 1.5 s (with a timer-only pet: ~13 pets in that window). At most one pet may
  // still fall inside: the one for the cycles run just before the stop, due up to 110 ms after
  // it (half the interval plus a 10 ms poll), which a loaded machine (this VM stalls for 100 ms
  // when busy, see cyclictest) delivers past the margin; in one run of 23 process tests at -j3
  // it did.
  const auto during = systemd.pets(stalled_at + std::chrono::milliseconds(150), resumed_at);
  const auto after = systemd.pets(resumed_at, Clock::time_point::max());
  std::printf("watchdog pets: during the 1.5 s stall of the RT loop %td, after it %td\n", during,
              after);
  EXPECT_LE(during, 1);
  EXPECT_GE(after, 1);
  EXPECT_EQ(systemd.messages.back().text, "STOPPING=1");
}

TEST_F(RtProcess, BadArgumentsExitTwoNamingTheProblem) {
  const Result missing = run_rt("--config " + (dir_ / "missing.yaml").string() + " --duration 1");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("missing.yaml"), std::string::npos) << missing.err;

  const Result policy = run_rt("--config " + config_.string() + " --rt-policy sometimes");
  EXPECT_EQ(policy.exit_code, 2);
  EXPECT_NE(policy.err.find("--rt-policy"), std::string::npos) << policy.err;

  const Result duration = run_rt("--config " + config_.string() + " --duration -1");
  EXPECT_EQ(duration.exit_code, 2);
  EXPECT_NE(duration.err.find("--duration"), std::string::npos) << duration.err;

  const Result record = run_rt("--config " + config_.string() + " --duration 1 --record " +
                               (dir_ / "no" / "rt.csv").string());
  EXPECT_EQ(record.exit_code, 2);
  EXPECT_NE(record.err.find("--record: cannot write"), std::string::npos) << record.err;
  EXPECT_NE(record.err.find("no/rt.csv.part"), std::string::npos) << record.err;

  const Result no_config = run_rt("--duration 1");
  EXPECT_EQ(no_config.exit_code, 2);
  EXPECT_NE(no_config.err.find("--config"), std::string::npos) << no_config.err;

  const std::string bad_yaml =
      replace_all(slurp(config_), "sample_rate_hz: 1000", "sample_rate_hz: -5");
  std::ofstream(dir_ / "bad.yaml") << bad_yaml;
  const Result bad = run_rt("--config " + (dir_ / "bad.yaml").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("sample_rate_hz"), std::string::npos) << bad.err;
}

TEST_F(RtProcess, EnforceRefusesAFailedRtSetupStepWithExitOneNamingIt) {
  // CPU 4095 exists on no test machine: the cpu_affinity step fails whatever the privileges.
  std::string text = slurp(config_);
  const std::size_t runtime = text.find("\nruntime:");
  ASSERT_NE(runtime, std::string::npos);
  const std::size_t affinity = text.find("  cpu_affinity: []", runtime);
  ASSERT_NE(affinity, std::string::npos);
  text.replace(affinity, std::string("  cpu_affinity: []").size(), "  cpu_affinity: [4095]");
  std::ofstream(dir_ / "pinned.yaml") << text;
  const Result enforce =
      run_rt("--config " + (dir_ / "pinned.yaml").string() + " --rt-policy enforce --duration 1");
  EXPECT_EQ(enforce.exit_code, 1) << enforce.err;
  EXPECT_NE(enforce.err.find("cpu_affinity"), std::string::npos) << enforce.err;
}

// Issue 17: --rt-policy enforce ran to exit 0 on a kernel without PREEMPT_RT. It runs the kernel
// checks of `teleassist preflight` (rt_core/system_checks.hpp) and refuses, naming the check and
// its fix, before any bus or DDS entity is created.
TEST_F(RtProcess, EnforceRefusesAKernelWithoutPreemptRtNamingTheFix) {
  if (slurp("/sys/kernel/realtime").rfind('1', 0) == 0) {
    GTEST_SKIP() << "this machine runs a PREEMPT_RT kernel";
  }
  const Result enforce =
      run_rt("--config " + config_.string() + " --rt-policy enforce --duration 1");
  EXPECT_EQ(enforce.exit_code, 1) << enforce.err;
  EXPECT_NE(enforce.err.find("[FAIL] kernel.preempt_rt: this kernel is not PREEMPT_RT"),
            std::string::npos)
      << enforce.err;
  EXPECT_NE(enforce.err.find("fix: boot a PREEMPT_RT kernel"), std::string::npos) << enforce.err;
  // warn runs on the same kernel (the other process tests).
}

// A stall of the whole RT process (`kill -STOP` for 300 ms, as a debugger, an SMI storm or a
// swapped-out page would do): one late cycle, but 300 missed periods. With a limit of 100
// missed periods the overrun stop must latch (before, the stall counted as one overrun and the
// run ended with safe_stop_cause none).
TEST_F(RtProcess, AStallOfTheRtProcessLatchesTheOverrunStop) {
  prepare_rt(100);
  spawn_hil({"--duration", "20", "--push-amplitude", "0"});
  const fs::path stats = dir_ / "stats.json";
  const pid_t rt = spawn("rt", {TELEASSIST_RT, "--config", config_.string(), "--rt-policy", "warn",
                                "--duration", "8", "--stats-json", stats.string()});
  ASSERT_GT(rt, 0);
  std::this_thread::sleep_for(std::chrono::seconds(5));  // set-up and start-up hold are over
  ::kill(rt, SIGSTOP);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(rt, SIGCONT);
  ASSERT_EQ(wait_for(rt), 0) << slurp(dir_ / "rt.err");
  const std::string json = slurp(stats);
  EXPECT_EQ(json_value(json, "cycle_started"), "true") << json;
  // The stall latched the overrun stop (before the fix: `none` and 0 limit events). The
  // `workspace` first cause seen here in some runs was the undamped mass drifting on the JR3's
  // residual offset (see SetUp), not the stall.
  EXPECT_EQ(json_value(json, "safe_stop_cause"), "\"overruns\"") << json;
  EXPECT_GE(test::json_count(json, "overrun_limit_events"), 1U) << json;
}

// A peer truncates the event-stream segment (to 0 bytes: the controller's heartbeat write then
// faults every cycle) after garbling its header, while teleassist-rt runs. Before, the RT
// process died of SIGBUS with the drives enabled; now it runs on without its stream, records
// the fault and ends normally.
TEST_F(RtProcess, ATruncatedEventStreamLeavesTheControllerRunning) {
  spawn_hil({"--duration", "20", "--push-amplitude", "0"});
  const fs::path stats = dir_ / "stats.json";
  const pid_t rt = spawn("rt", {TELEASSIST_RT, "--config", config_.string(), "--rt-policy", "warn",
                                "--duration", "7", "--stats-json", stats.string()});
  ASSERT_GT(rt, 0);
  std::this_thread::sleep_for(std::chrono::seconds(4));
  const int fd = ::shm_open(stream_.c_str(), O_RDWR, 0);
  ASSERT_GE(fd, 0) << "the segment " << stream_ << " is not there";
  {
    void* map = ::mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ASSERT_NE(map, MAP_FAILED);
    auto* bytes = static_cast<unsigned char*>(map);
    for (std::size_t i = 0; i < 128; ++i) bytes[i] = 0xA5;  // magic, sizes, capacities, offsets
    ::munmap(map, 4096);
  }
  ASSERT_EQ(::ftruncate(fd, 0), 0);
  ::close(fd);
  const int status = wait_for(rt);
  ASSERT_EQ(status, 0) << "teleassist-rt ended with " << status << " (−7: SIGBUS)\n"
                       << slurp(dir_ / "rt.err");
  const std::string json = slurp(stats);
  EXPECT_GE(test::json_count(json, "event_stream_faults"), 1U) << json;
  EXPECT_EQ(json_value(json, "cycle_started"), "true") << json;
  EXPECT_EQ(json_value(json, "safe_stop_cause"), "\"none\"") << json;
  EXPECT_NE(slurp(dir_ / "rt.err").find("truncated by another process"), std::string::npos);
}

}  // namespace
}  // namespace teleassist::hil_mocks
