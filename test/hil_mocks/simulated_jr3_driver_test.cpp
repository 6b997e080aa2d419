// Jr3Sensor (drivers) ↔ SimulatedJr3 (hil_mocks) over a loopback bus, 1 ms per cycle of
// simulated time: start-up, thousands of cycles of streaming with the measured wrench equal to
// the set one within quantisation and noise, every injected fault detected within its configured
// number of cycles and recovered from where recovery is defined, and the cyclic exchange of both
// nodes allocation-free.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>

#include "alloc_counter.hpp"
#include "fixed_can_port.hpp"
#include "loopback_can_port.hpp"
#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/cia402_drive.hpp"
#include "teleassist/drivers/jr3_sensor.hpp"
#include "teleassist/hil_mocks/simulated_jr3.hpp"

namespace teleassist::hil_mocks {
namespace {

using drivers::Jr3Opcode;
using drivers::Jr3Sensor;
using drivers::Jr3SensorState;

constexpr std::int64_t kCycleNs = 1'000'000;
constexpr int kNode = 3;

// The shipped defaults: 100 Hz cutoff, 1 kHz, 0.1 s ACK timeout, 0.5 s settle, 5 stale cycles.
config::Jr3Parameters driver_params(int node_id = kNode) {
  config::Jr3Parameters p;
  p.node_id = node_id;
  return p;
}
constexpr int kAckTimeoutCycles = 100;
constexpr int kSettleCycles = 500;
constexpr int kStaleCycles = 5;
constexpr int kAttempts = 1 + drivers::kJr3DefaultAckRetries;

SimulatedJr3Parameters node_params(int node_id = kNode) {
  SimulatedJr3Parameters p;
  p.node_id = node_id;
  p.force_full_scale_n = {200.0, 200.0, 400.0};
  p.moment_full_scale_nm = {20.0, 20.0, 20.0};
  p.force_offset_n = {2.5, -1.0, 7.0};  // removed by the driver's ZERO_OFFS
  p.moment_offset_nm = {0.0, 0.1, -0.3};
  p.force_noise_n = 0.05;
  p.moment_noise_nm = 0.005;
  p.seed = 7;
  return p;
}

// Bounds on |measured − set| in steady state: the firmware filter (α = 1 − e^{−2π·100·0.001})
// leaves σ·√(α/(2−α)) ≈ 0.55 σ of the noise; 6 of those plus half a count.
constexpr double kForceTolN = 6 * 0.55 * 0.05 + 0.5 * 400.0 / 16384.0;
constexpr double kMomentTolNm = 6 * 0.55 * 0.005 + 0.5 * 200.0 / 163840.0;

struct Bench {
  explicit Bench(const config::Jr3Parameters& dp = driver_params(),
                 const SimulatedJr3Parameters& np = node_params())
      : sensor(dp), node(np), host_router(host_port), node_router(node_port) {
    test::LoopbackCanPort::connect(host_port, node_port);
    host_router.attach(sensor);
    node_router.attach(node);
  }
  // One 1 ms cycle: the node runs its firmware step, then the controller reads, acts, writes.
  void cycle() {
    now += kCycleNs;
    host_port.now_ns = now;
    node_port.now_ns = now;
    node.set_wrench(force_n, moment_nm);
    node_router.receive_all(now);
    node_router.transmit_all(now);
    host_router.receive_all(now);
    host_router.transmit_all(now);
  }
  // Cycles until `done` holds (checked after each cycle); the count, or -1 after max_cycles.
  int run_until(const std::function<bool()>& done, int max_cycles) {
    for (int i = 1; i <= max_cycles; ++i) {
      cycle();
      if (done()) return i;
    }
    return -1;
  }
  int run_until_running(int max_cycles = kSettleCycles + 20) {
    return run_until([this] { return sensor.state() == Jr3SensorState::running; }, max_cycles);
  }
  int run_until_valid(int max_cycles = kSettleCycles + 20) {
    return run_until([this] { return sensor.wrench_valid(); }, max_cycles);
  }
  void run(int cycles) {
    for (int i = 0; i < cycles; ++i) cycle();
  }
  void expect_measured_equals_set() const {
    const drivers::Jr3Wrench& w = sensor.wrench();
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(w.force_n[i], force_n[i], kForceTolN) << "f" << i << " at " << now;
      EXPECT_NEAR(w.moment_nm[i], moment_nm[i], kMomentTolNm) << "m" << i << " at " << now;
    }
  }
  const drivers::Jr3SensorCounters& counters() const { return sensor.status().counters; }

