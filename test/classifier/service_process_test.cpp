// The real teleassist-classifier process against this test process acting as the RT side:
// events pushed into the shared-memory stream come back as TaskLabels over DDS; a killed and
// restarted classifier resumes with a new instance; a restarted writer (new epoch) is followed.
// CLI errors exit 2 with a message naming the problem.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/ipc/dds.hpp"
#include "teleassist/ipc/event_stream.hpp"
#include "text_files.hpp"

extern char** environ;

namespace teleassist::classifier {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

using test::slurp;

void replace_once(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

struct Result {
  int exit_code;
  std::string output;
};

Result run(const std::string& args) {
  const std::string cmd = std::string(TELEASSIST_CLASSIFIER_CLI) + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p) != nullptr) out += buf.data();
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

const std::string kSource = TELEASSIST_SOURCE_DIR;
const std::string kModels = kSource + "/config/models/hard_drive.yaml";

// A temp copy of config/hard_drive.yaml with a unique event stream, a test DDS domain and
// absolute paths.
struct TestSetup {
  fs::path dir;
  fs::path config;
  std::string stream;
  int domain = 0;

  TestSetup() {
    const auto pid = ::getpid();
    dir = fs::temp_directory_path() / ("teleassist-clf-" + std::to_string(pid));
    fs::create_directories(dir);
    stream = "/teleassist-clf-test-" + std::to_string(pid);
    domain = 100 + static_cast<int>(pid % 100);
    std::string text = slurp(kSource + "/config/hard_drive.yaml");
    replace_once(text, "name: /teleassist-events", "name: " + stream);
    replace_once(text, "domain_id: 0", "domain_id: " + std::to_string(domain));
    replace_once(text, "profile: dds/cyclonedds-loopback.xml",
                 "profile: " + kSource + "/config/dds/cyclonedds-loopback.xml");
    replace_once(text, "models: models/hard_drive.yaml", "models: " + kModels);
    config = dir / "config.yaml";
    std::ofstream(config) << text;
  }
  ~TestSetup() {
    ipc::EventStreamWriter::remove(stream);
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

class ClassifierProcess {
 public:
  ClassifierProcess(const TestSetup& s, const fs::path& stats) : log_(s.dir / "classifier.log") {
    std::vector<std::string> args = {TELEASSIST_CLASSIFIER_CLI,
                                     "--config",
                                     s.config.string(),
                                     "--models",
                                     kModels,
                                     "--stats-json",
                                     stats.string()};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 2, log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
    if (posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~ClassifierProcess() {
    if (pid_ > 0) stop(SIGKILL);
  }
  ClassifierProcess(const ClassifierProcess&) = delete;
  ClassifierProcess& operator=(const ClassifierProcess&) = delete;

  [[nodiscard]] bool started() const { return pid_ > 0; }
  // Sends `signal` and returns the exit status (or −signal when killed).
  int stop(int signal) {
    ::kill(pid_, signal);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }
  [[nodiscard]] std::string log() const { return slurp(log_); }

 private:
  fs::path log_;
  pid_t pid_ = -1;
};

// The RT side's part of the exchange: pushes one event every 5 ms and collects labels until
// `done(label)` holds or 30 s pass (the classifier needs time to start and DDS to match).
// Every event pushed in the test: timestamp → sequence (timestamps are unique across writer runs).
using Pushed = std::map<std::int64_t, std::uint64_t>;

template <class Done>
std::optional<ipc::TaskLabel> exchange(ipc::EventStreamWriter& writer,
                                       ipc::dds::Reader<ipc::TaskLabel>& reader,
                                       std::uint64_t& next_seq, Pushed& pushed, Done done) {
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  std::array<ipc::TaskLabel, 16> labels{};
  while (std::chrono::steady_clock::now() < deadline) {
    ipc::FeatureEventRecord e;
    e.sequence = next_seq++;
    e.timestamp_ns = ipc::monotonic_now_ns();
    e.symbol = static_cast<std::uint32_t>((e.sequence * 37) % 256);
    e.signal_count = 4;
    writer.push_event(e);
    pushed[e.timestamp_ns] = e.sequence;
    writer.heartbeat(ipc::monotonic_now_ns());
    reader.wait_for_data(5ms);
    const std::size_t n = reader.take(labels);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& l = labels[i];
      // It answers a pushed event, with that event's sequence number.
      const auto it = pushed.find(l.source_event_timestamp_ns);
      EXPECT_NE(it, pushed.end());
      if (it != pushed.end()) {
        EXPECT_EQ(l.source_event_sequence, it->second);
      }
      EXPECT_NE(l.classifier_instance, 0u);
      const std::set<int> tasks(l.ranking.begin(), l.ranking.end());
      EXPECT_EQ(tasks, (std::set<int>{0, 1, 2, 3}));
      for (double s : l.scores) EXPECT_TRUE(std::isfinite(s));
      if (done(l)) return l;
    }
  }
  return std::nullopt;
}

TEST(ServiceProcess, LabelsOverDdsFollowClassifierAndWriterRestarts) {
  TestSetup setup;
  ipc::EventStreamOptions options;
  options.name = setup.stream;
  auto writer = std::make_optional(ipc::EventStreamWriter::create(options));
  ipc::dds::Domain domain(static_cast<std::uint32_t>(setup.domain),
                          kSource + "/config/dds/cyclonedds-loopback.xml");
  ipc::dds::Participant participant(domain);
  ipc::dds::Reader<ipc::TaskLabel> reader(participant);
  std::uint64_t next_seq = 0;
  Pushed pushed;

  auto first = std::make_unique<ClassifierProcess>(setup, setup.dir / "stats1.json");
  ASSERT_TRUE(first->started());
  // Labels answer the pushed events: wait for one a few events after the first seen.
  std::optional<std::uint64_t> first_seen;
  const auto a = exchange(*writer, reader, next_seq, pushed, [&](const ipc::TaskLabel& l) {
    if (!first_seen) first_seen = l.source_event_sequence;
    return l.source_event_sequence >= *first_seen + 5;
  });
  ASSERT_TRUE(a.has_value()) << first->log();

  // Kill it (no clean shutdown) and start another: new instance, labels resume.
  EXPECT_EQ(first->stop(SIGKILL), -SIGKILL);
  ClassifierProcess second(setup, setup.dir / "stats2.json");
  const auto b = exchange(*writer, reader, next_seq, pushed, [&](const ipc::TaskLabel& l) {
    return l.classifier_instance != a->classifier_instance;
  });
  ASSERT_TRUE(b.has_value()) << second.log();
  EXPECT_GT(b->source_event_sequence, a->source_event_sequence);

  // The RT side restarts: a new writer on the same segment (new epoch), sequences from 0.
  writer.reset();
  const std::int64_t restart_ns = ipc::monotonic_now_ns();
  writer.emplace(ipc::EventStreamWriter::create(options));
  next_seq = 0;
  const auto c = exchange(*writer, reader, next_seq, pushed, [&](const ipc::TaskLabel& l) {
    // Answers an event of the new run (pushed after the restart), after a few of them.
    return l.classifier_instance == b->classifier_instance &&
           l.source_event_timestamp_ns > restart_ns && l.source_event_sequence >= 3;
  });
  ASSERT_TRUE(c.has_value()) << second.log();

  // The RT process crashes: its PID stays in the segment, dead (fault injected by writing a
  // reaped child's PID, as a crash without detach leaves it). The classifier waits; the next
  // writer takes the segment over (new epoch) and the classifier follows.
  writer.reset();
  {
    pid_t dead = -1;
    char true_path[] = "/bin/true";
    char* true_argv[] = {true_path, nullptr};
    ASSERT_EQ(posix_spawn(&dead, true_path, nullptr, nullptr, true_argv, environ), 0);
    ::waitpid(dead, nullptr, 0);
    const int fd = ::shm_open(setup.stream.c_str(), O_RDWR, 0);
    ASSERT_GE(fd, 0);
    void* base =
        ::mmap(nullptr, sizeof(ipc::SegmentHeader), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ASSERT_NE(base, MAP_FAILED);
    static_cast<ipc::SegmentHeader*>(base)->writer_pid.store(dead);
    EXPECT_NE(static_cast<ipc::SegmentHeader*>(base)->reader_pid.load(), 0);  // still attached
    ::munmap(base, sizeof(ipc::SegmentHeader));
    ::close(fd);
  }
  std::this_thread::sleep_for(50ms);  // the classifier sees a dead writer meanwhile
  const std::int64_t crash_ns = ipc::monotonic_now_ns();
  writer.emplace(ipc::EventStreamWriter::create(options));
  next_seq = 0;
  const auto d = exchange(*writer, reader, next_seq, pushed, [&](const ipc::TaskLabel& l) {
    return l.classifier_instance == b->classifier_instance &&
           l.source_event_timestamp_ns > crash_ns && l.source_event_sequence >= 3;
  });
  ASSERT_TRUE(d.has_value()) << second.log();

  EXPECT_EQ(second.stop(SIGTERM), 0) << second.log();
  const std::string stats = slurp(setup.dir / "stats2.json");
  std::cout << "second classifier's --stats-json:\n" << stats;
  EXPECT_THAT(stats, HasSubstr("\"events_received\": "));
  EXPECT_THAT(stats, HasSubstr("\"labels_published\": "));
  EXPECT_THAT(stats, HasSubstr("\"classify_us\": {\"p50\": "));
  EXPECT_THAT(stats, ::testing::Not(HasSubstr("\"labels_published\": 0,")));
  EXPECT_THAT(stats, ::testing::Not(HasSubstr("\"writer_restarts\": 0,")));
}

TEST(ServiceProcess, ThresholdUpdatesReachTheRtSideOverDds) {
  TestSetup setup;
  std::string text = slurp(setup.config);
  replace_once(text, "min_samples_per_task: 5000", "min_samples_per_task: 50");
  replace_once(text, "update_period_s: 10.0", "update_period_s: 0.2");
  std::ofstream(setup.config) << text;
  ipc::EventStreamOptions options;
  options.name = setup.stream;
  auto writer = ipc::EventStreamWriter::create(options);
  ipc::dds::Domain domain(static_cast<std::uint32_t>(setup.domain),
                          kSource + "/config/dds/cyclonedds-loopback.xml");
  ipc::dds::Participant participant(domain);
  ipc::dds::Reader<ipc::ThresholdUpdate> reader(participant);
  ClassifierProcess p(setup, setup.dir / "stats.json");
  ASSERT_TRUE(p.started());

  const auto models = read_model_file(kModels);
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  std::uint32_t rng = 3;
  std::uint64_t seq = 0;
  // Sequence 0 is published when the classifier attaches to the writer: the model's thresholds.
  // (keep-last 1: a reader discovered late may see only a later update.)
  std::optional<ipc::ThresholdUpdate> initial;
  std::optional<ipc::ThresholdUpdate> update;  // the first adapted one
  std::array<ipc::ThresholdUpdate, 4> got{};
  while (!update && std::chrono::steady_clock::now() < deadline) {
    for (int i = 0; i < 50; ++i, ++seq) {  // 50 samples of 1 ms every 5 ms
      ipc::SignalSampleRecord s;
      s.sequence = seq;
      s.timestamp_ns = static_cast<std::int64_t>(seq) * 1'000'000;
      s.signal_count = 4;
      s.current_label = static_cast<std::uint8_t>(1 + seq % 3);
      const double scale[4] = {20.0, 20.0, 0.4, 0.3};
      for (std::size_t d = 0; d < 4; ++d) {
        rng = rng * 1664525u + 1013904223u;
        s.signal_values[d] = scale[d] * static_cast<double>(rng >> 8) / double(1u << 24);
      }
      writer.push_sample(s);
    }
    writer.heartbeat(ipc::monotonic_now_ns());
    reader.wait_for_data(5ms);
    const std::size_t n = reader.take(got);
    for (std::size_t k = 0; k < n && !update; ++k) {
      if (got[k].sequence == 0) {
        initial = got[k];
      } else {
        update = got[k];
      }
    }
  }
  if (initial) {
    for (std::size_t d = 0; d < 4; ++d) {  // the model's thresholds, before any adaptation
      for (std::size_t g = 0; g < 3; ++g) {
        EXPECT_EQ(initial->thresholds[d][g], models.features->thresholds[d][g]);
      }
    }
  }
  ASSERT_TRUE(update.has_value()) << p.log();
  EXPECT_EQ(update->signal_count, 4);
  EXPECT_EQ(update->thresholds_per_signal, 3);
  for (std::size_t d = 0; d < 4; ++d) {
    for (std::size_t g = 1; g < 3; ++g) {
      EXPECT_LT(update->thresholds[d][g - 1], update->thresholds[d][g]);  // still ordered
    }
  }
  EXPECT_NE(update->thresholds[0][0], models.features->thresholds[0][0]);  // adapted
  EXPECT_EQ(p.stop(SIGINT), 0) << p.log();
  EXPECT_THAT(slurp(setup.dir / "stats.json"),
              ::testing::Not(HasSubstr("\"threshold_updates\": 0,")));
}

TEST(ServiceProcess, SigtermWhileWaitingForTheWriterExitsCleanly) {
  TestSetup setup;
  ClassifierProcess p(setup, setup.dir / "stats.json");
  ASSERT_TRUE(p.started());
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(p.stop(SIGTERM), 0) << p.log();
  EXPECT_THAT(slurp(setup.dir / "stats.json"), HasSubstr("\"events_received\": 0,"));
}

TEST(ServiceProcess, MissingModelFileExitsTwoNamingIt) {
  TestSetup setup;
  const auto r = run("--config " + setup.config.string() + " --models /nonexistent/models.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent/models.yaml"));
}

TEST(ServiceProcess, BadModelFileExitsTwoNamingTheKey) {
  TestSetup setup;
  const fs::path bad = setup.dir / "bad.yaml";
  std::ofstream(bad) << "format: teleassist-models/1\nclassifiers: 3\n";
  const auto r = run("--config " + setup.config.string() + " --models " + bad.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr(bad.string()));
  EXPECT_THAT(r.output, HasSubstr("classifiers"));
}

TEST(ServiceProcess, AlphabetMismatchExitsTwoSayingSo) {
  TestSetup setup;
  const std::string models = kSource + "/config/examples/recognition/generator.yaml";  // M = 16
  const auto r = run("--config " + setup.config.string() + " --models " + models);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr(models + ": model alphabet has 16 symbols"));
  EXPECT_THAT(r.output, HasSubstr("= 256"));
}

TEST(ServiceProcess, ModeThatTheModelsCannotServeExitsTwo) {
  TestSetup setup;  // pooled config with the two per-assistance classifiers of sliding_object
  const std::string models = kSource + "/config/models/sliding_object_1dof.yaml";
  const auto r = run("--config " + setup.config.string() + " --models " + models);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("needs exactly one classifier"));
}

TEST(ServiceProcess, BadArgumentsExitTwo) {
  TestSetup setup;
  auto r = run("--config " + setup.config.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("--models is required"));
  r = run("--config " + setup.config.string() + " --models " + kModels + " --duration -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("--duration"));
  r = run("--config /nonexistent/c.yaml --models " + kModels);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent/c.yaml"));
  EXPECT_EQ(run("--help").exit_code, 0);
}

TEST(ServiceProcess, DurationEndsTheRun) {
  TestSetup setup;
  const auto r = run("--config " + setup.config.string() + " --models " + kModels +
                     " --duration 0.2 --stats-json " + (setup.dir / "s.json").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(slurp(setup.dir / "s.json"), HasSubstr("\"threshold_updates\": 0,"));
}

}  // namespace
}  // namespace teleassist::classifier
