// Jr3Sensor against a scripted node (the test plays the firmware over a LoopbackCanPort): the
// start-up sequence, ACK timeouts/retries/fault, pairing, staleness, BOOTUP, run-time requests,
// malformed frames, and allocation-free cyclic operation.
#include "teleassist/drivers/jr3_sensor.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "fixed_can_port.hpp"
#include "loopback_can_port.hpp"
#include "teleassist/drivers/can_node.hpp"

namespace teleassist::drivers {
namespace {

using ::testing::HasSubstr;

constexpr std::int64_t kCycleNs = 1'000'000;  // 1 kHz
constexpr std::uint8_t kNode = 3;
constexpr std::array<std::uint16_t, 3> kForceFs{200, 200, 400};
constexpr std::array<std::uint16_t, 3> kMomentFs{200, 200, 100};  // 20, 20, 10 N·m

config::Jr3Parameters test_params() {
  config::Jr3Parameters p;
  p.node_id = kNode;
  p.cutoff_hz = 100.0;
  p.sample_period_s = 0.001;
  p.ack_timeout_s = 0.010;  // 10 cycles
  p.settle_s = 0.020;       // 20 cycles
  p.stale_cycles = 5;
  return p;
}

// The driver on one side of a loopback pair; the test is the node on the other side.
struct Bench {
  explicit Bench(const config::Jr3Parameters& p = test_params(), int retries = 3)
      : sensor(p, retries), router(host) {
    test::LoopbackCanPort::connect(host, node);
    router.attach(sensor);
  }
  void cycle() {
    now += kCycleNs;
    host.now_ns = now;
    node.now_ns = now;
    router.receive_all(now);
    router.transmit_all(now);
  }
  // Commands the driver sent since the last call.
  std::vector<Jr3Message> commands() {
    std::vector<Jr3Message> out;
    CanFrame f;
    while (node.receive(f) == CanIo::ok) {
      const Jr3Decoded d = decode_jr3(f);
      EXPECT_TRUE(d.ok()) << "driver sent a malformed frame, ID " << f.id;
      out.push_back(d.message);
    }
    return out;
  }
  void reply(const Jr3Message& m) { ASSERT_EQ(node.send(encode_jr3(m)), CanIo::ok); }
  void reply_frame(const CanFrame& f) { ASSERT_EQ(node.send(f), CanIo::ok); }
  // The firmware's answer to a command.
  void answer(const Jr3Message& cmd) {
    switch (cmd.opcode) {
      case Jr3Opcode::get_state:
        reply(jr3_ack(kNode, Jr3AckState::not_initialised));
        break;
      case Jr3Opcode::get_fs_forces:
        reply(jr3_ack_full_scales(kNode, Jr3AckState::ready, kForceFs));
        break;
      case Jr3Opcode::get_fs_moments:
        reply(jr3_ack_full_scales(kNode, Jr3AckState::ready, kMomentFs));
        break;
      default:
        reply(jr3_ack(kNode, Jr3AckState::ready));
        break;
    }
  }
  // Answers every command until the driver runs; returns the cycles it took. With
  // `past_zero_drops`, also sends the pairs the driver drops after the ZERO_OFFS ACK (counters
  // 60000, 60008, …, so tests start from a clean slate).
  int start_up(int max_cycles = 1000, bool past_zero_drops = true) {
    for (int i = 1; i <= max_cycles; ++i) {
      cycle();
      for (const Jr3Message& c : commands()) answer(c);
      if (sensor.state() == Jr3SensorState::running) {
        for (int k = 0; past_zero_drops && k < kJr3PairsDroppedAfterZero; ++k) {
          send_pair(static_cast<std::uint16_t>(60000 + 8 * k), {0, 0, 0}, {0, 0, 0});
        }
        if (past_zero_drops) cycle();
        return i;
      }
    }
    ADD_FAILURE() << "never running; state " << to_string(sensor.state());
    return -1;
  }
  void send_pair(std::uint16_t counter, const std::array<std::int16_t, 3>& f,
                 const std::array<std::int16_t, 3>& m) {
    reply(jr3_forces(kNode, f, counter));
    reply(jr3_moments(kNode, m, counter));
  }