  test::LoopbackCanPort host_port{"test:host"};
  test::LoopbackCanPort node_port{"test:node"};
  Jr3Sensor sensor;
  SimulatedJr3 node;
  drivers::CanNodeRouter<4> host_router;
  drivers::CanNodeRouter<4> node_router;
  std::array<double, 3> force_n{};
  std::array<double, 3> moment_nm{};
  std::int64_t now = 0;
};

// A running bench with a first valid wrench.
void start(Bench& b) {
  ASSERT_GT(b.run_until_valid(), 0) << drivers::to_string(b.sensor.state());
}

TEST(SimulatedJr3Driver, StartsUpAndMeasuresTheSetWrenchForThousandsOfCycles) {
  Bench b;
  const int startup = b.run_until_running();
  ASSERT_GT(startup, 0);
  // Ping, start, two full-scale queries, settle, zero: settle time plus a few round trips.
  EXPECT_GE(startup, kSettleCycles);
  EXPECT_LE(startup, kSettleCycles + 12);
  EXPECT_EQ(b.sensor.status().force_full_scales, (std::array<std::uint16_t, 3>{200, 200, 400}));
  EXPECT_EQ(b.sensor.status().moment_full_scales, (std::array<std::uint16_t, 3>{200, 200, 200}));
  EXPECT_EQ(b.node.period_us(), 1000U);
  EXPECT_EQ(b.node.cutoff_centihz(), 10000);
  // The pairs right after the ZERO_OFFS ACK are dropped (they may carry the old offset).
  ASSERT_GT(b.run_until_valid(drivers::kJr3PairsDroppedAfterZero + 1), 0);
  EXPECT_EQ(b.counters().dropped_after_zero,
            static_cast<std::uint64_t>(drivers::kJr3PairsDroppedAfterZero));
  b.expect_measured_equals_set();  // the sensor offsets are zeroed away

  // Piecewise-constant wrenches, each held 500 cycles; checked once the filter has settled.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> frac(-0.8, 0.8);
  constexpr int kSegments = 10;
  constexpr int kHold = 500;
  std::uint16_t last_counter = b.sensor.wrench().counter;
  const std::uint64_t pairs_before = b.counters().pairs;
  std::array<double, 6> first_mean{};
  for (int s = 0; s < kSegments; ++s) {
    b.force_n = {200 * frac(rng), 200 * frac(rng), 400 * frac(rng)};
    b.moment_nm = {20 * frac(rng), 20 * frac(rng), 20 * frac(rng)};
    std::array<double, 6> error_sum{};
    for (int i = 0; i < kHold; ++i) {
      b.cycle();
      ASSERT_TRUE(b.sensor.wrench_valid());
      // A fresh pair every cycle; the counter counts sensor frames, 8 per 1 ms sample.
      EXPECT_EQ(b.sensor.wrench().counter, static_cast<std::uint16_t>(last_counter + 8));
      last_counter = b.sensor.wrench().counter;
      if (i < 20) continue;
      b.expect_measured_equals_set();
      for (std::size_t k = 0; k < 3; ++k) {
        error_sum[k] += b.sensor.wrench().force_n[k] - b.force_n[k];
        error_sum[k + 3] += b.sensor.wrench().moment_nm[k] - b.moment_nm[k];
      }
    }
    // The mean error is the same in every segment, whatever the load (so the scaling is
    // right); it is the noise in the one reading ZERO_OFFS captured, within 4 σ.
    for (std::size_t k = 0; k < 6; ++k) {
      const double mean = error_sum[k] / (kHold - 20);
      if (s == 0) first_mean[k] = mean;
      EXPECT_NEAR(mean, first_mean[k], k < 3 ? 0.02 : 0.002) << s << " " << k;
      EXPECT_NEAR(mean, 0.0, 4 * 0.55 * (k < 3 ? 0.05 : 0.005)) << s << " " << k;
    }
  }
  const drivers::Jr3SensorCounters& c = b.counters();
  EXPECT_EQ(c.pairs - pairs_before, static_cast<std::uint64_t>(kSegments * kHold));
  EXPECT_EQ(c.unpaired, 0U);
  EXPECT_EQ(c.malformed, 0U);
  EXPECT_EQ(c.ack_timeouts, 0U);
  EXPECT_EQ(c.stale_events, 0U);
  EXPECT_EQ(c.bootups, 1U);  // the node's power-up
  EXPECT_EQ(b.node.counters().malformed_commands, 0U);
}

TEST(SimulatedJr3Driver, SilenceIsStaleAfterStaleCyclesAndRecovers) {
  Bench b;
  start(b);
  b.run(10);
  b.node.set_silent(true);
  const int detected = b.run_until([&] { return b.sensor.status().stale; }, 100);
  EXPECT_EQ(detected, kStaleCycles);
  EXPECT_FALSE(b.sensor.wrench_valid());
  b.run(200);  // a long silence: stale, not a fault
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::running);
  EXPECT_EQ(b.counters().stale_events, 1U);
  b.node.set_silent(false);
  b.force_n = {10.0, 0.0, 0.0};
  EXPECT_EQ(b.run_until_valid(5), 1);
  b.run(20);
  b.expect_measured_equals_set();
}

