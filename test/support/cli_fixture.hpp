#pragma once
// The one fixture of the tests that run a program as a user does: a fresh temporary directory
// per test (removed after it), files written into it, and run() of the program with stdout and
// stderr captured and stdin closed.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include "text_files.hpp"

namespace teleassist::test {

struct CliResult {
  int exit_code;  // -1 when the program did not exit normally (signal)
  std::string out;
  std::string err;
};

class CliTest : public ::testing::Test {
 protected:
  // `command`: what precedes every argument list, e.g. TELEASSIST_CLI " eval".
  explicit CliTest(std::string command) : command_(std::move(command)) {}

  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    // The pid too: two build trees' suites on one machine ran the same test at once, and one's
    // remove_all took the other's recordings and stderr (an exit 1 with no message).
    dir_ = std::filesystem::temp_directory_path() /
           ("teleassist_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Writes `text` to dir_/name and returns the path.
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    std::filesystem::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }

  CliResult run(const std::string& args) const {
    const std::filesystem::path out = dir_ / "stdout.txt";
    const std::filesystem::path err = dir_ / "stderr.txt";
    const std::string cmd =
        command_ + " " + args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
    // Tests run one command at a time on the main thread.
    const int status = std::system(cmd.c_str());  // NOLINT(concurrency-mt-unsafe)
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
  }

  std::filesystem::path dir_;

 private:
  std::string command_;
};

}  // namespace teleassist::test