  test::LoopbackCanPort host{"test:host"};
  test::LoopbackCanPort node{"test:node"};
  Jr3Sensor sensor;
  CanNodeRouter<4> router;
  std::int64_t now = 0;
};

void expect_rejected(const std::function<void(config::Jr3Parameters&)>& mutate,
                     const std::string& field, int retries = 3) {
  config::Jr3Parameters p = test_params();
  mutate(p);
  try {
    Jr3Sensor s(p, retries);
    ADD_FAILURE() << field << " accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(field));
    EXPECT_THAT(e.what(), HasSubstr("expected"));
  }
}

TEST(Jr3Sensor, ConstructorRejectsOutOfRangeParameters) {
  expect_rejected([](auto& p) { p.node_id = 0; }, "node_id");
  expect_rejected([](auto& p) { p.node_id = 128; }, "node_id");
  expect_rejected([](auto& p) { p.cutoff_hz = 0.0; }, "cutoff_hz");
  expect_rejected([](auto& p) { p.cutoff_hz = 655.36; }, "cutoff_hz");
  expect_rejected([](auto& p) { p.sample_period_s = 0.0; }, "sample_period_s");
  expect_rejected([](auto& p) { p.sample_period_s = 2.0; }, "sample_period_s");
  expect_rejected([](auto& p) { p.ack_timeout_s = 0.0; }, "ack_timeout_s");
  expect_rejected([](auto& p) { p.settle_s = -1.0; }, "settle_s");
  expect_rejected([](auto& p) { p.stale_cycles = 0; }, "stale_cycles");
  expect_rejected([](auto&) {}, "ack_retries", -1);
  expect_rejected([](auto&) {}, "ack_retries", 101);
  EXPECT_NO_THROW(Jr3Sensor(test_params(), 0));
}

TEST(Jr3Sensor, AcceptsOnlyFramesFromItsNode) {
  Bench b;
  const Jr3Sensor& s = b.sensor;
  EXPECT_TRUE(s.accepts(encode_jr3(jr3_ack(kNode, Jr3AckState::ready))));
  EXPECT_TRUE(s.accepts(encode_jr3(jr3_forces(kNode, {}, 0))));
  EXPECT_TRUE(s.accepts(encode_jr3(jr3_moments(kNode, {}, 0))));
  EXPECT_TRUE(s.accepts(encode_jr3(jr3_command(Jr3Opcode::bootup, kNode))));
  // Other nodes, commands (ours or another host's), SYNC, other protocols.
  EXPECT_FALSE(s.accepts(encode_jr3(jr3_forces(4, {}, 0))));
  EXPECT_FALSE(s.accepts(encode_jr3(jr3_command(Jr3Opcode::get_state, kNode))));
  EXPECT_FALSE(s.accepts(encode_jr3(jr3_start_async(kNode, 1, 1))));
  EXPECT_FALSE(s.accepts(encode_jr3(jr3_sync())));
  CanFrame ext = encode_jr3(jr3_forces(kNode, {}, 0));
  ext.id |= kCanEffFlag;
  EXPECT_FALSE(s.accepts(ext));
  // A wrong-length FORCES from our node is ours (and counted as malformed).
  CanFrame short_forces = encode_jr3(jr3_forces(kNode, {}, 0));
  short_forces.length = 5;
  EXPECT_TRUE(s.accepts(short_forces));
}

TEST(Jr3Sensor, StartupSendsPingStartFullScalesSettleZero) {
  config::Jr3Parameters p = test_params();
  p.sample_period_s = 0.002;
  p.cutoff_hz = 12.34;
  Bench b(p);
  std::vector<Jr3Message> sent;
  std::vector<std::int64_t> sent_at;
  std::int64_t moment_scales_acked_at = 0;
  for (int i = 0; i < 200 && b.sensor.state() != Jr3SensorState::running; ++i) {
    b.cycle();
    for (const Jr3Message& c : b.commands()) {
      sent.push_back(c);
      sent_at.push_back(b.now);
      if (c.opcode == Jr3Opcode::get_fs_moments) moment_scales_acked_at = b.now;
      b.answer(c);
    }
  }
  ASSERT_EQ(b.sensor.state(), Jr3SensorState::running);
  ASSERT_EQ(sent.size(), 5U);
  EXPECT_EQ(sent[0], jr3_command(Jr3Opcode::get_state, kNode));
  EXPECT_EQ(sent[1], jr3_start_async(kNode, 1234, 2000));
  EXPECT_EQ(sent[2], jr3_command(Jr3Opcode::get_fs_forces, kNode));
  EXPECT_EQ(sent[3], jr3_command(Jr3Opcode::get_fs_moments, kNode));
  EXPECT_EQ(sent[4], jr3_command(Jr3Opcode::zero_offsets, kNode));
  // ZERO_OFFS waits settle_s after the moment full scales arrived (the ACK is received one
  // cycle after the request).
  EXPECT_GE(sent_at[4] - (moment_scales_acked_at + kCycleNs), 20 * kCycleNs);
  EXPECT_LE(sent_at[4] - (moment_scales_acked_at + kCycleNs), 21 * kCycleNs);
  EXPECT_EQ(b.sensor.status().force_full_scales, kForceFs);
  EXPECT_EQ(b.sensor.status().moment_full_scales, kMomentFs);
  EXPECT_EQ(b.sensor.status().counters.acks, 5U);
  EXPECT_EQ(b.sensor.status().counters.startups, 1U);
  EXPECT_FALSE(b.sensor.wrench_valid());  // running, but no pair yet
}

TEST(Jr3Sensor, PublishesPairsWithTheSameCounterScaledByTheFullScales) {
  Bench b;
  b.start_up();
  b.send_pair(17, {16384, -8192, 1}, {16384, -1638, 100});
  b.cycle();
  ASSERT_TRUE(b.sensor.wrench_valid());
  const Jr3Wrench& w = b.sensor.wrench();
  EXPECT_DOUBLE_EQ(w.force_n[0], 200.0);
  EXPECT_DOUBLE_EQ(w.force_n[1], -100.0);
  EXPECT_DOUBLE_EQ(w.force_n[2], 400.0 / 16384.0);
  EXPECT_DOUBLE_EQ(w.moment_nm[0], 20.0);
  EXPECT_DOUBLE_EQ(w.moment_nm[1], -1638.0 * 200.0 / 163840.0);
  EXPECT_DOUBLE_EQ(w.moment_nm[2], 100.0 * 100.0 / 163840.0);
  EXPECT_EQ(w.counter, 17);
  EXPECT_EQ(w.timestamp_ns, b.now - kCycleNs);  // stamped when the node sent it
  EXPECT_TRUE(w.saturated);                     // fx and mx at full scale
  EXPECT_EQ(b.sensor.status().counters.pairs, 1U);
  EXPECT_EQ(b.sensor.status().counters.saturated, 1U);
  EXPECT_EQ(b.sensor.status().counters.unpaired, 0U);

  // Moments first pairs too; and across the counter wrap.
  b.reply(jr3_moments(kNode, {1, 1, 1}, 65535));
  b.reply(jr3_forces(kNode, {2, 2, 2}, 65535));
  b.reply(jr3_forces(kNode, {3, 3, 3}, 0));
  b.reply(jr3_moments(kNode, {4, 4, 4}, 0));
  b.cycle();
  EXPECT_EQ(b.sensor.status().counters.pairs, 3U);
  EXPECT_EQ(b.sensor.wrench().counter, 0);
  EXPECT_DOUBLE_EQ(b.sensor.wrench().force_n[0], 3.0 * 200.0 / 16384.0);
  EXPECT_FALSE(b.sensor.wrench().saturated);
}

TEST(Jr3Sensor, CountsHalvesThatNeverFindTheirPartner) {
  Bench b;
  b.start_up();
  b.reply(jr3_forces(kNode, {1, 1, 1}, 1));  // its MOMENTS was lost
  b.reply(jr3_forces(kNode, {2, 2, 2}, 2));
  b.reply(jr3_moments(kNode, {2, 2, 2}, 2));
  b.cycle();
  EXPECT_EQ(b.sensor.status().counters.unpaired, 1U);
  EXPECT_EQ(b.sensor.status().counters.pairs, 1U);
  EXPECT_EQ(b.sensor.wrench().counter, 2);

  b.reply(jr3_forces(kNode, {3, 3, 3}, 3));   // pairs with nothing:
  b.reply(jr3_moments(kNode, {4, 4, 4}, 4));  // another counter
  b.reply(jr3_forces(kNode, {5, 5, 5}, 5));   // and again
  b.reply(jr3_moments(kNode, {5, 5, 5}, 5));
  b.cycle();
  EXPECT_EQ(b.sensor.status().counters.unpaired, 3U);
  EXPECT_EQ(b.sensor.status().counters.pairs, 2U);
  EXPECT_EQ(b.sensor.wrench().counter, 5);
  EXPECT_DOUBLE_EQ(b.sensor.wrench().force_n[0], 5.0 * 200.0 / 16384.0);
}

TEST(Jr3Sensor, DataBeforeTheFullScalesIsIgnored) {
  Bench b;
  b.cycle();  // GET_STATE out
  b.send_pair(1, {100, 100, 100}, {100, 100, 100});
  b.cycle();
  EXPECT_EQ(b.sensor.status().counters.early_data, 2U);
  EXPECT_EQ(b.sensor.status().counters.pairs, 0U);
}

TEST(Jr3Sensor, StaleAfterStaleCyclesWithoutAPairAndFreshAgainWithTheNext) {
  Bench b;
  b.start_up();
  std::uint16_t counter = 0;
  for (int i = 0; i < 10; ++i) {
    b.send_pair(counter++, {10, 0, 0}, {0, 0, 0});
    b.cycle();
    ASSERT_TRUE(b.sensor.wrench_valid());
  }
  // Silence: stale exactly when stale_cycles cycles passed without a pair.
  for (int i = 1; i <= 5; ++i) {
    b.cycle();
    EXPECT_EQ(b.sensor.status().cycles_since_pair, static_cast<std::uint32_t>(i));
    EXPECT_EQ(b.sensor.status().stale, i >= 5) << i;
    EXPECT_EQ(b.sensor.wrench_valid(), i < 5) << i;
  }
  b.cycle();
  EXPECT_EQ(b.sensor.status().counters.stale_events, 1U);
  // The last wrench is kept (for post-mortem) but not valid.
  EXPECT_EQ(b.sensor.wrench().counter, 9);
  b.send_pair(counter++, {10, 0, 0}, {0, 0, 0});
  b.cycle();
  EXPECT_FALSE(b.sensor.status().stale);
  EXPECT_TRUE(b.sensor.wrench_valid());
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::running);
}

TEST(Jr3Sensor, NoAckTimesOutRetriesAndThenFaults) {
  Bench b;  // ack timeout 10 cycles, 3 retries
  int get_states = 0;
  int cycles = 0;
  while (b.sensor.state() != Jr3SensorState::fault && cycles < 1000) {
    b.cycle();
    ++cycles;
    for (const Jr3Message& c : b.commands()) {
      EXPECT_EQ(c.opcode, Jr3Opcode::get_state);
      ++get_states;
    }
  }
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::fault);
  // First attempt in cycle 1, the fourth times out 4 × 10 cycles later.
  EXPECT_EQ(cycles, 41);
  EXPECT_EQ(get_states, 4);
  const Jr3SensorStatus& s = b.sensor.status();
  EXPECT_EQ(s.counters.ack_timeouts, 4U);
  EXPECT_EQ(s.counters.retries, 3U);
  EXPECT_EQ(s.counters.faults, 1U);
  EXPECT_EQ(s.fault_command, Jr3Opcode::get_state);
  // Latched: nothing more is sent.
  for (int i = 0; i < 100; ++i) b.cycle();
  EXPECT_TRUE(b.commands().empty());
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::fault);
}

