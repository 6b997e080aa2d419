#pragma once
// Shared helpers of the ipc tests: unique shm names, fork-based child processes.

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <string>

#include "teleassist/ipc/event_stream.hpp"

namespace teleassist::ipc::test {

// A shm name unique to this process and call, removed again on destruction.
class ShmName {
 public:
  ShmName() {
    static std::atomic<int> counter{0};
    name_ = "/teleassist-test-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
    EventStreamWriter::remove(name_);
  }
  ~ShmName() { EventStreamWriter::remove(name_); }
  ShmName(const ShmName&) = delete;
  ShmName& operator=(const ShmName&) = delete;
  ShmName(ShmName&&) = delete;
  ShmName& operator=(ShmName&&) = delete;
  [[nodiscard]] const std::string& str() const noexcept { return name_; }

 private:
  std::string name_;
};

inline EventStreamOptions options_for(const ShmName& name, std::uint64_t events = 64,
                                      std::uint64_t samples = 128) {
  EventStreamOptions o;
  o.name = name.str();
  o.geometry.event_capacity = events;
  o.geometry.sample_capacity = samples;
  return o;
}

// Runs `body` in a forked child; the child exits with body's return value (never returns into
// the test framework). Returns the child's pid.
template <class Body>
pid_t fork_child(Body body) {
  const pid_t pid = fork();
  if (pid == 0) {
    int rc = 99;
    try {
      rc = body();
    } catch (...) {
      rc = 98;
    }
    _exit(rc);
  }
  return pid;
}

// Waits for the child; its exit code, or -1 if it did not exit normally.
inline int wait_child(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace teleassist::ipc::test