// Issue 16 item 1: a frozen sensor keeps streaming the last pair with the same counter; the
// driver calls it stale after stale_cycles, exactly like silence.
TEST(SimulatedJr3Driver, AFrozenSensorIsStaleAfterStaleCyclesAndRecovers) {
  Bench b;
  start(b);
  b.run(10);
  b.node.set_frozen(true);
  const int detected = b.run_until([&] { return b.sensor.status().stale; }, 100);
  EXPECT_EQ(detected, kStaleCycles);
  EXPECT_FALSE(b.sensor.wrench_valid());
  EXPECT_GT(b.counters().repeated_pairs, 0U);
  b.node.set_frozen(false);
  EXPECT_EQ(b.run_until_valid(5), 1);
}

// Issue 16 items 2 and 6 end to end: START_SYNC on a bus with a SYNC producer gives one pair
// per SYNC, and a run-time zero does not publish the pair sampled with the old offset.
TEST(SimulatedJr3Driver, SyncAcquisitionStreamsOnePairPerSyncAndZeroesCleanly) {
  config::Jr3Parameters p = driver_params();
  p.acquisition = config::Jr3Acquisition::sync;
  SimulatedJr3Parameters np = node_params();
  np.force_noise_n = 0.0;
  np.moment_noise_nm = 0.0;
  Bench b(p, np);
  drivers::SyncProducer sync;
  b.host_router.attach(sync);
  start(b);
  EXPECT_EQ(b.node.mode(), SimulatedJr3Mode::sync);
  const auto pairs = b.counters().pairs;
  b.run(100);
  EXPECT_EQ(b.counters().pairs - pairs, 100U);
  // A load appears, then a run-time zero: no published wrench after the zero shows the old load.
  b.force_n = {30.0, 0.0, 0.0};
  b.run(200);
  ASSERT_TRUE(b.sensor.zero());
  const auto acks = b.counters().acks;
  bool acked = false;
  int published = 0;
  for (int i = 0; i < 20; ++i) {
    const auto before = b.counters().pairs;
    b.cycle();
    acked = acked || b.counters().acks > acks;
    if (acked && b.counters().pairs > before) {
      ++published;
      EXPECT_NEAR(b.sensor.wrench().force_n[0], 0.0, kForceTolN) << "pair " << published;
    }
  }
  EXPECT_GT(published, 0);
  b.run(100);
  EXPECT_NEAR(b.sensor.wrench().force_n[0], 0.0, kForceTolN);
  EXPECT_GE(b.counters().dropped_after_zero, 2U);
}