TEST(Jr3Sensor, ARetryThatIsAnsweredContinuesStartup) {
  Bench b;
  int get_states = 0;
  for (int i = 0; i < 300 && b.sensor.state() != Jr3SensorState::running; ++i) {
    b.cycle();
    for (const Jr3Message& c : b.commands()) {
      if (c.opcode == Jr3Opcode::get_state && ++get_states == 1) continue;  // first one lost
      b.answer(c);
    }
  }
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::running);
  EXPECT_EQ(get_states, 2);
  EXPECT_EQ(b.sensor.status().counters.ack_timeouts, 1U);
  EXPECT_EQ(b.sensor.status().counters.retries, 1U);
}

TEST(Jr3Sensor, ALateAckAfterARetryIsCountedAsUnexpected) {
  Bench b;
  b.cycle();
  ASSERT_EQ(b.commands().size(), 1U);
  for (int i = 0; i < 10; ++i) b.cycle();  // the timeout: GET_STATE again
  ASSERT_EQ(b.commands().size(), 1U);
  b.reply(jr3_ack(kNode, Jr3AckState::ready));  // answers the retry
  b.reply(jr3_ack(kNode, Jr3AckState::ready));  // the late answer to the first
  b.cycle();
  EXPECT_EQ(b.sensor.status().counters.unexpected_acks, 1U);
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::start);
}

