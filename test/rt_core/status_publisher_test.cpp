// StatusPublisher (status_publisher.hpp): a publish that throws — the DDS writer's DdsError, or
// anything else — is caught and counted, the thread degrades to one attempt per second after
// kDegradeAfter failures in a row and recovers when a publish succeeds; the process lives on.
#include "teleassist/rt_core/status_publisher.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

#include "teleassist/config/loader.hpp"
#include "teleassist/drivers/can_clock.hpp"

namespace teleassist::rt_core {
namespace {

using namespace std::chrono_literals;

config::Configuration mem_configuration(const std::string& prefix) {
  auto c = config::load_configuration(std::string(TELEASSIST_SOURCE_DIR) +
                                      "/config/sliding_object_1dof.yaml");
  for (auto& b : c.can.buses) b.uri = "mem:" + prefix + "-" + b.name;
  return c;
}

template <class Done>
bool eventually(Done done, std::chrono::milliseconds limit = 5000ms) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

TEST(StatusPublisher, AThrowingPublishIsCountedAndNeverEndsTheProcess) {
  const auto config = mem_configuration("status-throw");
  drivers::ManualCanClock clock(1'000'000'000);
  Controller controller(config, clock, nullptr, 16);
  CycleStatistics statistics(1'000'000);
  std::atomic<bool> failing{true};
  std::atomic<std::uint64_t> delivered{0};
  StatusPublisher publisher(
      [&](const ipc::RtStatus&) {
        // What Writer::write does when dds_write fails.
        if (failing.load()) throw std::runtime_error("dds_write: Error (injected)");
        delivered.fetch_add(1);
      },
      controller, statistics, 1000.0);
  ASSERT_TRUE(eventually([&] { return publisher.faults().count() >= 3; }));
  EXPECT_EQ(publisher.published(), 0U);
  EXPECT_NE(publisher.faults().first_message().find("injected"), std::string::npos);
  ASSERT_TRUE(eventually([&] { return publisher.degraded(); }));
  // Degraded: about one attempt per second, not one per millisecond.
  const auto attempts = publisher.attempts();
  std::this_thread::sleep_for(200ms);
  EXPECT_LE(publisher.attempts(), attempts + 1);
  // The writer works again: the next attempt publishes and the thread is back at full rate.
  failing.store(false);
  ASSERT_TRUE(eventually([&] { return delivered.load() >= 5; }, 5000ms));
  EXPECT_FALSE(publisher.degraded());
}

TEST(StatusPublisher, ANonStandardExceptionIsCaughtToo) {
  const auto config = mem_configuration("status-int");
  drivers::ManualCanClock clock(1'000'000'000);
  Controller controller(config, clock, nullptr, 16);
  CycleStatistics statistics(1'000'000);
  StatusPublisher publisher([](const ipc::RtStatus&) { throw 42; }, controller, statistics, 500.0);
  ASSERT_TRUE(eventually([&] { return publisher.faults().count() >= 2; }));
  EXPECT_EQ(publisher.faults().first_message(), "unknown exception");
}

TEST(StatusPublisher, PublishesTheControllerCounters) {
  const auto config = mem_configuration("status-ok");
  drivers::ManualCanClock clock(1'000'000'000);
  Controller controller(config, clock, nullptr, 16);
  CycleStatistics statistics(1'000'000);
  std::atomic<std::uint64_t> last_sequence{0};
  StatusPublisher publisher([&](const ipc::RtStatus& m) { last_sequence.store(m.sequence); },
                            controller, statistics, 1000.0);
  ASSERT_TRUE(eventually([&] { return last_sequence.load() >= 3; }));
  EXPECT_EQ(publisher.faults().count(), 0U);
  EXPECT_THROW(StatusPublisher([](const ipc::RtStatus&) {}, controller, statistics, 0.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace teleassist::rt_core
