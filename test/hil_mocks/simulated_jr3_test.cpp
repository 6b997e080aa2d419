// SimulatedJr3 on its own (the test is the host): boot-up, ACKs, full scales, streaming period
// and counter, quantisation and saturation, zero offset, the first-order filter, RESET, noise,
// and every fault injection at the frame level.
#include "teleassist/hil_mocks/simulated_jr3.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "loopback_can_port.hpp"
#include "teleassist/drivers/can_node.hpp"

namespace teleassist::hil_mocks {
namespace {

using drivers::CanFrame;
using drivers::CanIo;
using drivers::Jr3AckState;
using drivers::Jr3Decoded;
using drivers::Jr3Message;
using drivers::Jr3Opcode;
using ::testing::HasSubstr;

constexpr std::int64_t kCycleNs = 1'000'000;
constexpr std::uint8_t kNode = 9;

SimulatedJr3Parameters quiet_params() {
  SimulatedJr3Parameters p;
  p.node_id = kNode;
  p.force_full_scale_n = {200.0, 200.0, 400.0};
  p.moment_full_scale_nm = {20.0, 20.0, 10.5};
  p.force_noise_n = 0.0;
  p.moment_noise_nm = 0.0;
  return p;
}

struct NodeBench {
  explicit NodeBench(const SimulatedJr3Parameters& p = quiet_params()) : node(p), router(bus) {
    test::LoopbackCanPort::connect(host, bus);
    router.attach(node);
  }
  void cycle() {
    now += kCycleNs;
    host.now_ns = now;
    bus.now_ns = now;
    router.receive_all(now);
    router.transmit_all(now);
  }
  void command(const Jr3Message& m) { ASSERT_EQ(host.send(drivers::encode_jr3(m)), CanIo::ok); }
  std::vector<Jr3Decoded> received() {
    std::vector<Jr3Decoded> out;
    CanFrame f;
    while (host.receive(f) == CanIo::ok) out.push_back(drivers::decode_jr3(f));
    return out;
  }
  std::vector<CanFrame> received_frames() {
    std::vector<CanFrame> out;
    CanFrame f;
    while (host.receive(f) == CanIo::ok) out.push_back(f);
    return out;
  }
  // Boots and starts streaming every cycle (cutoff 0 = filter off unless given).
  void boot_and_start(std::uint16_t cutoff = 0, std::uint32_t period_us = 1000) {
    cycle();  // BOOTUP
    command(drivers::jr3_start_async(kNode, cutoff, period_us));
    cycle();  // ACK
    (void)received();
  }
  // The last FORCES and MOMENTS values received this cycle.
  std::pair<Jr3Message, Jr3Message> sample() {
    cycle();
    Jr3Message f;
    Jr3Message m;
    for (const Jr3Decoded& d : received()) {
      EXPECT_TRUE(d.ok());
      if (d.message.opcode == Jr3Opcode::forces) f = d.message;
      if (d.message.opcode == Jr3Opcode::moments) m = d.message;
    }
    return {f, m};
  }