TEST(Jr3Sensor, NotInitialisedAnswerToStartIsRetriedAtOnceThenFaults) {
  Bench b(test_params(), 2);
  int starts = 0;
  for (int i = 0; i < 100 && b.sensor.state() != Jr3SensorState::fault; ++i) {
    b.cycle();
    for (const Jr3Message& c : b.commands()) {
      if (c.opcode == Jr3Opcode::start_async) {
        ++starts;
        b.reply(jr3_ack(kNode, Jr3AckState::not_initialised));  // no sensor behind the Mbed
      } else {
        b.answer(c);
      }
    }
  }
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::fault);
  EXPECT_EQ(starts, 3);
  EXPECT_EQ(b.sensor.status().counters.rejected_acks, 3U);
  EXPECT_EQ(b.sensor.status().counters.ack_timeouts, 0U);
  EXPECT_EQ(b.sensor.status().fault_command, Jr3Opcode::start_async);
}

TEST(Jr3Sensor, AFullScaleQueryAnsweredWithoutFullScalesIsRetried) {
  Bench b;
  int queries = 0;
  for (int i = 0; i < 300 && b.sensor.state() != Jr3SensorState::running; ++i) {
    b.cycle();
    for (const Jr3Message& c : b.commands()) {
      if (c.opcode == Jr3Opcode::get_fs_forces && ++queries == 1) {
        b.reply(jr3_ack(kNode, Jr3AckState::ready));  // the 1-byte form: no full scales
      } else {
        b.answer(c);
      }
    }
  }
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::running);
  EXPECT_EQ(queries, 2);
  EXPECT_EQ(b.sensor.status().counters.rejected_acks, 1U);
  EXPECT_EQ(b.sensor.status().force_full_scales, kForceFs);
}

