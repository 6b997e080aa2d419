// The remote-classifier wiring (DESIGN §6 "Remote classifier", docs/ipc.md): teleassist-hil +
// teleassist-rt + teleassist-classifier with ipc.event_stream.transport: dds, so the feature
// events and signal samples go over rt/teleassist/feature_events and
// rt/teleassist/signal_samples instead of the shm segment (on loopback here, on a domain and
// shm: CAN buses private to this test). Labels flow back as on the shm path, and a restarted RT
// process is followed by the classifier through the event epoch. Bounds are loose: the machine
// is shared, timing is not tested.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "hil_process_fixture.hpp"
#include "system_config_edits.hpp"

namespace teleassist::hil_mocks {
namespace {

using namespace std::chrono_literals;
using test::slurp;
namespace fs = std::filesystem;
using test::json_count;
using test::json_value;

class RemoteClassifierProcess : public test::HilProcessFixture {
 protected:
  void SetUp() override {
    // The shm name must not exist afterwards: with transport dds no process creates it.
    stream_ = "/ta-remote-" + std::to_string(::getpid()) + "-events";
    domain_ = 1 + static_cast<int>(::getpid() % 200);
    // As system_process_test: no operator station, and the edits of every three-process test.
    std::vector<std::pair<std::string, std::string>> edits{
        {"transport: shm", "transport: dds"}, {"require_deadman: true", "require_deadman: false"}};
    const auto common = test::system_config_edits(stream_, domain_);
    edits.insert(edits.end(), common.begin(), common.end());
    prepare("remote", "remote.yaml", edits);
    ASSERT_NE(slurp(config_).find("transport: dds"), std::string::npos);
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
                  std::to_string(duration_s), "--stats-json", (dir_ / (tag + ".json")).string()});
  }
  std::string stats(const std::string& tag) const { return slurp(dir_ / (tag + ".json")); }
  std::string log(const std::string& tag) const {
    return slurp(dir_ / (tag + ".err")) + slurp(dir_ / (tag + ".out"));
  }
  bool stream_segment_exists() const {
    const int fd = ::shm_open(stream_.c_str(), O_RDONLY, 0);
    if (fd >= 0) ::close(fd);
    return fd >= 0;
  }

  std::string stream_;
  int domain_ = 0;
  std::string models_;
};

TEST_F(RemoteClassifierProcess, LabelsFlowWithTheEventStreamOverDds) {
  start_hil(30);
  const pid_t classifier = start_classifier("classifier", 25);
  std::this_thread::sleep_for(300ms);
  const pid_t rt = start_rt("rt", 8);
  ASSERT_EQ(wait_for(rt), 0) << log("rt");
  std::this_thread::sleep_for(500ms);  // the classifier takes the last events (already acked)
  ::kill(classifier, SIGTERM);
  ASSERT_EQ(wait_for(classifier), 0) << log("classifier");

  const std::string rt_json = stats("rt");
  EXPECT_EQ(json_value(rt_json, "event_stream_transport").value_or(""), "\"dds\"") << rt_json;
  const std::uint64_t sent = json_count(rt_json, "events_sent");
  EXPECT_GT(sent, 5U) << rt_json;
  EXPECT_EQ(json_count(rt_json, "events_dropped"), 0U) << rt_json;
  EXPECT_EQ(json_count(rt_json, "samples_dropped"), 0U) << rt_json;
  // The forwarder published every event the cycle handed it, and samples at 1 kHz.
  EXPECT_EQ(json_count(rt_json, "events_published"), sent) << rt_json;
  EXPECT_GT(json_count(rt_json, "samples_published"), 1000U) << rt_json;
  EXPECT_EQ(json_count(rt_json, "publish_errors"), 0U) << rt_json;
  EXPECT_GT(json_count(rt_json, "labels_accepted"), 5U) << rt_json;
  EXPECT_EQ(json_count(rt_json, "labels_rejected"), 0U) << rt_json;
  EXPECT_EQ(json_value(rt_json, "safe_stop_cause").value_or(""), "\"none\"") << rt_json;

  const std::string c_json = stats("classifier");
  EXPECT_EQ(json_value(c_json, "event_stream_transport").value_or(""), "\"dds\"") << c_json;
  const std::uint64_t received = json_count(c_json, "events_received");
  EXPECT_GT(received, 5U) << c_json;
  // Reliable: the classifier (attached before the RT run) saw every event, no gaps.
  EXPECT_EQ(received, sent) << c_json << rt_json;
  EXPECT_EQ(json_count(c_json, "events_missed"), 0U) << c_json;
  EXPECT_GT(json_count(c_json, "samples_received"), 1000U) << c_json;
  EXPECT_GT(json_count(c_json, "labels_published"), 5U) << c_json;
  EXPECT_EQ(json_count(c_json, "writer_restarts"), 1U) << c_json;
  const auto e2l = rt_json.find("\"event_to_label_us\": ");
  std::printf(
      "events sent %llu, received %llu; samples published %llu, received %llu; labels "
      "accepted %llu; %s\n",
      static_cast<unsigned long long>(sent), static_cast<unsigned long long>(received),
      static_cast<unsigned long long>(json_count(rt_json, "samples_published")),
      static_cast<unsigned long long>(json_count(c_json, "samples_received")),
      static_cast<unsigned long long>(json_count(rt_json, "labels_accepted")),
      e2l == std::string::npos ? "no event_to_label_us"
                               : rt_json.substr(e2l, rt_json.find('}', e2l) - e2l + 1).c_str());
  // Nothing went through shared memory.
  EXPECT_FALSE(stream_segment_exists());
}

TEST_F(RemoteClassifierProcess, TheClassifierFollowsARestartedRtProcessByItsEpoch) {
  start_hil(60);
  const pid_t classifier = start_classifier("classifier", 50);
  std::this_thread::sleep_for(300ms);
  ASSERT_EQ(wait_for(start_rt("rt1", 6)), 0) << log("rt1");
  ASSERT_EQ(wait_for(start_rt("rt2", 6)), 0) << log("rt2");
  ::kill(classifier, SIGTERM);
  ASSERT_EQ(wait_for(classifier), 0) << log("classifier");
  const std::string rt1 = stats("rt1");
  const std::string rt2 = stats("rt2");
  EXPECT_GT(json_count(rt1, "labels_accepted"), 0U) << rt1;
  EXPECT_GT(json_count(rt2, "labels_accepted"), 0U) << rt2;
  EXPECT_NE(json_count(rt1, "event_stream_epoch"), json_count(rt2, "event_stream_epoch"));
  // One history reset per RT run: the second run's new epoch (its sequence restarts at 0).
  EXPECT_EQ(json_count(stats("classifier"), "writer_restarts"), 2U) << stats("classifier");
}

}  // namespace
}  // namespace teleassist::hil_mocks
