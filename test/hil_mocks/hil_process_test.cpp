// The real teleassist-hil binary as a second process: it hosts the simulated nodes on `shm:`
// buses, this process runs the drivers (Jr3Sensor, Cia402Drive, SyncProducer) on the same
// buses at 1 kHz for a few thousand cycles; a fault scheduled in the child (--inject) is
// detected here; the child's candump logs decode with `teleassist can decode` (every line, no
// MALFORMED in a clean run) and are accepted by can-utils' log2asc; bad arguments exit 2.
// Nothing here asserts on absolute timing: the start-up and fault windows are seconds wide.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "hil_controller.hpp"
#include "hil_process_fixture.hpp"
#include "teleassist/drivers/shm_can_port.hpp"
#include "teleassist/ipc/dds.hpp"

namespace teleassist::hil_mocks {
namespace {

using test::lines_of;
using test::Result;
using test::slurp;
namespace fs = std::filesystem;

class HilProcess : public test::HilProcessFixture {
 protected:
  void SetUp() override { prepare("hil", "hil.yaml"); }
};

// Real-time 1 kHz cycles of the controller until `done` or `max_cycles`; returns the cycles run
// or -1.
int run_cycles(test::HilController& ctl, const std::function<bool()>& done, int max_cycles) {
  timespec next{};
  ::clock_gettime(CLOCK_MONOTONIC, &next);
  for (int i = 1; i <= max_cycles; ++i) {
    const std::int64_t now = drivers::monotonic_now_ns();
    ctl.cycle(now, [&] { ctl.drive_step([](std::size_t) { return 0.01; }); });
    if (done()) return i;
    next.tv_nsec += 1'000'000;
    if (next.tv_nsec >= 1'000'000'000) {
      next.tv_nsec -= 1'000'000'000;
      ++next.tv_sec;
    }
    ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
  return -1;
}

TEST_F(HilProcess, DriversTalkToTheHilProcessAndSeeItsInjectedFault) {
  const auto cfg = config::load_configuration(config_);
  spawn_hil({"--duration", "60", "--seed", "3", "--inject", "drive-fault:master@3", "--candump",
             (dir_ / "cap").string(), "--verbose"});
  test::HilController ctl(cfg, drivers::monotonic_can_clock());
  ASSERT_GT(run_cycles(
                ctl, [&] { return ctl.all_running(); }, 20000),
            0)
      << "JR3 " << drivers::to_string(ctl.jr3[0]->state()) << ", drive "
      << drivers::to_string(ctl.drives[0]->status().phase)
      << "; child stderr: " << slurp(dir_ / "hil.err");
  const auto pairs0 = ctl.jr3[0]->status().counters.pairs;
  const auto tpdo0 = ctl.drives[1]->status().counters.tpdo1;
  // Cyclic exchange until the fault scheduled at t = 3 s in the child arrives (a few thousand
  // cycles), then a little more.
  auto& d = *ctl.drives[0];
  const int n = run_cycles(
      ctl, [&] { return d.status().fault && d.status().emcy; }, 30000);
  ASSERT_GT(n, 0) << "the injected drive fault was not seen";
  EXPECT_EQ(d.status().last_emcy.error_code, 0x2310);
  EXPECT_FALSE(d.status().live);
  ASSERT_GT(run_cycles(
                ctl, [] { return false; }, 500),
            -2);
  EXPECT_GT(ctl.jr3[0]->status().counters.pairs - pairs0, 1000U);
  EXPECT_GT(ctl.drives[1]->status().counters.tpdo1 - tpdo0, 1000U);
  EXPECT_FALSE(ctl.drives[1]->status().fault) << "the slave's drive was not faulted";
  EXPECT_EQ(ctl.drives[0]->status().counters.malformed, 0U);

  ::kill(child_, SIGTERM);
  EXPECT_EQ(wait_child(), 0) << slurp(dir_ / "hil.err");
  EXPECT_NE(slurp(dir_ / "hil.out").find("t=1s master rx="), std::string::npos);
  // This process is still attached: the child left the segments in place.
  EXPECT_TRUE(fs::exists("/dev/shm/" + prefix_ + "-0"));

  // The capture: every line decoded, the fault's EMCY in it, nothing malformed.
  EXPECT_GT(lines_of(slurp(dir_ / "cap" / "slave.log")).size(), 3000U) << "every bus recorded";
  const fs::path log = dir_ / "cap" / "master.log";
  const auto log_lines = lines_of(slurp(log));
  ASSERT_GT(log_lines.size(), 3000U);
  const Result r = run(std::string(TELEASSIST_CLI) + " can decode --config " + config_.string() +
                       " --log " + log.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto decoded = lines_of(r.out);
  EXPECT_EQ(decoded.size(), log_lines.size());
  EXPECT_EQ(r.out.find("MALFORMED"), std::string::npos);
  EXPECT_EQ(r.out.find("UNKNOWN"), std::string::npos);
  EXPECT_NE(r.out.find("EMCY node 1: 0x2310"), std::string::npos);
  EXPECT_NE(r.out.find("JR3 node 16 FORCES"), std::string::npos);
  EXPECT_NE(r.out.find("JR3 node 16 ACK ready full scales"), std::string::npos);
  EXPECT_NE(r.out.find("TPDO1 node 1: statusword="), std::string::npos);
  // Full scales learned from the ACKs: forces in newtons, not raw counts.
  EXPECT_NE(r.out.find(" N fy="), std::string::npos);

  const Result asc = run("log2asc -I " + log.string() + " master");
  EXPECT_EQ(asc.exit_code, 0) << asc.err;
  EXPECT_GT(lines_of(asc.out).size(), log_lines.size() / 2);
}

TEST_F(HilProcess, AloneItRunsForItsDurationAndRemovesItsSegments) {
  spawn_hil({"--duration", "0.5"});
  EXPECT_EQ(wait_child(), 0) << slurp(dir_ / "hil.err");
  EXPECT_FALSE(fs::exists("/dev/shm/" + prefix_ + "-0"));
  EXPECT_FALSE(fs::exists("/dev/shm/" + prefix_ + "-1"));
  EXPECT_EQ(slurp(dir_ / "hil.out"), "") << "quiet when not on a terminal";
}

TEST_F(HilProcess, KeepShmLeavesTheSegments) {
  spawn_hil({"--duration", "0.2", "--keep-shm"});
  EXPECT_EQ(wait_child(), 0) << slurp(dir_ / "hil.err");
  EXPECT_TRUE(fs::exists("/dev/shm/" + prefix_ + "-0"));
}

TEST_F(HilProcess, SigintEndsTheRunCleanly) {
  spawn_hil({"--verbose"});
  test::HilController ctl(config::load_configuration(config_), drivers::monotonic_can_clock());
  ASSERT_GT(
      run_cycles(
          ctl, [&] { return ctl.drives[0]->status().phase == drivers::DrivePhase::operational; },
          20000),
      0);
  ::kill(child_, SIGINT);
  EXPECT_EQ(wait_child(), 0);
  EXPECT_NE(slurp(dir_ / "hil.out").find("teleassist-hil: "), std::string::npos);
}

class HilScenarioProcess : public test::HilProcessFixture {
 protected:
  // The 1-DOF scenario shortened to one phase, so that --until-finished ends the run soon —
  // about 2 s, so that the once-a-second --verbose status line is printed while it runs.
  void SetUp() override {
    prepare("hilsc", "hil.yaml",
            {{"phases: 8", "phases: 1"},
             {"start_delay_s: 1.0", "start_delay_s: 0.3"},
             {"end_rest_s: 1.0", "end_rest_s: 0.2"},
             {"settle_s: 0.8", "settle_s: 0.2"},
             {"transportation_s: [1.5, 2.5]", "transportation_s: [1.5, 1.6]"},
             {"positioning_s: [2.5, 4.0]", "positioning_s: [1.5, 1.6]"},
             // A domain of its own, so that other DDS tests on this host do not cross-talk.
             {"domain_id: 0", "domain_id: " + std::to_string(100 + ::getpid() % 100)}});
  }
};

TEST_F(HilScenarioProcess, PublishesTheOperatorInputOverDds) {
  const auto cfg = config::load_configuration(config_);
  ipc::dds::Domain domain(static_cast<std::uint32_t>(cfg.ipc.dds.domain_id), cfg.ipc.dds.profile);
  ipc::dds::Participant participant(domain);
  std::mutex mutex;
  std::vector<ipc::OperatorInput> received;
  // In the simulator's partition, as a controller configured for it subscribes.
  ipc::dds::Subscription<ipc::OperatorInput> sub(
      participant,
      [&](const ipc::OperatorInput& m) {
        const std::lock_guard lock(mutex);
        received.push_back(m);
      },
      ipc::dds::WriterFilter{std::string(ipc::dds::kHilWriterIdentity), {}});
  spawn_hil({"--duration", "60", "--until-finished", "--operator", "gentle"});
  EXPECT_EQ(wait_child(), 0) << slurp(dir_ / "hil.err");
  const std::lock_guard lock(mutex);
  ASSERT_FALSE(received.empty());
  // Deadman held and gripper closed throughout (1-DOF: the object is held); the ground truth
  // of the single phase arrives (published on change, so none is lost to the 100 ms period).
  bool saw_phase = false;
  for (const auto& m : received) {
    EXPECT_EQ(m.deadman_pressed, 1);
    EXPECT_EQ(m.gripper_closed, 1);
    saw_phase = saw_phase || m.ground_truth_task != ipc::kNoLabel;
  }
  EXPECT_TRUE(saw_phase);
}

TEST_F(HilScenarioProcess, RunsTheScenarioPlantUntilFinishedAndPrintsThePhase) {
  spawn_hil({"--duration", "60", "--until-finished", "--operator", "firm", "--verbose"});
  EXPECT_EQ(wait_child(), 0) << slurp(dir_ / "hil.err");
  const std::string out = slurp(dir_ / "hil.out");
  EXPECT_NE(out.find("| phase "), std::string::npos) << out;
  EXPECT_NE(out.find("truth="), std::string::npos) << out;
  EXPECT_NE(out.find("teleassist-hil: scenario sliding_object_1dof, finished (operator firm), "
                     "last phase 0/1"),
            std::string::npos)
      << out;
}

TEST_F(HilScenarioProcess, PushOptionsSelectTheScriptedPlant) {
  spawn_hil({"--duration", "1.5", "--push-amplitude", "0", "--verbose"});
  EXPECT_EQ(wait_child(), 0) << slurp(dir_ / "hil.err");
  const std::string out = slurp(dir_ / "hil.out");
  EXPECT_EQ(out.find("scenario"), std::string::npos) << out;
  EXPECT_NE(out.find("teleassist-hil: "), std::string::npos) << out;
}

TEST_F(HilProcess, BadArgumentsExitTwoNamingTheProblem) {
  const std::string hil = TELEASSIST_HIL;
  struct Case {
    std::string args;
    std::string message;
  };
  std::ofstream(dir_ / "file") << "x";
  const std::vector<Case> cases{
      {"--config " + (dir_ / "missing.yaml").string(), "missing.yaml"},
      {"", "--config is required"},
      {"--config " + config_.string() + " --duration -1", "--duration: expected seconds ≥ 0"},
      {"--config " + config_.string() + " --duration abc", "--duration"},
      {"--config " + config_.string() + " --candump " + (dir_ / "file").string(),
       "--candump: expected a writable directory"},
      {"--config " + config_.string() + " --candump /proc/teleassist", "--candump"},
      {"--config " + config_.string() + " --inject melt@1", "--inject: expected a fault kind"},
      {"--config " + config_.string() + " --inject bus-off:nope@1", "--inject: expected a bus of"},
      {"--config " + config_.string() + " --push-amplitude -3", "push_amplitude_n"},
      {"--config " + config_.string() + " --plant bogus",
       "--plant: expected scripted or scenario, got 'bogus'"},
      {"--config " + config_.string() + " --operator sleepy",
       "operator profile 'sleepy' is not in simulation.operator.profiles (nominal, firm, "
       "gentle)"},
      {"--config " + config_.string() + " --plant scripted --operator firm",
       "--operator, --until-finished and --loop need the scenario plant"},
      {"--config " + config_.string() + " --push-amplitude 0 --until-finished",
       "--operator, --until-finished and --loop need the scenario plant"},
      {"--config " + config_.string() + " --plant scripted --loop",
       "--operator, --until-finished and --loop need the scenario plant"},
      {"--config " + config_.string() + " --loop --until-finished",
       "--loop and --until-finished exclude each other"},
      {"--config " + config_.string() + " --plant scripted --inject recover@1",
       "--inject recover@T: needs the scenario plant"},
      {"--config " + config_.string() + " --inject recover:master@1",
       "--inject recover:master: expected no bus"},
  };
  for (const auto& c : cases) {
    const Result r = run(hil + " " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
  }
  const Result help = run(hil + " --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--candump"), std::string::npos);
}

}  // namespace
}  // namespace teleassist::hil_mocks