TEST(Jr3Sensor, BootupResetsToPingAndStartupCompletesAgain) {
  Bench b;
  b.start_up();
  b.send_pair(1, {100, 0, 0}, {0, 0, 0});
  b.cycle();
  ASSERT_TRUE(b.sensor.wrench_valid());
  (void)b.commands();
  b.reply(jr3_command(Jr3Opcode::bootup, kNode));
  b.router.receive_all(b.now);  // just the receive half of a cycle
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::ping);
  EXPECT_FALSE(b.sensor.wrench_valid());
  EXPECT_EQ(b.sensor.wrench().force_n[0], 0.0);
  EXPECT_EQ(b.sensor.status().force_full_scales, (std::array<std::uint16_t, 3>{}));
  EXPECT_EQ(b.sensor.status().counters.bootups, 1U);
  EXPECT_EQ(b.sensor.status().counters.startups, 2U);
  b.router.transmit_all(b.now);
  const std::vector<Jr3Message> c = b.commands();
  ASSERT_EQ(c.size(), 1U);
  EXPECT_EQ(c[0].opcode, Jr3Opcode::get_state);
  b.answer(c[0]);
  EXPECT_GT(b.start_up(), 0);
  b.send_pair(2, {100, 0, 0}, {0, 0, 0});
  b.cycle();
  EXPECT_TRUE(b.sensor.wrench_valid());
}

TEST(Jr3Sensor, BootupDuringStartupRestartsIt) {
  Bench b;
  for (int i = 0; i < 2; ++i) {
    b.cycle();
    for (const Jr3Message& c : b.commands()) b.answer(c);
  }
  b.cycle();
  ASSERT_EQ(b.sensor.state(), Jr3SensorState::query_force_scales);
  const std::vector<Jr3Message> query = b.commands();
  ASSERT_EQ(query.size(), 1U);
  b.reply(jr3_command(Jr3Opcode::bootup, kNode));
  b.answer(query[0]);  // an answer still in flight when the node rebooted
  b.cycle();
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::ping);
  // ... is not mistaken for the answer to the new GET_STATE.
  EXPECT_EQ(b.sensor.status().counters.unexpected_acks, 1U);
  EXPECT_EQ(b.sensor.status().force_full_scales, (std::array<std::uint16_t, 3>{}));
  for (const Jr3Message& c : b.commands()) b.answer(c);
  EXPECT_GT(b.start_up(), 0);
  EXPECT_EQ(b.sensor.status().counters.startups, 2U);
}

TEST(Jr3Sensor, BootupOrRestartLeavesFault) {
  Bench b(test_params(), 0);
  for (int i = 0; i < 20; ++i) b.cycle();  // unanswered ping: fault after 10 cycles
  ASSERT_EQ(b.sensor.state(), Jr3SensorState::fault);
  (void)b.commands();
  b.reply(jr3_command(Jr3Opcode::bootup, kNode));  // the node came (back) up
  EXPECT_GT(b.start_up(), 0);

  for (int i = 0; i < 20; ++i) b.cycle();  // no pairs: stale, still running
  b.sensor.set_filter(10.0);
  for (int i = 0; i < 20; ++i) b.cycle();  // SET_FILTER unanswered: fault
  ASSERT_EQ(b.sensor.state(), Jr3SensorState::fault);
  EXPECT_EQ(b.sensor.status().fault_command, Jr3Opcode::set_filter);
  (void)b.commands();
  b.sensor.restart();
  EXPECT_GT(b.start_up(), 0);
  EXPECT_EQ(b.sensor.status().counters.faults, 2U);
  EXPECT_EQ(b.sensor.status().counters.startups, 3U);
}

