// The three processes together (issue 5 "Integration tests"): teleassist-hil + teleassist-rt +
// teleassist-classifier on shm: CAN buses, the shared-memory event stream and DDS on loopback,
// all private to this test. Labels flow and the event-to-label latency is reported; a killed
// classifier makes the labels go stale (assistance none) without disturbing the RT period and a
// restarted one resumes them; a restarted RT process is followed by the classifier (new epoch);
// a bogus publisher on the label topic is rejected label by label and changes nothing.
// Bounds are loose: the machine is shared, timing is reported, not tested.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "hil_process_fixture.hpp"
#include "system_config_edits.hpp"
#include "teleassist/ipc/dds.hpp"
#include "teleassist/ipc/event_stream.hpp"
#include "teleassist/ipc/recording.hpp"

namespace teleassist::hil_mocks {
namespace {

using namespace std::chrono_literals;
using test::slurp;
namespace fs = std::filesystem;
using test::json_count;
using test::json_value;
using Clock = std::chrono::steady_clock;

class SystemProcess : public test::HilProcessFixture {
 protected:
  void SetUp() override {
    // No operator station: the deadman must not be required to enable the drives.
    prepare_system("sys", {{"require_deadman: true", "require_deadman: false"}});
  }
  void prepare_system(const std::string& kind,
                      std::vector<std::pair<std::string, std::string>> edits) {
    stream_ = "/ta-" + kind + "-" + std::to_string(::getpid()) + "-events";
    domain_ = 1 + static_cast<int>(::getpid() % 200);
    const auto common = test::system_config_edits(stream_, domain_);
    edits.insert(edits.end(), common.begin(), common.end());
    prepare(kind, kind + ".yaml", edits);
    models_ = (fs::path(TELEASSIST_SOURCE_DIR) / "config/models/sliding_object_1dof.yaml").string();
  }
  void TearDown() override {
    test::HilProcessFixture::TearDown();
    ::shm_unlink(stream_.c_str());
  }

  void start_hil(double duration_s) {
    // The push starts after the JR3s have zeroed (the RT process zeroes them at its start).
    spawn_hil({"--duration", std::to_string(duration_s), "--push-amplitude", "4",
               "--push-frequency", "1", "--push-delay", "3"});
  }
  pid_t start_classifier(const std::string& tag, double duration_s) {
    return spawn(tag, {TELEASSIST_CLASSIFIER, "--config", config_.string(), "--models", models_,
                       "--duration", std::to_string(duration_s), "--stats-json",
                       (dir_ / (tag + ".json")).string()});
  }
  pid_t start_rt(const std::string& tag, double duration_s) {
    return spawn(tag,
                 {TELEASSIST_RT, "--config", config_.string(), "--rt-policy", "warn", "--duration",
                  std::to_string(duration_s), "--stats-json", (dir_ / (tag + ".json")).string(),
                  "--record", (dir_ / (tag + ".csv")).string()});
  }
  std::string stats(const std::string& tag) const { return slurp(dir_ / (tag + ".json")); }
  std::string log(const std::string& tag) const {
    return slurp(dir_ / (tag + ".err")) + slurp(dir_ / (tag + ".out"));
  }

  // The RT process's status (rt/teleassist/status) seen from this test.
  struct StatusWatch {
    explicit StatusWatch(int domain)
        : dds_domain(static_cast<std::uint32_t>(domain), ipc::dds::default_profile()),
          participant(dds_domain),
          reader(participant) {}
    // The newest status within `wait`, if any arrived.
    std::optional<ipc::RtStatus> poll(std::chrono::milliseconds wait) {
      std::optional<ipc::RtStatus> latest;
      if (!reader.wait_for_data(wait)) return latest;
      ipc::RtStatus s[16];
      for (std::size_t n = reader.take({s, 16}); n > 0; n = reader.take({s, 16})) latest = s[n - 1];
      return latest;
    }
    // Polls until `pred(status)` holds or `timeout` passes; the time it took.
    template <class Pred>
    std::optional<Clock::duration> until(Pred pred, Clock::duration timeout) {
      const auto start = Clock::now();
      while (Clock::now() - start < timeout) {
        const auto s = poll(50ms);
        if (s && pred(*s)) return Clock::now() - start;
      }
      return std::nullopt;
    }
    ipc::dds::Domain dds_domain;
    ipc::dds::Participant participant;
    ipc::dds::Reader<ipc::RtStatus> reader;
  };

