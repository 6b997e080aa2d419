#pragma once
// Shared by the tests that run the real teleassist-hil as a child process (hil_process_test,
// rt_process_test): a temp copy of the shipped 1-DOF configuration on `shm:` buses of this test
// only, with start-up and fault windows wide enough for a loaded machine, and helpers to start
// the child and to run a command with its output captured.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "teleassist/drivers/shm_can_port.hpp"
#include "text_files.hpp"

namespace teleassist::test {

namespace fs = std::filesystem;

struct Result {
  int exit_code;
  std::string out;
  std::string err;
};

// The text after `"key": ` in a statistics JSON (teleassist-rt/-classifier --stats-json), up
// to the next ',', newline or '}'; nullopt when the key is missing.
inline std::optional<std::string> json_value(const std::string& json, const std::string& key) {
  const std::string needle = "\"" + key + "\": ";
  const std::size_t p = json.find(needle);
  if (p == std::string::npos) return std::nullopt;
  const std::size_t b = p + needle.size();
  const std::size_t e = json.find_first_of(",\n}", b);
  return json.substr(b, e - b);
}

// json_value as a count; a missing key is a test failure (and 0).
inline std::uint64_t json_count(const std::string& json, const std::string& key) {
  const auto v = json_value(json, key);
  EXPECT_TRUE(v) << key << " missing in " << json;
  return v ? std::stoull(*v) : 0;
}

// The id of the thread of process `pid` whose name (/proc/PID/task/TID/comm) is `name`.
inline std::optional<pid_t> thread_named(pid_t pid, const std::string& name) {
  std::error_code ec;
  for (const auto& task :
       fs::directory_iterator(fs::path("/proc") / std::to_string(pid) / "task", ec)) {
    std::string comm;
    std::getline(std::ifstream(task.path() / "comm"), comm);
    if (comm == name) return static_cast<pid_t>(std::stol(task.path().filename().string()));
  }
  return std::nullopt;
}

class HilProcessFixture : public ::testing::Test {
 protected:
  // Writes the configuration to dir_/<file> after the common edits and then `edits` (from, to).
  void prepare(const std::string& kind, const std::string& file,
               const std::vector<std::pair<std::string, std::string>>& edits = {}) {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    // The pid too: two build trees' suites on one machine must not share (and remove) it.
    dir_ = fs::temp_directory_path() /
           ("teleassist_" + kind + "_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    prefix_ = "ta-" + kind + "-" + std::to_string(::getpid()) + "-" + name.substr(0, 8);
    std::string text = slurp(fs::path(TELEASSIST_SOURCE_DIR) / "config/sliding_object_1dof.yaml");
    text = replace_all(text, "shm:teleassist-can0", "shm:" + prefix_ + "-0");
    text = replace_all(text, "shm:teleassist-can1", "shm:" + prefix_ + "-1");
    text = replace_all(text, "heartbeat_timeout_s: 0.25", "heartbeat_timeout_s: 2.0");
    text = replace_all(text, "stale_cycles: 5", "stale_cycles: 500");
    text = replace_all(text, "ack_timeout_s: 0.1", "ack_timeout_s: 2.0");
    text = replace_all(text, "sdo_timeout_s: 0.1", "sdo_timeout_s: 2.0");
    // Paths in the file are relative to it: point them back at the shipped files.
    const std::string config_dir = (fs::path(TELEASSIST_SOURCE_DIR) / "config").string() + "/";
    text = replace_all(text, "profile: dds/", "profile: " + config_dir + "dds/");
    text = replace_all(text, "models: models/", "models: " + config_dir + "models/");
    for (const auto& [from, to] : edits) text = replace_all(text, from, to);
    config_ = dir_ / file;
    std::ofstream(config_) << text;
  }

  void TearDown() override {
    for (const pid_t pid : children_) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
    children_.clear();
    if (child_ > 0) {
      ::kill(child_, SIGKILL);
      ::waitpid(child_, nullptr, 0);
    }
    drivers::ShmCanPort::remove(prefix_ + "-0");
    drivers::ShmCanPort::remove(prefix_ + "-1");
    fs::remove_all(dir_);
  }

  // Starts teleassist-hil with `args` (stdout/stderr to files in dir_).
  void spawn_hil(const std::vector<std::string>& args) {
    std::vector<std::string> argv{TELEASSIST_HIL, "--config", config_.string()};
    argv.insert(argv.end(), args.begin(), args.end());
    const std::string out = (dir_ / "hil.out").string();
    const std::string err = (dir_ / "hil.err").string();
    child_ = ::fork();
    ASSERT_GE(child_, 0);
    if (child_ == 0) {
      if (std::freopen(out.c_str(), "w", stdout) == nullptr) ::_exit(126);
      if (std::freopen(err.c_str(), "w", stderr) == nullptr) ::_exit(126);
      std::vector<char*> cargv;
      cargv.reserve(argv.size() + 1);
      for (auto& a : argv) cargv.push_back(a.data());
      cargv.push_back(nullptr);
      ::execv(cargv[0], cargv.data());
      ::_exit(127);
    }
  }
  // Starts `argv` (argv[0] = the program) as a further child with stdout/stderr in
  // dir_/<tag>.out, <tag>.err; killed at TearDown unless reaped with wait_for().
  pid_t spawn(const std::string& tag, std::vector<std::string> argv) {
    const std::string out = (dir_ / (tag + ".out")).string();
    const std::string err = (dir_ / (tag + ".err")).string();
    const pid_t pid = ::fork();
    if (pid == 0) {
      if (std::freopen(out.c_str(), "w", stdout) == nullptr) ::_exit(126);
      if (std::freopen(err.c_str(), "w", stderr) == nullptr) ::_exit(126);
      std::vector<char*> cargv;
      cargv.reserve(argv.size() + 1);
      for (auto& a : argv) cargv.push_back(a.data());
      cargv.push_back(nullptr);
      ::execv(cargv[0], cargv.data());
      ::_exit(127);
    }
    if (pid > 0) children_.push_back(pid);
    return pid;
  }
  // Waits for a child started with spawn(); its exit code, or −signal when it was killed.
  int wait_for(pid_t pid) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    std::erase(children_, pid);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }

  int wait_child() {
    int status = 0;
    ::waitpid(child_, &status, 0);
    child_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  // Runs a shell command with stdout/stderr captured.
  Result run(const std::string& command) const {
    const fs::path out = dir_ / "cmd.out";
    const fs::path err = dir_ / "cmd.err";
    const std::string cmd = command + " >" + out.string() + " 2>" + err.string() + " </dev/null";
    const int status = std::system(cmd.c_str());  // NOLINT(concurrency-mt-unsafe)
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
  }

  fs::path dir_;
  fs::path config_;
  std::string prefix_;
  pid_t child_ = -1;
  std::vector<pid_t> children_;
};

}  // namespace teleassist::test