TEST(Jr3Sensor, MalformedFramesAreCountedAndIgnored) {
  Bench b;
  b.start_up();
  b.send_pair(1, {100, 0, 0}, {0, 0, 0});
  b.cycle();
  CanFrame short_forces = encode_jr3(jr3_forces(kNode, {999, 0, 0}, 2));
  short_forces.length = 5;
  b.reply_frame(short_forces);
  b.reply(jr3_moments(kNode, {0, 0, 0}, 2));  // its partner: now unpaired
  b.reply_frame(make_can_frame(0x100 + kNode, std::array<std::uint8_t, 1>{0x07}));
  CanFrame rtr = encode_jr3(jr3_forces(kNode, {}, 3));
  rtr.id |= kCanRtrFlag;
  b.reply_frame(rtr);
  b.cycle();
  const Jr3SensorStatus& s = b.sensor.status();
  EXPECT_EQ(s.counters.malformed, 3U);
  EXPECT_EQ(s.state, Jr3SensorState::running);
  EXPECT_EQ(s.wrench.counter, 1);
  EXPECT_DOUBLE_EQ(s.wrench.force_n[0], 100.0 * 200.0 / 16384.0);
  b.send_pair(3, {100, 0, 0}, {0, 0, 0});
  b.cycle();
  EXPECT_EQ(b.sensor.status().counters.unpaired, 1U);
  EXPECT_EQ(b.sensor.status().counters.pairs, 2U);
}

TEST(Jr3Sensor, FramesOfAnotherNodeAreNotClaimed) {
  Bench b;
  b.start_up();
  b.reply(jr3_forces(4, {1, 1, 1}, 1));
  b.reply(jr3_moments(4, {1, 1, 1}, 1));
  b.reply(jr3_command(Jr3Opcode::bootup, 4));
  b.cycle();
  EXPECT_EQ(b.router.counters().unclaimed, 3U);
  EXPECT_EQ(b.sensor.status().counters.pairs, 0U);
  EXPECT_EQ(b.sensor.status().counters.bootups, 0U);
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::running);
}