TEST(SimulatedJr3Driver, RebootMidRunReinitialisesAndRunsAgain) {
  Bench b;
  start(b);
  b.run(50);
  b.node.reboot();
  b.cycle();  // the BOOTUP arrives
  EXPECT_EQ(b.counters().bootups, 2U);
  EXPECT_NE(b.sensor.state(), Jr3SensorState::running);
  EXPECT_FALSE(b.sensor.wrench_valid());
  const int again = b.run_until_valid();
  ASSERT_GT(again, 0);
  EXPECT_LE(again, kSettleCycles + 12);
  EXPECT_EQ(b.counters().startups, 3U);  // construction, power-up BOOTUP, reboot BOOTUP
  b.force_n = {-50.0, 20.0, 100.0};
  b.moment_nm = {1.0, -2.0, 3.0};
  b.run(30);
  b.expect_measured_equals_set();  // re-zeroed: the lost firmware offset does not show
}

TEST(SimulatedJr3Driver, MalformedFramesAreCountedAndIgnored) {
  Bench b;
  start(b);
  b.force_n = {30.0, 0.0, 0.0};
  b.run(30);
  b.node.inject_malformed_forces(3);
  for (int i = 0; i < 50; ++i) {
    b.cycle();
    EXPECT_TRUE(b.sensor.wrench_valid());  // 3 < stale_cycles missing pairs
  }
  EXPECT_EQ(b.counters().malformed, 3U);
  EXPECT_EQ(b.counters().unpaired, 3U);  // their MOMENTS
  EXPECT_EQ(b.counters().stale_events, 0U);
  b.expect_measured_equals_set();
}

TEST(SimulatedJr3Driver, MismatchedCountersLeaveBothHalvesUnpaired) {
  Bench b;
  start(b);
  b.node.inject_counter_mismatch(2);
  b.run(10);
  EXPECT_EQ(b.counters().unpaired, 4U);
  EXPECT_TRUE(b.sensor.wrench_valid());
}

TEST(SimulatedJr3Driver, DroppedMomentsLeaveForcesUnpairedAndGoStale) {
  Bench b;
  start(b);
  b.node.drop_moments(4);
  b.run(10);
  EXPECT_EQ(b.counters().unpaired, 4U);
  EXPECT_EQ(b.counters().stale_events, 0U);
  b.node.drop_moments(20);
  const int detected = b.run_until([&] { return b.sensor.status().stale; }, 100);
  EXPECT_EQ(detected, kStaleCycles);
  EXPECT_EQ(b.run_until_valid(30), 16);
  EXPECT_EQ(b.counters().unpaired, 24U);
}

TEST(SimulatedJr3Driver, OverloadIsFlaggedAsSaturated) {
  Bench b;
  start(b);
  b.force_n = {150.0, -10.0, 0.0};
  b.run(20);
  EXPECT_FALSE(b.sensor.wrench().saturated);
  b.node.set_overload(true);
  b.cycle();
  EXPECT_TRUE(b.sensor.wrench().saturated);
  EXPECT_DOUBLE_EQ(b.sensor.wrench().force_n[0], 200.0);
  EXPECT_DOUBLE_EQ(b.sensor.wrench().force_n[1], -200.0);
  EXPECT_DOUBLE_EQ(b.sensor.wrench().force_n[2], 400.0);
  b.run(9);
  EXPECT_EQ(b.counters().saturated, 10U);
  b.node.set_overload(false);
  b.cycle();
  EXPECT_FALSE(b.sensor.wrench().saturated);
}

