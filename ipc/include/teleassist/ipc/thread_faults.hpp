#pragma once
// No non-RT thread may take the process down. An exception that escapes a std::thread calls
// std::terminate: the RT thread dies mid-cycle with the drives enabled, and no safe stop runs.
// Every non-RT loop of the RT process (the status publisher, the DDS subscriptions, the event
// forwarder, the recorder) therefore runs its work through ThreadFaults::run(), which catches,
// counts and reports; the thread then degrades (backs off, stops writing a file) instead of
// dying. docs/safety.md "Non-RT threads".

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>
#include <utility>

namespace teleassist::ipc {

class ThreadFaults {
 public:
  // `thread_name` names the thread in the one line printed to stderr at its first fault.
  explicit ThreadFaults(std::string_view thread_name) noexcept {
    const std::size_t n = thread_name.size() < kText - 1 ? thread_name.size() : kText - 1;
    thread_name.copy(name_, n);
    name_[n] = '\0';
  }

  // Runs `work()`: true when it returned, false when it threw (counted; the first message kept
  // and printed once). Called by the owning thread only.
  template <class Work>
  bool run(Work&& work) noexcept {
    try {
      std::forward<Work>(work)();
      consecutive_.store(0, std::memory_order_relaxed);
      return true;
    } catch (const std::exception& e) {
      note(e.what());
    } catch (...) {
      note("unknown exception");
    }
    return false;
  }

  // Any thread.
  [[nodiscard]] std::uint64_t count() const noexcept {
    return count_.load(std::memory_order_relaxed);
  }
  // Faults in a row since the last successful run() (the degrade trigger).
  [[nodiscard]] std::uint64_t consecutive() const noexcept {
    return consecutive_.load(std::memory_order_relaxed);
  }
  // The first fault's message, "" when none.
  [[nodiscard]] std::string first_message() const {
    return has_message_.load(std::memory_order_acquire) ? std::string(message_) : std::string();
  }

 private:
  static constexpr std::size_t kText = 160;

  void note(const char* what) noexcept {
    if (count_.fetch_add(1, std::memory_order_relaxed) == 0) {
      std::snprintf(message_, sizeof message_, "%s", what);
      has_message_.store(true, std::memory_order_release);
      std::fprintf(stderr, "teleassist: %s thread: %s (counted; the thread carries on)\n", name_,
                   message_);
    }
    consecutive_.fetch_add(1, std::memory_order_relaxed);
  }

  char name_[kText] = {};
  char message_[kText] = {};
  std::atomic<bool> has_message_{false};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::uint64_t> consecutive_{0};
};

}  // namespace teleassist::ipc