TEST(Jr3Sensor, SetFilterAndZeroAtRunTime) {
  Bench b;
  EXPECT_FALSE(b.sensor.zero());           // not running yet
  EXPECT_TRUE(b.sensor.set_filter(50.0));  // used by the START_ASYNC of start-up
  bool start_seen = false;
  for (int i = 0; i < 300 && b.sensor.state() != Jr3SensorState::running; ++i) {
    b.cycle();
    for (const Jr3Message& c : b.commands()) {
      if (c.opcode == Jr3Opcode::start_async) {
        EXPECT_EQ(c.cutoff_centihz, 5000);
        start_seen = true;
      }
      b.answer(c);
    }
  }
  ASSERT_TRUE(start_seen);
  EXPECT_FALSE(b.sensor.set_filter(0.0));
  EXPECT_FALSE(b.sensor.set_filter(700.0));
  EXPECT_FALSE(b.sensor.set_filter(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(b.sensor.status().cutoff_centihz, 5000);

  EXPECT_TRUE(b.sensor.set_filter(2.5));
  EXPECT_TRUE(b.sensor.zero());
  b.cycle();
  std::vector<Jr3Message> c = b.commands();
  ASSERT_EQ(c.size(), 1U);  // one command at a time
  EXPECT_EQ(c[0], jr3_set_filter(kNode, 250));
  b.answer(c[0]);
  b.cycle();
  c = b.commands();
  ASSERT_EQ(c.size(), 1U);
  EXPECT_EQ(c[0], jr3_command(Jr3Opcode::zero_offsets, kNode));
  b.answer(c[0]);
  b.cycle();
  EXPECT_TRUE(b.commands().empty());
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::running);
  EXPECT_EQ(b.sensor.status().counters.acks, 7U);
}

TEST(Jr3Sensor, ASetFilterAfterTheStartIsSentOnceRunning) {
  Bench b;
  std::vector<Jr3Message> sent;
  for (int i = 0; i < 300 && b.sensor.state() != Jr3SensorState::running; ++i) {
    b.cycle();
    for (const Jr3Message& c : b.commands()) {
      sent.push_back(c);
      b.answer(c);
    }
    if (b.sensor.state() == Jr3SensorState::settle) b.sensor.set_filter(7.5);
  }
  ASSERT_EQ(b.sensor.state(), Jr3SensorState::running);
  // START_ASYNC went out before the request; SET_FILTER follows in the first running cycle.
  ASSERT_EQ(sent.size(), 6U);
  EXPECT_EQ(sent[1], jr3_start_async(kNode, 10000, 1000));
  EXPECT_EQ(sent[4], jr3_command(Jr3Opcode::zero_offsets, kNode));
  EXPECT_EQ(sent[5], jr3_set_filter(kNode, 750));
  b.cycle();
  EXPECT_TRUE(b.commands().empty());
  EXPECT_EQ(b.sensor.status().counters.acks, 6U);
}

// Issue 16 item 1: with the sensor cable or power lost the firmware's frame read blocks and its
// async thread repeats the last pair with the same frame counter. A counter that does not
// advance is no fresh measurement: stale after stale_cycles cycles, like silence.
TEST(Jr3Sensor, ACounterThatDoesNotAdvanceGoesStaleLikeSilence) {
  Bench b;
  b.start_up();
  std::uint16_t counter = 1000;
  for (int i = 0; i < 10; ++i) {  // the counter rises by about 8 per 1 ms sample
    counter = static_cast<std::uint16_t>(counter + 8);
    b.send_pair(counter, {10, 0, 0}, {0, 0, 0});
    b.cycle();
  }
  ASSERT_TRUE(b.sensor.wrench_valid());
  for (int i = 1; i <= 5; ++i) {  // frozen: the same pair every sample
    b.send_pair(counter, {10, 0, 0}, {0, 0, 0});
    b.cycle();
    EXPECT_EQ(b.sensor.status().cycles_since_pair, static_cast<std::uint32_t>(i));
    EXPECT_EQ(b.sensor.status().stale, i >= 5) << i;
    EXPECT_EQ(b.sensor.wrench_valid(), i < 5) << i;
  }
  EXPECT_EQ(b.sensor.status().counters.stale_events, 1U);
  EXPECT_EQ(b.sensor.status().counters.repeated_pairs, 5U);
  // The sensor back: the counter advances again and the data is fresh.
  b.send_pair(static_cast<std::uint16_t>(counter + 8), {10, 0, 0}, {0, 0, 0});
  b.cycle();
  EXPECT_TRUE(b.sensor.wrench_valid());
}

// Issue 16 item 6: the ACK of ZERO_OFFS (0x100 + n) wins arbitration over FORCES/MOMENTS, and
// the firmware may have sampled in the ≤ 125 µs before the new offset applied, so the pairs of
// the first sample periods after the ACK are dropped, at start-up and at run time.
TEST(Jr3Sensor, ThePairsJustAfterTheZeroAckAreDropped) {
  Bench b;
  b.start_up(1000, false);                   // running from the ACK of ZERO_OFFS on
  b.send_pair(100, {500, 0, 0}, {0, 0, 0});  // sampled with the old offset
  b.cycle();
  EXPECT_FALSE(b.sensor.wrench_valid());
  b.send_pair(108, {500, 0, 0}, {0, 0, 0});
  b.cycle();
  EXPECT_FALSE(b.sensor.wrench_valid());
  b.send_pair(116, {1, 0, 0}, {0, 0, 0});
  b.cycle();
  ASSERT_TRUE(b.sensor.wrench_valid());
  EXPECT_EQ(b.sensor.wrench().counter, 116);
  EXPECT_EQ(b.sensor.status().counters.dropped_after_zero, 2U);

  ASSERT_TRUE(b.sensor.zero());
  b.cycle();
  for (const Jr3Message& c : b.commands()) b.answer(c);
  b.send_pair(124, {500, 0, 0}, {0, 0, 0});  // behind the ACK in the same cycle
  b.cycle();
  EXPECT_EQ(b.sensor.wrench().counter, 116);
  b.send_pair(132, {500, 0, 0}, {0, 0, 0});
  b.cycle();
  b.send_pair(140, {2, 0, 0}, {0, 0, 0});
  b.cycle();
  EXPECT_EQ(b.sensor.wrench().counter, 140);
  EXPECT_DOUBLE_EQ(b.sensor.wrench().force_n[0], 2.0 * 200.0 / 16384.0);
  EXPECT_EQ(b.sensor.status().counters.dropped_after_zero, 4U);
}

// Issue 16 item 2: on a bus with a SYNC producer the sensor is started with START_SYNC (the
// firmware answers every SYNC, in async mode as well, so START_ASYNC would double the traffic).
TEST(Jr3Sensor, SyncAcquisitionStartsWithStartSync) {
  config::Jr3Parameters p = test_params();
  p.acquisition = config::Jr3Acquisition::sync;
  Bench b(p);
  bool start_seen = false;
  for (int i = 0; i < 300 && b.sensor.state() != Jr3SensorState::running; ++i) {
    b.cycle();
    for (const Jr3Message& c : b.commands()) {
      EXPECT_NE(c.opcode, Jr3Opcode::start_async);
      if (c.opcode == Jr3Opcode::start_sync) {
        EXPECT_EQ(c, jr3_start_sync(kNode, 10000));
        start_seen = true;
      }
      b.answer(c);
    }
  }
  EXPECT_TRUE(start_seen);
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::running);
}