TEST(SimulatedJr3Driver, MissingAcksTimeOutRetryAndFaultThenRestartRecovers) {
  Bench b;
  b.node.set_ack_suppressed(true);
  const int faulted =
      b.run_until([&] { return b.sensor.state() == Jr3SensorState::fault; }, 10'000);
  ASSERT_GT(faulted, 0);
  EXPECT_LE(faulted, kAttempts * kAckTimeoutCycles + 2);
  EXPECT_EQ(b.counters().ack_timeouts, static_cast<std::uint64_t>(kAttempts));
  EXPECT_EQ(b.counters().retries, static_cast<std::uint64_t>(kAttempts - 1));
  EXPECT_EQ(b.sensor.status().fault_command, Jr3Opcode::get_state);
  b.run(1000);
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::fault);  // latched

  b.node.set_ack_suppressed(false);
  b.sensor.restart();
  EXPECT_GT(b.run_until_valid(), 0);
}

TEST(SimulatedJr3Driver, AMissingAckAtRunTimeFaultsAndANodeRebootRecovers) {
  Bench b;
  start(b);
  b.node.set_ack_suppressed(true);
  ASSERT_TRUE(b.sensor.set_filter(20.0));
  const int faulted =
      b.run_until([&] { return b.sensor.state() == Jr3SensorState::fault; }, 10'000);
  ASSERT_GT(faulted, 0);
  EXPECT_LE(faulted, kAttempts * kAckTimeoutCycles + 2);
  EXPECT_EQ(b.sensor.status().fault_command, Jr3Opcode::set_filter);
  EXPECT_FALSE(b.sensor.wrench_valid());
  EXPECT_EQ(b.node.cutoff_centihz(), 2000);  // executed, just never acknowledged

  b.node.set_ack_suppressed(false);
  b.node.reboot();
  EXPECT_GT(b.run_until_valid(), 0);
  EXPECT_EQ(b.node.cutoff_centihz(), 2000);  // the new cutoff went out with START_ASYNC
}

TEST(SimulatedJr3Driver, ASlowlyBootingNodeIsPickedUpByItsBootup) {
  SimulatedJr3Parameters np = node_params();
  np.boot_time_s = 0.25;  // longer than two ACK timeouts, shorter than all four
  Bench b(driver_params(), np);
  ASSERT_GT(b.run_until_valid(kSettleCycles + 300), 0);
  EXPECT_EQ(b.counters().ack_timeouts, 2U);
  EXPECT_EQ(b.counters().bootups, 1U);
  EXPECT_EQ(b.counters().faults, 0U);
  EXPECT_GT(b.node.counters().ignored_while_booting, 0U);
}

TEST(SimulatedJr3Driver, SetFilterAndZeroAtRunTime) {
  Bench b;
  start(b);
  ASSERT_TRUE(b.sensor.set_filter(25.0));
  b.run(3);
  EXPECT_EQ(b.node.cutoff_centihz(), 2500);
  b.force_n = {40.0, 0.0, 0.0};
  b.run(200);
  b.expect_measured_equals_set();
  ASSERT_TRUE(b.sensor.zero());  // re-zero under the 40 N load
  b.run(5);
  EXPECT_NEAR(b.sensor.wrench().force_n[0], 0.0, kForceTolN);
  EXPECT_EQ(b.counters().ack_timeouts, 0U);
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::running);
}