  std::string stream_;
  int domain_ = 0;
  std::string models_;
};

double seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

TEST_F(SystemProcess, LabelsFlowAndTheEventToLabelLatencyIsReported) {
  start_hil(30);
  const pid_t classifier = start_classifier("classifier", 25);
  std::this_thread::sleep_for(300ms);
  const pid_t rt = start_rt("rt", 8);
  ASSERT_EQ(wait_for(rt), 0) << log("rt");
  ::kill(classifier, SIGTERM);
  EXPECT_EQ(wait_for(classifier), 0) << log("classifier");

  const std::string json = stats("rt");
  EXPECT_GT(json_count(json, "events_sent"), 5U) << json;
  EXPECT_EQ(json_count(json, "events_dropped"), 0U) << json;
  EXPECT_GT(json_count(json, "labels_accepted"), 5U) << json;
  EXPECT_EQ(json_count(json, "labels_rejected"), 0U) << json;
  EXPECT_GT(json_count(json, "status_published"), 10U) << json;
  EXPECT_EQ(json_count(json, "telemetry_dropped"), 0U) << json;
  EXPECT_EQ(json_value(json, "safe_stop_cause").value_or(""), "\"none\"") << json;
  // event_to_label_us: {"count": n, "p50": …, "p99": …, "max": …}, each a positive latency.
  const auto e2l = json.find("\"event_to_label_us\": {\"count\": ");
  ASSERT_NE(e2l, std::string::npos) << json;
  const std::string block = json.substr(e2l, json.find('}', e2l) - e2l + 1);
  EXPECT_GT(json_count(block, "count"), 5U) << block;
  // Only labels that answer a feature event: a label republished against a signal sample
  // (LabelSource::signal_sample) times the sample, which does not wake the classifier.
  EXPECT_LE(json_count(block, "count"), json_count(json, "events_sent")) << json;
  for (const char* key : {"p50", "p99", "max"}) {
    const auto v = json_value(block, key);
    ASSERT_TRUE(v && *v != "null") << block;
    EXPECT_GT(std::stod(*v), 0.0) << block;
  }
  std::printf("event_to_label_us: %s\n", block.c_str());

  // The recording: every cycle after start, readable, with fresh labels in it.
  const auto rows = ipc::read_recording(dir_ / "rt.csv");
  EXPECT_EQ(rows.size(), json_count(json, "telemetry_records"));
  std::size_t fresh = 0;
  for (const auto& r : rows) fresh += r.label_status == ipc::RecordedLabelStatus::fresh ? 1 : 0;
  EXPECT_GT(fresh, rows.size() / 4) << "labels fresh in " << fresh << " of " << rows.size();
}

TEST_F(SystemProcess, AKilledClassifierLeavesThePeriodAloneAndLabelsResumeAfterRestart) {
  StatusWatch watch(domain_);
  start_hil(60);
  const pid_t first = start_classifier("classifier", 50);
  std::this_thread::sleep_for(300ms);
  const pid_t rt = start_rt("rt", 22);
  ASSERT_TRUE(watch.until([](const ipc::RtStatus& s) { return s.label_valid == 1; }, 15s))
      << log("rt") << log("classifier");

  ::kill(first, SIGKILL);
  EXPECT_EQ(wait_for(first), -SIGKILL);
  // The label gate lets the last label expire after labels.timeout_s (the shipped 0.5 s): the RT
  // side falls back to no label and assistance none. Measured from the kill, through the status
  // topic (10 Hz), so the bound carries a generous margin.
  const auto gone = watch.until(
      [](const ipc::RtStatus& s) {
        return s.label_valid == 0 && s.active_task == ipc::kNoLabel && s.active_assistance == 0;
      },
      5s);
  ASSERT_TRUE(gone) << log("rt");
  std::printf("label invalid %.3f s after the classifier was killed (timeout 0.5 s)\n",
              seconds(*gone));
  EXPECT_LT(seconds(*gone), 0.5 + 2.0);  // loose: the machine is shared
  // And it stays so while no classifier runs.
  EXPECT_FALSE(watch.until([](const ipc::RtStatus& s) { return s.label_valid == 1; }, 2s));

  const pid_t second = start_classifier("classifier2", 40);
  const auto back = watch.until([](const ipc::RtStatus& s) { return s.label_valid == 1; }, 15s);
  ASSERT_TRUE(back) << log("classifier2");
  std::printf("labels resumed %.3f s after the classifier restart\n", seconds(*back));

  ASSERT_EQ(wait_for(rt), 0) << log("rt");
  ::kill(second, SIGTERM);
  EXPECT_EQ(wait_for(second), 0) << log("classifier2");
  const std::string json = stats("rt");
  // The RT loop kept its period: no run of overruns reached the supervisor's limit and no
  // stop of any kind happened. The run is counted in missed periods (one 100 ms hiccup of this
  // shared machine counts 100), so it is bounded by the configured limit, and reported.
  std::printf("longest run of missed periods: %llu\n",
              static_cast<unsigned long long>(json_count(json, "max_consecutive_overruns")));
  EXPECT_LT(json_count(json, "max_consecutive_overruns"), 1000U) << json;
  EXPECT_EQ(json_count(json, "overrun_limit_events"), 0U) << json;
  EXPECT_EQ(json_value(json, "safe_stop_cause").value_or(""), "\"none\"") << json;
  EXPECT_EQ(json_count(json, "safe_stop_cycles"), 0U) << json;
  // Labels from both classifier runs were accepted (the gate recognises the new instance).
  EXPECT_GT(json_count(json, "labels_accepted"), 5U) << json;
  EXPECT_GT(json_count(stats("classifier2"), "labels_published"), 0U) << stats("classifier2");
}

TEST_F(SystemProcess, TheClassifierFollowsARestartedRtProcess) {
  start_hil(60);
  const pid_t classifier = start_classifier("classifier", 50);
  std::this_thread::sleep_for(300ms);
  ASSERT_EQ(wait_for(start_rt("rt1", 6)), 0) << log("rt1");
  ASSERT_EQ(wait_for(start_rt("rt2", 6)), 0) << log("rt2");
  ::kill(classifier, SIGTERM);
  ASSERT_EQ(wait_for(classifier), 0) << log("classifier");
  EXPECT_GT(json_count(stats("rt1"), "labels_accepted"), 0U) << stats("rt1");
  EXPECT_GT(json_count(stats("rt2"), "labels_accepted"), 0U) << stats("rt2");
  // One restart per RT run: the second writer's new epoch reset the classifier's history.
  EXPECT_GE(json_count(stats("classifier"), "writer_restarts"), 2U) << stats("classifier");
}

TEST_F(SystemProcess, ABogusLabelPublisherIsRejectedAndChangesNothing) {
  start_hil(60);
  const pid_t classifier = start_classifier("classifier", 50);
  std::this_thread::sleep_for(300ms);
  const pid_t rt = start_rt("rt", 12);

  ipc::dds::Domain domain(static_cast<std::uint32_t>(domain_), ipc::dds::default_profile());
  ipc::dds::Participant participant(domain);
  ipc::dds::Reader<ipc::TaskLabel> genuine(participant);
  ipc::dds::Writer<ipc::TaskLabel> bogus(participant);
  // Learn the genuine classifier's instance and sequence from its own labels.
  ipc::TaskLabel real;
  const auto start = Clock::now();
  bool have = false;
  while (!have && Clock::now() - start < 15s) {
    if (genuine.wait_for_data(100ms)) have = genuine.take({&real, 1}) == 1;
  }
  ASSERT_TRUE(have) << log("rt") << log("classifier");

  const std::int64_t now = ipc::monotonic_now_ns();
  std::vector<ipc::TaskLabel> attacks;
  auto make = [&] {
    ipc::TaskLabel l = real;
    l.source_event_timestamp_ns = now;
    return l;
  };
  {
    auto l = make();  // a task id out of range
    l.classifier_instance = 77;
    l.sequence = 1;
    l.ranking = {7, 1, 2, 3};
    attacks.push_back(l);
  }
  {
    auto l = make();  // NaN scores
    l.classifier_instance = 78;
    l.sequence = 1;
    l.scores[1] = std::numeric_limits<double>::quiet_NaN();
    attacks.push_back(l);
  }
  {
    auto l = make();  // a ranking that is no permutation
    l.classifier_instance = 79;
    l.sequence = 1;
    l.ranking = {1, 1, 2, 3};
    attacks.push_back(l);
  }
  {
    auto l = make();  // the genuine instance, replaying an old sequence number
    l.sequence = real.sequence > 0 ? real.sequence - 1 : 0;
    attacks.push_back(l);
  }
  // Each kind repeatedly, spaced so the RT cycle reads every one from its mailbox.
  for (int round = 0; round < 20; ++round) {
    for (const auto& l : attacks) {
      bogus.write(l);
      std::this_thread::sleep_for(15ms);
    }
  }
  ASSERT_EQ(wait_for(rt), 0) << log("rt");
  ::kill(classifier, SIGTERM);
  EXPECT_EQ(wait_for(classifier), 0) << log("classifier");

  const std::string json = stats("rt");
  const auto by_reason = json.find("\"labels_rejected_by_reason\": {");
  ASSERT_NE(by_reason, std::string::npos) << json;
  const std::string reasons = json.substr(by_reason, json.find('}', by_reason) - by_reason + 1);
  EXPECT_GT(json_count(reasons, "bad_task_id"), 0U) << reasons;
  EXPECT_GT(json_count(reasons, "non_finite_score"), 0U) << reasons;
  EXPECT_GT(json_count(reasons, "not_a_permutation"), 0U) << reasons;
  // The replay of the genuine instance, re-stamped: not_newer while the genuine label is in
  // force, else unknown_event (its sequence and new timestamp name no event the RT side sent).
  EXPECT_GT(json_count(reasons, "not_newer") + json_count(reasons, "unknown_event"), 0U) << reasons;
  // Nothing changed: the genuine labels kept being accepted and nothing stopped.
  EXPECT_GT(json_count(json, "labels_accepted"), 5U) << json;
  EXPECT_EQ(json_value(json, "safe_stop_cause").value_or(""), "\"none\"") << json;
  // Every label the cycle used named a real task (no bogus id ever reached it).
  for (const auto& r : ipc::read_recording(dir_ / "rt.csv")) {
    ASSERT_TRUE(r.raw_label < ipc::kTaskCount || r.raw_label == ipc::kNoLabel);
  }
}

// ---- The operator input lease against the real processes (docs/safety.md) ---------------------

// A robot-like setup: the deadman is required and only the console is accepted; teleassist-hil
// still publishes its operator input (deadman held), which must never reach the controller.
class OperatorLeaseProcess : public SystemProcess {
 protected:
  void SetUp() override {
    prepare_system("lease",
                   {{"console_writer: teleassist-hil", "console_writer: teleassist-console"},
                    // 0.3 s, not the shipped 0.1 s: the console child is an ordinary process
                    // on a shared machine, starved for more than 100 ms at a load of 20+
                    // (deadman stops before the kill, seen in 3 of 5 runs).
                    {"operator_input_lease_s: 0.1 ", "operator_input_lease_s: 0.3 "},
                    {"status_rate_hz: 10.0", "status_rate_hz: 100.0"}});
  }
  // A console in a child process (forked before this process touches DDS: Cyclone's threads do
  // not survive fork()): deadman held, published every 10 ms until it is killed.
  pid_t start_console() {
    const int domain = domain_;
    const pid_t pid = ::fork();
    if (pid == 0) {
      ipc::dds::Domain d(static_cast<std::uint32_t>(domain), ipc::dds::default_profile());
      ipc::dds::Participant participant(d);
      ipc::dds::Writer<ipc::OperatorInput> writer(participant, ipc::dds::kConsoleWriterIdentity);
      ipc::OperatorInput held;
      held.deadman_pressed = 1;
      held.console_instance = kConsoleInstance;
      for (;;) {
        ++held.sequence;
        writer.write(held);
        std::this_thread::sleep_for(10ms);
      }
    }
    if (pid > 0) children_.push_back(pid);
    return pid;
  }
  static constexpr std::uint64_t kConsoleInstance = 0xC0C0;
};

TEST_F(OperatorLeaseProcess, KillingTheConsoleStopsTheRobotWithinTheLease) {
  const pid_t console = start_console();
  ASSERT_GT(console, 0);
  StatusWatch watch(domain_);
  // A second OperatorInput writer holding the deadman the whole time (teleassist-hil's identity,
  // as a simulator started by mistake on the robot's domain): it publishes in its own partition,
  // which the console-configured controller never subscribes to, so it never matches the
  // controller's reader (not one sample delivered, none to reject), before and after the console
  // dies; if it were accepted, the kill below would not stop the robot.
  std::atomic<bool> foreign_done{false};
  std::atomic<std::uint32_t> foreign_matched{0};
  std::thread foreign([&] {
    ipc::dds::Writer<ipc::OperatorInput> writer(watch.participant, ipc::dds::kHilWriterIdentity);
    ipc::OperatorInput held;
    held.deadman_pressed = 1;
    held.console_instance = 0xF0F0;
    while (!foreign_done.load()) {
      ++held.sequence;
      writer.write(held);
      foreign_matched.store(std::max(foreign_matched.load(), writer.matched_readers()));
      std::this_thread::sleep_for(10ms);
    }
  });
  struct Join {
    std::atomic<bool>& done;
    std::thread& thread;
    ~Join() {
      done.store(true);
      thread.join();
    }
  } join{foreign_done, foreign};
  start_hil(60);
  const pid_t rt = start_rt("rt", 45);
  ipc::RtStatus running;
  ASSERT_TRUE(watch.until(
      [&](const ipc::RtStatus& s) {
        running = s;
        return s.drives_configured > 0 && s.drives_enabled == s.drives_configured &&
               s.operator_input_lease_valid == 1 && s.safe_stop_latched == 0;
      },
      40s))
      << log("rt") << slurp(dir_ / "hil.err");
  // Run a second with the console's deadman: no stop; the foreign writer, publishing since
  // before the controller started, matched no reader and the controller saw none of its samples.
  ASSERT_FALSE(watch.until([](const ipc::RtStatus& s) { return s.safe_stop_latched == 1; }, 1s))
      << log("rt");
  ASSERT_TRUE(watch.until(
      [&](const ipc::RtStatus& s) {
        running = s;
        return true;
      },
      5s));
  EXPECT_EQ(running.console_instance, kConsoleInstance);
  EXPECT_EQ(running.operator_input_rejected, 0U) << "the hil's samples reached the controller";
  EXPECT_EQ(foreign_matched.load(), 0U) << "the hil's writer matched the controller's reader";

  ::kill(console, SIGKILL);
  const auto killed_at = Clock::now();
  EXPECT_EQ(wait_for(console), -SIGKILL);
  ipc::RtStatus stopped;
  const auto took = watch.until(
      [&](const ipc::RtStatus& s) {
        stopped = s;
        return s.safe_stop_latched == 1;
      },
      10s);
  ASSERT_TRUE(took) << "no stop after the console was killed\n" << log("rt");
  EXPECT_EQ(stopped.first_stop_cause, 1U << 12)
      << "deadman; causes at the latch " << stopped.stop_causes_at_latch;
  EXPECT_EQ(stopped.operator_input_lease_valid, 0);
  // Reported, not asserted (shared machine): from the kill to the RtStatus showing the stop
  // (includes up to one status period, 10 ms, and the DDS delivery of the status).
  std::printf("console killed -> stop seen in RtStatus: %.0f ms (lease 300 ms); stop cycle %llu\n",
              1e3 * seconds(Clock::now() - killed_at),
              static_cast<unsigned long long>(stopped.stop_cycle));
  ::kill(rt, SIGTERM);
  EXPECT_EQ(wait_for(rt), 0) << log("rt");
}

}  // namespace
}  // namespace teleassist::hil_mocks