TEST(Jr3Sensor, BusOffDuringStartupEndsInFault) {
  Bench b(test_params(), 1);
  b.host.set_state(CanBusState::bus_off);
  for (int i = 0; i < 25; ++i) b.cycle();
  EXPECT_EQ(b.sensor.state(), Jr3SensorState::fault);
  EXPECT_EQ(b.sensor.status().counters.tx_failures, 2U);
  EXPECT_EQ(b.sensor.status().counters.ack_timeouts, 2U);
}

// The whole life cycle — start-up, streaming, unpaired halves, malformed frames, staleness, a
// BOOTUP, a fault and a restart — through the router on a preallocated port: zero allocations.
TEST(Jr3Sensor, CyclicOperationAllocatesNothing) {
  test::FixedCanPort<64> host;
  test::FixedCanPort<64> node;
  Jr3Sensor sensor(test_params(), 1);
  CanNodeRouter<4> router(host);
  router.attach(sensor);
  std::int64_t now = 0;
  std::uint16_t counter = 0;
  bool answer_commands = true;
  std::size_t cycles_running = 0;
  const test::AllocationCounter allocations;
  for (int i = 0; i < 3000; ++i) {
    now += kCycleNs;
    if (i == 1500) host.deliver(encode_jr3(jr3_command(Jr3Opcode::bootup, kNode)), now);
    if (i == 2000) answer_commands = false;
    if (i == 2001) sensor.set_filter(5.0);  // unanswered: fault
    if (i == 2500) {
      answer_commands = true;
      sensor.restart();
    }
    // The node: answer commands, stream pairs (every 7th loses its MOMENTS, every 11th FORCES is
    // short), go quiet for a while.
    CanFrame f;
    while (node.receive(f) == CanIo::ok) {
      const Jr3Decoded d = decode_jr3(f);
      if (!answer_commands || !d.ok()) continue;
      const Jr3Opcode op = d.message.opcode;
      const Jr3Message ack = op == Jr3Opcode::get_fs_forces
                                 ? jr3_ack_full_scales(kNode, Jr3AckState::ready, kForceFs)
                             : op == Jr3Opcode::get_fs_moments
                                 ? jr3_ack_full_scales(kNode, Jr3AckState::ready, kMomentFs)
                                 : jr3_ack(kNode, Jr3AckState::ready);
      host.deliver(encode_jr3(ack), now);
    }
    if (i < 1200 || i > 1300) {
      CanFrame forces = encode_jr3(jr3_forces(kNode, {100, -100, 50}, counter));
      if (counter % 11 == 0) forces.length = 5;
      host.deliver(forces, now);
      if (counter % 7 != 0)
        host.deliver(encode_jr3(jr3_moments(kNode, {10, 20, 30}, counter)), now);
      ++counter;
    }
    router.receive_all(now);
    router.transmit_all(now);
    host.forward(node, now);
    if (sensor.state() == Jr3SensorState::running) ++cycles_running;
  }
  EXPECT_EQ(allocations.count(), 0U);
  // The run really went through every path.
  const Jr3SensorCounters& c = sensor.status().counters;
  EXPECT_GT(c.pairs, 1000U);
  EXPECT_GT(c.unpaired, 0U);
  EXPECT_GT(c.malformed, 0U);
  EXPECT_EQ(c.stale_events, 1U);
  EXPECT_EQ(c.bootups, 1U);
  EXPECT_EQ(c.faults, 1U);
  EXPECT_EQ(c.startups, 3U);
  EXPECT_EQ(sensor.state(), Jr3SensorState::running);
  EXPECT_GT(cycles_running, 2000U);
}

}  // namespace
}  // namespace teleassist::drivers