  test::LoopbackCanPort host{"test:host"};
  test::LoopbackCanPort bus{"test:node"};
  SimulatedJr3 node;
  drivers::CanNodeRouter<2> router;
  std::int64_t now = 0;
};

void expect_rejected(const std::function<void(SimulatedJr3Parameters&)>& mutate,
                     const std::string& field) {
  SimulatedJr3Parameters p = quiet_params();
  mutate(p);
  try {
    SimulatedJr3 n(p);
    ADD_FAILURE() << field << " accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(field));
  }
}

TEST(SimulatedJr3, RejectsImpossibleParameters) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  expect_rejected([](auto& p) { p.node_id = 0; }, "node_id");
  expect_rejected([](auto& p) { p.node_id = 128; }, "node_id");
  expect_rejected([](auto& p) { p.force_full_scale_n[1] = 0.2; }, "force_full_scale_n");
  expect_rejected([](auto& p) { p.force_full_scale_n[0] = 70000.0; }, "force_full_scale_n");
  expect_rejected([](auto& p) { p.moment_full_scale_nm[2] = 0.01; }, "moment_full_scale_nm");
  expect_rejected([](auto& p) { p.moment_full_scale_nm[2] = 7000.0; }, "moment_full_scale_nm");
  expect_rejected([=](auto& p) { p.force_offset_n[0] = kNaN; }, "force_offset_n");
  expect_rejected([=](auto& p) { p.moment_offset_nm[0] = kNaN; }, "moment_offset_nm");
  expect_rejected([](auto& p) { p.force_noise_n = -1.0; }, "force_noise_n");
  expect_rejected([](auto& p) { p.moment_noise_nm = -1.0; }, "moment_noise_nm");
  expect_rejected([](auto& p) { p.boot_time_s = -1.0; }, "boot_time_s");
}

TEST(SimulatedJr3, FullScalesAreStoredAsTheFirmwareSendsThem) {
  const SimulatedJr3 node(quiet_params());
  EXPECT_EQ(node.force_full_scales(), (std::array<std::uint16_t, 3>{200, 200, 400}));
  EXPECT_EQ(node.moment_full_scales(), (std::array<std::uint16_t, 3>{200, 200, 105}));
}

TEST(SimulatedJr3, SendsBootupAfterTheBootTimeAndIgnoresCommandsUntilThen) {
  SimulatedJr3Parameters p = quiet_params();
  p.boot_time_s = 0.005;
  NodeBench b(p);
  b.command(drivers::jr3_command(Jr3Opcode::get_state, kNode));
  for (int i = 1; i <= 5; ++i) {
    b.cycle();
    EXPECT_TRUE(b.received().empty()) << i;
  }
  b.cycle();  // 5 ms after the first cycle
  const std::vector<Jr3Decoded> r = b.received();
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(r[0].message, drivers::jr3_command(Jr3Opcode::bootup, kNode));
  EXPECT_EQ(b.node.counters().ignored_while_booting, 1U);
  EXPECT_EQ(b.node.counters().bootups, 1U);
  EXPECT_EQ(b.node.mode(), SimulatedJr3Mode::stopped);
}

TEST(SimulatedJr3, AcknowledgesEveryCommandNotInitialisedUntilStarted) {
  NodeBench b;
  b.cycle();
  (void)b.received();
  b.command(drivers::jr3_command(Jr3Opcode::get_state, kNode));
  b.command(drivers::jr3_command(Jr3Opcode::get_fs_forces, kNode));
  b.command(drivers::jr3_command(Jr3Opcode::get_fs_moments, kNode));
  b.command(drivers::jr3_command(Jr3Opcode::zero_offsets, kNode));
  b.command(drivers::jr3_set_filter(kNode, 100));
  b.command(drivers::jr3_start_sync(kNode, 200));
  b.command(drivers::jr3_command(Jr3Opcode::get_state, kNode));
  b.command(drivers::jr3_command(Jr3Opcode::stop, kNode));
  b.command(drivers::jr3_sync());  // not acknowledged (and not accepted: the node is stopped)
  b.cycle();
  const std::vector<Jr3Decoded> r = b.received();
  ASSERT_EQ(r.size(), 8U);
  const auto ni = Jr3AckState::not_initialised;
  const auto ready = Jr3AckState::ready;
  EXPECT_EQ(r[0].message, drivers::jr3_ack(kNode, ni));
  EXPECT_EQ(r[1].message, drivers::jr3_ack_full_scales(kNode, ni, {200, 200, 400}));
  EXPECT_EQ(r[2].message, drivers::jr3_ack_full_scales(kNode, ni, {200, 200, 105}));
  EXPECT_EQ(r[3].message, drivers::jr3_ack(kNode, ni));
  EXPECT_EQ(r[4].message, drivers::jr3_ack(kNode, ni));
  EXPECT_EQ(r[5].message, drivers::jr3_ack(kNode, ready));  // START
  EXPECT_EQ(r[6].message, drivers::jr3_ack(kNode, ready));
  EXPECT_EQ(r[7].message, drivers::jr3_ack(kNode, ready));  // STOP: still initialised
  EXPECT_EQ(b.node.counters().commands, 8U);
  EXPECT_EQ(b.router.counters().unclaimed, 1U);  // the SYNC
}

TEST(SimulatedJr3, MalformedCommandsAreCountedAndNotAnswered) {
  NodeBench b;
  b.cycle();
  (void)b.received();
  CanFrame short_start = drivers::encode_jr3(drivers::jr3_start_async(kNode, 1, 1000));
  short_start.length = 3;
  ASSERT_EQ(b.host.send(short_start), CanIo::ok);
  b.cycle();
  EXPECT_TRUE(b.received().empty());
  EXPECT_EQ(b.node.counters().malformed_commands, 1U);
  EXPECT_EQ(b.node.mode(), SimulatedJr3Mode::stopped);
}

TEST(SimulatedJr3, AcceptsOnlyCommandsForItsNode) {
  NodeBench b;
  const SimulatedJr3& n = b.node;
  EXPECT_TRUE(n.accepts(drivers::encode_jr3(drivers::jr3_command(Jr3Opcode::reset, kNode))));
  EXPECT_FALSE(n.accepts(drivers::encode_jr3(drivers::jr3_command(Jr3Opcode::reset, 8))));
  EXPECT_FALSE(n.accepts(drivers::encode_jr3(drivers::jr3_forces(kNode, {}, 0))));
  EXPECT_FALSE(n.accepts(drivers::encode_jr3(drivers::jr3_ack(kNode, Jr3AckState::ready))));
  EXPECT_FALSE(n.accepts(drivers::encode_jr3(drivers::jr3_sync())));  // not in sync mode
}

// The frame counter counts the sensor's frames (8 kHz), not the samples sent.
TEST(SimulatedJr3, StreamsAtThePeriodWithTheSensorFrameCounter) {
  NodeBench b;
  b.boot_and_start(0, 2000);  // every 2 ms
  std::vector<Jr3Decoded> all;
  for (int i = 0; i < 20; ++i) {
    b.cycle();
    for (const Jr3Decoded& d : b.received()) all.push_back(d);
  }
  ASSERT_EQ(all.size(), 20U);  // 10 samples × (FORCES, MOMENTS)
  for (std::size_t i = 0; i < all.size(); i += 2) {
    ASSERT_TRUE(all[i].ok());
    EXPECT_EQ(all[i].message.opcode, Jr3Opcode::forces);
    EXPECT_EQ(all[i + 1].message.opcode, Jr3Opcode::moments);
    EXPECT_EQ(all[i + 1].message.counter, all[i].message.counter);
    if (i >= 2) {  // 2 ms × 8 kHz
      EXPECT_EQ(static_cast<std::uint16_t>(all[i].message.counter - all[i - 2].message.counter),
                16);
    }
  }
  b.command(drivers::jr3_command(Jr3Opcode::stop, kNode));
  b.cycle();
  EXPECT_EQ(b.received().size(), 1U);  // the ACK only
  for (int i = 0; i < 5; ++i) b.cycle();
  EXPECT_TRUE(b.received().empty());
}

TEST(SimulatedJr3, SynchronousModeAnswersEverySync) {
  NodeBench b;
  b.cycle();
  b.command(drivers::jr3_start_sync(kNode, 0));
  b.cycle();
  (void)b.received();
  for (int i = 0; i < 5; ++i) b.cycle();
  EXPECT_TRUE(b.received().empty());
  b.command(drivers::jr3_sync());
  b.cycle();
  const std::vector<Jr3Decoded> r = b.received();
  ASSERT_EQ(r.size(), 2U);
  EXPECT_EQ(r[0].message.opcode, Jr3Opcode::forces);
  EXPECT_EQ(r[1].message.opcode, Jr3Opcode::moments);
  EXPECT_EQ(r[0].message.counter, b.node.frame_counter());
  // SYNCs within one firmware loop set one flag: one pair.
  b.command(drivers::jr3_sync());
  b.command(drivers::jr3_sync());
  b.cycle();
  EXPECT_EQ(b.received().size(), 2U);
}

// main.cpp answers a SYNC whenever acquisition runs, in START_ASYNC mode too: on a bus with a
// SYNC producer an async JR3 sends its periodic pairs and one more per SYNC.
TEST(SimulatedJr3, AsyncModeAnswersEverySyncToo) {
  NodeBench b;
  b.boot_and_start(0, 1000);
  EXPECT_EQ(b.received().size(), 0U);
  b.cycle();
  EXPECT_EQ(b.received().size(), 2U);  // the periodic pair
  b.command(drivers::jr3_sync());
  b.cycle();
  EXPECT_EQ(b.received().size(), 4U);  // and the SYNC's
  EXPECT_EQ(b.node.counters().sync_answers, 1U);
  b.command(drivers::jr3_command(Jr3Opcode::stop, kNode));
  b.cycle();
  (void)b.received();
  b.command(drivers::jr3_sync());
  b.cycle();
  EXPECT_TRUE(b.received().empty());  // stopped: no acquisition, no answer
}

// Cable or sensor power lost: the frame read blocks, the async thread keeps sending the last
// values with the same counter.
TEST(SimulatedJr3, AFrozenSensorRepeatsTheLastPairWithTheSameCounter) {
  NodeBench b;
  b.boot_and_start();
  b.node.set_wrench({10.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  const auto [f0, m0] = b.sample();
  b.node.set_frozen(true);
  b.node.set_wrench({50.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  for (int i = 0; i < 20; ++i) {
    const auto [f, m] = b.sample();
    EXPECT_EQ(f.counter, f0.counter);
    EXPECT_EQ(m.counter, f0.counter);
    EXPECT_EQ(f.values, f0.values);
  }
  b.node.set_frozen(false);
  const auto [f1, m1] = b.sample();
  EXPECT_NE(f1.counter, f0.counter);
  EXPECT_EQ(f1.values[0], std::lround(50.0 * 16384 / 200));
}

TEST(SimulatedJr3, QuantisesToCountsAndSaturatesAtFullScale) {
  NodeBench b;
  b.boot_and_start();
  b.node.set_wrench({10.0, -300.0, 1000.0}, {5.0, -0.001, 10.5});
  const auto [f, m] = b.sample();
  // raw = round(value·16384/FS) for forces, round(value·163840/FS) for moments.
  EXPECT_EQ(f.values, (std::array<std::int16_t, 3>{819, -16384, 16384}));
  EXPECT_EQ(m.values, (std::array<std::int16_t, 3>{4096, -1, 16384}));
  EXPECT_EQ(b.node.counters().saturated_samples, 1U);
  b.node.set_wrench({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  (void)b.sample();
  EXPECT_EQ(b.node.counters().saturated_samples, 1U);
}

TEST(SimulatedJr3, ZeroOffsetsRemovesTheReadingAtThatMoment) {
  SimulatedJr3Parameters p = quiet_params();
  p.force_offset_n = {3.0, 0.0, -8.0};
  p.moment_offset_nm = {0.5, 0.0, 0.0};
  NodeBench b(p);
  b.boot_and_start();
  auto [f, m] = b.sample();
  EXPECT_EQ(f.values[0], std::lround(3.0 * 16384 / 200));
  EXPECT_EQ(f.values[2], std::lround(-8.0 * 16384 / 400));
  EXPECT_EQ(m.values[0], std::lround(0.5 * 163840 / 200));
  b.command(drivers::jr3_command(Jr3Opcode::zero_offsets, kNode));
  // The ACK goes out first, then the pair read before the offset applied: still offset.
  b.cycle();
  const std::vector<Jr3Decoded> r = b.received();
  ASSERT_EQ(r.size(), 3U);
  EXPECT_EQ(r[0].message.opcode, Jr3Opcode::ack);
  EXPECT_EQ(r[1].message.opcode, Jr3Opcode::forces);
  EXPECT_EQ(r[1].message.values[0], std::lround(3.0 * 16384 / 200));
  std::tie(f, m) = b.sample();
  EXPECT_EQ(f.values, (std::array<std::int16_t, 3>{0, 0, 0}));
  EXPECT_EQ(m.values, (std::array<std::int16_t, 3>{0, 0, 0}));
  b.node.set_wrench({20.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  std::tie(f, m) = b.sample();
  EXPECT_EQ(f.values[0], std::lround(20.0 * 16384 / 200));
}

TEST(SimulatedJr3, FilterIsFirstOrderAtTheCommandedCutoff) {
  NodeBench b;
  b.boot_and_start(1000);  // 10 Hz
  (void)b.sample();
  b.node.set_wrench({100.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * 10.0 * 0.001);
  for (int n = 1; n <= 50; ++n) {
    (void)b.sample();
    EXPECT_NEAR(b.node.output()[0], 100.0 * (1.0 - std::pow(1.0 - alpha, n)), 1e-9) << n;
  }
  // SET_FILTER to 100 Hz: the remaining error decays with the new constant.
  b.command(drivers::jr3_set_filter(kNode, 10000));
  const double before = 100.0 - b.node.output()[0];
  (void)b.sample();
  const double alpha100 = 1.0 - std::exp(-2.0 * std::numbers::pi * 100.0 * 0.001);
  EXPECT_NEAR(100.0 - b.node.output()[0], before * (1.0 - alpha100), 1e-9);
  EXPECT_EQ(b.node.cutoff_centihz(), 10000);
}

// main.cpp: RESET re-reads the calibration and is answered by an ACK only; no BOOTUP follows
// and acquisition goes on.
TEST(SimulatedJr3, ResetIsAnsweredByAnAckOnly) {
  NodeBench b;
  b.boot_and_start();
  b.command(drivers::jr3_command(Jr3Opcode::reset, kNode));
  b.cycle();
  std::vector<Jr3Decoded> r = b.received();
  ASSERT_EQ(r.size(), 3U);  // the ACK, then this cycle's pair
  EXPECT_EQ(r[0].message, drivers::jr3_ack(kNode, Jr3AckState::ready));
  for (int i = 0; i < 5; ++i) b.cycle();
  for (const Jr3Decoded& d : b.received()) EXPECT_NE(d.message.opcode, Jr3Opcode::bootup);
  EXPECT_EQ(b.node.counters().bootups, 1U);
  EXPECT_TRUE(b.node.initialised());
  EXPECT_EQ(b.node.mode(), SimulatedJr3Mode::async);
}

TEST(SimulatedJr3, NoiseIsGaussianWithTheConfiguredDeviationAndSeeded) {
  SimulatedJr3Parameters p = quiet_params();
  p.force_noise_n = 2.0;  // ≫ the 0.012 N quantum
  p.seed = 42;
  NodeBench a(p);
  NodeBench same(p);
  p.seed = 43;
  NodeBench other(p);
  for (NodeBench* b : {&a, &same, &other}) b->boot_and_start();  // filter off
  double sum = 0.0;
  double sum2 = 0.0;
  bool all_equal = true;
  bool any_different = false;
  constexpr int kSamples = 5000;
  for (int i = 0; i < kSamples; ++i) {
    const auto [fa, ma] = a.sample();
    const auto [fs, ms] = same.sample();
    const auto [fo, mo] = other.sample();
    all_equal = all_equal && fa == fs;
    any_different = any_different || fa.values != fo.values;
    const double x = drivers::jr3_force_n(fa.values[0], 200);
    sum += x;
    sum2 += x * x;
  }
  EXPECT_TRUE(all_equal);
  EXPECT_TRUE(any_different);
  const double mean = sum / kSamples;
  const double stddev = std::sqrt(sum2 / kSamples - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.1);  // 5 standard errors
  EXPECT_NEAR(stddev, 2.0, 0.1);
}

TEST(SimulatedJr3, SilenceStopsEverythingButTheCounterRuns) {
  NodeBench b;
  b.boot_and_start();
  const auto [f0, m0] = b.sample();
  b.node.set_silent(true);
  b.command(drivers::jr3_command(Jr3Opcode::get_state, kNode));
  for (int i = 0; i < 10; ++i) b.cycle();
  EXPECT_TRUE(b.received().empty());
  b.node.set_silent(false);
  const auto [f, m] = b.sample();
  // 11 ms of sensor frames at 8 kHz; samples 1–10 were taken but not sent.
  EXPECT_EQ(static_cast<std::uint16_t>(f.counter - f0.counter), 88);
}

TEST(SimulatedJr3, SuppressedAcksStillExecuteTheCommand) {
  NodeBench b;
  b.cycle();
  b.node.set_ack_suppressed(true);
  b.command(drivers::jr3_start_async(kNode, 0, 1000));
  b.cycle();
  (void)b.received();
  b.cycle();
  const std::vector<Jr3Decoded> r = b.received();
  ASSERT_EQ(r.size(), 2U);
  EXPECT_EQ(r[0].message.opcode, Jr3Opcode::forces);
  EXPECT_EQ(b.node.counters().acks_dropped, 1U);
}

TEST(SimulatedJr3, InjectedMalformedForcesHaveFiveBytes) {
  NodeBench b;
  b.boot_and_start();
  b.node.inject_malformed_forces(2);
  for (int i = 0; i < 3; ++i) {
    b.cycle();
    const std::vector<CanFrame> r = b.received_frames();
    ASSERT_EQ(r.size(), 2U);
    EXPECT_EQ(r[0].length, i < 2 ? 5 : 8) << i;
    EXPECT_EQ(r[1].length, 8);
  }
}

TEST(SimulatedJr3, InjectedCounterMismatchAndDroppedMoments) {
  NodeBench b;
  b.boot_and_start();
  b.node.inject_counter_mismatch(1);
  b.cycle();
  std::vector<Jr3Decoded> r = b.received();
  ASSERT_EQ(r.size(), 2U);
  EXPECT_NE(r[0].message.counter, r[1].message.counter);
  b.node.drop_moments(2);
  for (int i = 0; i < 2; ++i) {
    b.cycle();
    r = b.received();
    ASSERT_EQ(r.size(), 1U);
    EXPECT_EQ(r[0].message.opcode, Jr3Opcode::forces);
  }
  b.cycle();
  EXPECT_EQ(b.received().size(), 2U);
}

TEST(SimulatedJr3, OverloadSaturatesEveryChannel) {
  NodeBench b;
  b.boot_and_start();
  b.node.set_wrench({1.0, -1.0, 0.0}, {0.0, 0.0, -1.0});
  b.node.set_overload(true);
  const auto [f, m] = b.sample();
  EXPECT_EQ(f.values, (std::array<std::int16_t, 3>{16384, -16384, 16384}));
  EXPECT_EQ(m.values, (std::array<std::int16_t, 3>{16384, 16384, -16384}));
  b.node.set_overload(false);
  const auto [f2, m2] = b.sample();
  EXPECT_EQ(f2.values[0], std::lround(1.0 * 16384 / 200));
}

TEST(SimulatedJr3, RebootMidRunSendsBootupAndStopsStreaming) {
  NodeBench b;
  b.boot_and_start();
  (void)b.sample();
  b.node.reboot();
  b.cycle();
  const std::vector<Jr3Decoded> r = b.received();
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(r[0].message.opcode, Jr3Opcode::bootup);
  for (int i = 0; i < 5; ++i) b.cycle();
  EXPECT_TRUE(b.received().empty());
  EXPECT_EQ(b.node.counters().bootups, 2U);
}

}  // namespace
}  // namespace teleassist::hil_mocks