TEST(SimulatedJr3Driver, TwoSensorsOnOneBusEachGetOnlyTheirFrames) {
  test::LoopbackCanPort host_port{"test:host"};
  test::LoopbackCanPort node_port{"test:node"};
  test::LoopbackCanPort::connect(host_port, node_port);
  Jr3Sensor master(driver_params(3));
  Jr3Sensor slave(driver_params(5));
  SimulatedJr3 master_node(node_params(3));
  SimulatedJr3Parameters sp = node_params(5);
  sp.seed = 8;
  SimulatedJr3 slave_node(sp);
  drivers::CanNodeRouter<4> host(host_port);
  drivers::CanNodeRouter<4> nodes(node_port);
  host.attach(master);
  host.attach(slave);
  nodes.attach(master_node);
  nodes.attach(slave_node);
  std::int64_t now = 0;
  for (int i = 0; i < kSettleCycles + 100; ++i) {
    now += kCycleNs;
    host_port.now_ns = node_port.now_ns = now;
    if (i > kSettleCycles + 20) {
      master_node.set_wrench({10.0, 0.0, 0.0}, {0.0, 0.0, 1.0});
      slave_node.set_wrench({-80.0, 0.0, 0.0}, {0.0, 0.0, -2.0});
    }
    nodes.receive_all(now);
    nodes.transmit_all(now);
    host.receive_all(now);
    host.transmit_all(now);
  }
  ASSERT_TRUE(master.wrench_valid());
  ASSERT_TRUE(slave.wrench_valid());
  EXPECT_NEAR(master.wrench().force_n[0], 10.0, kForceTolN);
  EXPECT_NEAR(slave.wrench().force_n[0], -80.0, kForceTolN);
  EXPECT_NEAR(master.wrench().moment_nm[2], 1.0, kMomentTolNm);
  EXPECT_NEAR(slave.wrench().moment_nm[2], -2.0, kMomentTolNm);
  EXPECT_EQ(host.counters().unclaimed, 0U);
  EXPECT_EQ(nodes.counters().unclaimed, 0U);
  EXPECT_EQ(master.status().counters.malformed + slave.status().counters.malformed, 0U);
  EXPECT_EQ(master.status().counters.unpaired + slave.status().counters.unpaired, 0U);
}

// Both nodes' cyclic code — start-up, streaming, faults and recoveries — on preallocated ports:
// not one allocation in 3000 cycles.
TEST(SimulatedJr3Driver, CyclicExchangeAllocatesNothing) {
  test::FixedCanPort<64> host_port;
  test::FixedCanPort<64> node_port;
  config::Jr3Parameters dp = driver_params();
  dp.settle_s = 0.05;
  Jr3Sensor sensor(dp);
  SimulatedJr3 node(node_params());
  drivers::CanNodeRouter<4> host(host_port);
  drivers::CanNodeRouter<4> nodes(node_port);
  host.attach(sensor);
  nodes.attach(node);
  std::int64_t now = 0;
  const test::AllocationCounter allocations;
  for (int i = 0; i < 3000; ++i) {
    now += kCycleNs;
    node.set_wrench({std::sin(1e-3 * i), 0.0, 0.0}, {0.0, 0.0, 0.0});
    if (i == 400) node.inject_malformed_forces(2);
    if (i == 500) node.drop_moments(10);
    if (i == 800) node.set_overload(true);
    if (i == 900) node.set_overload(false);
    if (i == 1000) node.reboot();
    if (i == 1500) {
      node.set_ack_suppressed(true);
      sensor.set_filter(10.0);
    }
    if (i == 2200) {
      node.set_ack_suppressed(false);
      sensor.restart();
    }
    nodes.receive_all(now);
    nodes.transmit_all(now);
    node_port.forward(host_port, now);
    host.receive_all(now);
    host.transmit_all(now);
    host_port.forward(node_port, now);
  }
  EXPECT_EQ(allocations.count(), 0U);
  const drivers::Jr3SensorCounters& c = sensor.status().counters;
  EXPECT_EQ(c.malformed, 2U);
  EXPECT_EQ(c.unpaired, 12U);
  EXPECT_EQ(c.stale_events, 1U);
  EXPECT_EQ(c.saturated, 100U);
  EXPECT_EQ(c.bootups, 2U);
  EXPECT_EQ(c.faults, 1U);
  EXPECT_TRUE(sensor.wrench_valid());
}

}  // namespace
}  // namespace teleassist::hil_mocks
