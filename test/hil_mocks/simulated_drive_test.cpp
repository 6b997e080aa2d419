// The simulated CiA 402 drive on its own: NMT and boot-up, heartbeat producer, PDOs only in
// operational and on SYNC, the state machine driven by the controlword (fault reset on the
// rising edge only), EMCY on faults, the second-order servo with limits and quantisation.
#include "teleassist/hil_mocks/simulated_drive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include "loopback_can_port.hpp"
#include "teleassist/drivers/canopen.hpp"
#include "teleassist/drivers/cia402.hpp"

namespace teleassist::test {
namespace {

namespace co = drivers::canopen;
using drivers::CanFrame;
using drivers::cia402::State;

constexpr int kNode = 3;

struct Bench {
  explicit Bench(hil_mocks::SimulatedDriveParameters p = {}) {
    p.node_id = kNode;
    sim = std::make_unique<hil_mocks::SimulatedDrive>(p);
    LoopbackCanPort::connect(master, drive);
  }
  // Delivers `frames` to the drive, ticks it once, returns what it sent.
  std::vector<CanFrame> tick(const std::vector<CanFrame>& frames = {}) {
    now += 1000000;
    for (const auto& f : frames) {
      if (sim->accepts(f)) sim->on_frame(f, now);
    }
    sim->on_cycle(now, drive);
    std::vector<CanFrame> out;
    CanFrame f;
    while (master.receive(f) == drivers::CanIo::ok) out.push_back(f);
    return out;
  }
  void sdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::size_t size) {
    std::array<std::uint8_t, 4> b{};
    co::write_le(value, b);
    const auto out = tick({co::encode_sdo_request(
        kNode, co::sdo_initiate_download_expedited(index, sub, std::span(b).first(size)))});
    ASSERT_EQ(out.size(), 1U);
    const auto m = co::decode_sdo_response(out[0]);
    ASSERT_EQ(m.service, co::SdoService::initiate_download)
        << std::hex << index << ":" << int{sub} << " " << co::sdo_abort_text(m.abort_code);
  }
  static CanFrame rpdo1(std::uint16_t controlword) {
    const std::array<std::uint8_t, 2> b{static_cast<std::uint8_t>(controlword & 0xFF),
                                        static_cast<std::uint8_t>(controlword >> 8)};
    return drivers::make_can_frame(co::cob_rpdo(1, kNode), b);
  }
  // With the default mapping (RPDO1 = controlword, type 255 = applied at once).
  std::vector<CanFrame> control(std::uint16_t controlword) { return tick({rpdo1(controlword)}); }

  LoopbackCanPort master{"test:master"};
  LoopbackCanPort drive{"test:drive"};
  std::unique_ptr<hil_mocks::SimulatedDrive> sim;
  std::int64_t now = 0;
};

int count_id(const std::vector<CanFrame>& frames, std::uint32_t id) {
  int n = 0;
  for (const auto& f : frames) n += f.identifier() == id ? 1 : 0;
  return n;
}

TEST(SimulatedDrive, BootsIntoPreOperationalWithABootUpMessage) {
  Bench b;
  EXPECT_EQ(b.sim->nmt_state(), co::NmtState::boot_up);
  const auto out = b.tick();
  ASSERT_EQ(out.size(), 1U);
  const auto hb = co::decode_heartbeat(out[0]);
  EXPECT_EQ(hb.node, kNode);
  EXPECT_EQ(hb.state, co::NmtState::boot_up);
  EXPECT_EQ(b.sim->nmt_state(), co::NmtState::pre_operational);
  EXPECT_EQ(b.sim->state(), State::switch_on_disabled);
  // No heartbeat producer until 0x1017 is written.
  for (int i = 0; i < 200; ++i) EXPECT_TRUE(b.tick().empty());
}

TEST(SimulatedDrive, HeartbeatProducerFollows0x1017) {
  Bench b;
  b.tick();
  b.sdo_write(0x1017, 0, 20, 2);
  int heartbeats = 0;
  for (int i = 0; i < 200; ++i) {
    for (const auto& f : b.tick()) {
      ASSERT_EQ(f.identifier(), co::cob_heartbeat(kNode));
      EXPECT_EQ(co::decode_heartbeat(f).state, co::NmtState::pre_operational);
      ++heartbeats;
    }
  }
  EXPECT_EQ(heartbeats, 10);  // 200 ms / 20 ms
  b.sim->set_heartbeat_enabled(false);
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(b.tick().empty());
}

// Like real firmware with 0x1016 = node 127, 30 ms and 0x6007 = 3: the drive watches the
// controller's heartbeat once it has seen one, and when it stops, sends EMCY 0x8130 and quick
// stops (CiA 402 §6.2.1). Without a first heartbeat it does nothing.
TEST(SimulatedDrive, AConsumedHeartbeatThatStopsQuickStopsTheDrive) {
  hil_mocks::SimulatedDriveParameters p;
  p.heartbeat_consumer_node = 127;
  p.heartbeat_consumer_ms = 30;
  Bench b(p);
  b.tick();
  const CanFrame controller = co::encode_heartbeat(127, co::NmtState::operational);
  EXPECT_TRUE(b.sim->accepts(controller));
  b.tick({co::encode_nmt(co::NmtCommand::start, kNode)});
  for (const int cw : {0x06, 0x07, 0x0F}) b.control(static_cast<std::uint16_t>(cw));
  ASSERT_EQ(b.sim->state(), State::operation_enabled);
  // Heartbeats every 10 ms: the drive stays enabled.
  for (int i = 0; i < 100; ++i)
    b.tick(i % 10 == 0 ? std::vector<CanFrame>{controller} : std::vector<CanFrame>{});
  EXPECT_EQ(b.sim->state(), State::operation_enabled);
  EXPECT_EQ(b.sim->counters().heartbeat_losses, 0U);
  // The controller dies: within the consumer time (+1 ms tick) the drive reacts.
  int emcy = 0;
  for (int i = 0; i < 40; ++i) emcy += count_id(b.tick(), co::cob_emcy(kNode));
  EXPECT_EQ(b.sim->state(), State::quick_stop_active);
  EXPECT_EQ(b.sim->counters().heartbeat_losses, 1U);
  EXPECT_EQ(emcy, 1);
}

TEST(SimulatedDrive, TheHeartbeatConsumerIsConfiguredBySdoAndOffByDefault) {
  Bench b;
  b.tick();
  EXPECT_FALSE(b.sim->accepts(co::encode_heartbeat(127, co::NmtState::operational)));
  b.sdo_write(0x6007, 0, 2, 2);           // disable voltage
  b.sdo_write(0x1016, 1, 0x007F0014, 4);  // node 127, 20 ms
  EXPECT_TRUE(b.sim->accepts(co::encode_heartbeat(127, co::NmtState::operational)));
  b.tick({co::encode_nmt(co::NmtCommand::start, kNode)});
  for (const int cw : {0x06, 0x07, 0x0F}) b.control(static_cast<std::uint16_t>(cw));
  b.tick({co::encode_heartbeat(127, co::NmtState::operational)});
  for (int i = 0; i < 30; ++i) b.tick();
  EXPECT_EQ(b.sim->state(), State::switch_on_disabled);
  EXPECT_EQ(b.sim->counters().heartbeat_losses, 1U);
}

// 0x1018 answers like real firmware: vendor, product, revision, serial.
TEST(SimulatedDrive, IdentityObject0x1018) {
  hil_mocks::SimulatedDriveParameters p;
  p.vendor_id = 0x0000009A;
  p.product_code = 0x00030924;
  p.serial_number = 0x12345678;
  Bench b(p);
  std::array<std::uint8_t, 4> out{};
  std::size_t length = 0;
  ASSERT_EQ(b.sim->od_read(0x1018, 0, out, length), 0U);
  EXPECT_EQ(out[0], 4);
  ASSERT_EQ(b.sim->od_read(0x1018, 1, out, length), 0U);
  EXPECT_EQ(co::read_le(std::span<const std::uint8_t>(out)), 0x0000009AU);
  ASSERT_EQ(b.sim->od_read(0x1018, 2, out, length), 0U);
  EXPECT_EQ(co::read_le(std::span<const std::uint8_t>(out)), 0x00030924U);
  ASSERT_EQ(b.sim->od_read(0x1018, 4, out, length), 0U);
  EXPECT_EQ(co::read_le(std::span<const std::uint8_t>(out)), 0x12345678U);
}

TEST(SimulatedDrive, NmtCommandsAndResets) {
  Bench b;
  b.tick();
  b.sdo_write(0x1017, 0, 10, 2);
  b.tick({co::encode_nmt(co::NmtCommand::start, 0)});  // all nodes
  EXPECT_EQ(b.sim->nmt_state(), co::NmtState::operational);
  b.tick({co::encode_nmt(co::NmtCommand::stop, kNode + 1)});  // another node
  EXPECT_EQ(b.sim->nmt_state(), co::NmtState::operational);
  b.tick({co::encode_nmt(co::NmtCommand::stop, kNode)});
  EXPECT_EQ(b.sim->nmt_state(), co::NmtState::stopped);
  b.tick({co::encode_nmt(co::NmtCommand::enter_pre_operational, kNode)});
  EXPECT_EQ(b.sim->nmt_state(), co::NmtState::pre_operational);
  const auto out = b.tick({co::encode_nmt(co::NmtCommand::reset_communication, kNode)});
  ASSERT_EQ(count_id(out, co::cob_heartbeat(kNode)), 1);
  EXPECT_EQ(co::decode_heartbeat(out.back()).state, co::NmtState::boot_up);
  EXPECT_EQ(b.sim->heartbeat_ms(), 0);  // communication objects back to defaults
  // Malformed NMT frames are ignored and counted.
  b.tick({drivers::make_can_frame(0x000, std::array<std::uint8_t, 2>{0x07, kNode})});
  b.tick({drivers::make_can_frame(0x000, std::array<std::uint8_t, 1>{0x01})});
  EXPECT_EQ(b.sim->nmt_state(), co::NmtState::pre_operational);
  EXPECT_EQ(b.sim->counters().malformed_received, 2U);
}

TEST(SimulatedDrive, PdosOnlyInOperationalAndOnSync) {
  Bench b;
  b.tick();
  // TPDO1 synchronous, every 2nd SYNC.
  b.sdo_write(0x1800, 1, 0x80000000U | co::cob_tpdo(1, kNode), 4);
  b.sdo_write(0x1800, 2, 2, 1);
  b.sdo_write(0x1800, 1, co::cob_tpdo(1, kNode), 4);
  const CanFrame sync = co::encode_sync();
  EXPECT_EQ(count_id(b.tick({sync}), co::cob_tpdo(1, kNode)), 0);  // pre-operational
  b.tick({co::encode_nmt(co::NmtCommand::start, kNode)});
  int tpdos = 0;
  for (int i = 0; i < 10; ++i) tpdos += count_id(b.tick({sync}), co::cob_tpdo(1, kNode));
  EXPECT_EQ(tpdos, 5);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(count_id(b.tick(), co::cob_tpdo(1, kNode)), 0);
  // Synchronous RPDO: actuated at the SYNC, not on reception.
  b.sdo_write(0x1400, 2, 1, 1);
  b.tick({Bench::rpdo1(0x0006)});
  EXPECT_EQ(b.sim->state(), State::switch_on_disabled);
  b.tick({sync});
  EXPECT_EQ(b.sim->state(), State::ready_to_switch_on);
  // A TPDO sampled at the SYNC carries the new statusword.
  b.tick({Bench::rpdo1(0x0007)});
  const auto out = b.tick({sync});
  ASSERT_EQ(count_id(out, co::cob_tpdo(1, kNode)), 1);
  EXPECT_EQ(drivers::cia402::decode_statusword(
                static_cast<std::uint16_t>(out[0].data[0] | (out[0].data[1] << 8))),
            State::switched_on);
}

TEST(SimulatedDrive, RpdoOfTheWrongLengthIsRejectedWithEmcy) {
  Bench b;
  b.tick();
  b.tick({co::encode_nmt(co::NmtCommand::start, kNode)});
  const auto out =
      b.tick({drivers::make_can_frame(co::cob_rpdo(1, kNode), std::array<std::uint8_t, 1>{6})});
  ASSERT_EQ(count_id(out, co::cob_emcy(kNode)), 1);
  EXPECT_EQ(co::decode_emcy(out[0]).error_code, 0x8210);
  EXPECT_EQ(b.sim->state(), State::switch_on_disabled);
  EXPECT_EQ(b.sim->counters().malformed_received, 1U);
}

TEST(SimulatedDrive, StateMachineFollowsTheControlword) {
  Bench b;
  b.tick();
  b.tick({co::encode_nmt(co::NmtCommand::start, kNode)});
  b.control(0x0006);
  EXPECT_EQ(b.sim->state(), State::ready_to_switch_on);
  b.control(0x0007);
  EXPECT_EQ(b.sim->state(), State::switched_on);
  b.control(0x000F);
  EXPECT_EQ(b.sim->state(), State::operation_enabled);
  EXPECT_EQ(drivers::cia402::decode_statusword(b.sim->statusword()), State::operation_enabled);
  b.control(0x0007);  // disable operation
  EXPECT_EQ(b.sim->state(), State::switched_on);
  b.control(0x000F);
  b.control(0x0002);  // quick stop
  EXPECT_EQ(b.sim->state(), State::quick_stop_active);
  EXPECT_EQ(b.sim->statusword() & drivers::cia402::sw::kQuickStop, 0);
  b.control(0x0000);  // disable voltage
  EXPECT_EQ(b.sim->state(), State::switch_on_disabled);
}

TEST(SimulatedDrive, FaultSendsEmcyAndResetsOnlyOnTheRisingEdge) {
  hil_mocks::SimulatedDriveParameters p;
  p.fault_reaction_s = 0.003;
  Bench b(p);
  b.tick();
  b.tick({co::encode_nmt(co::NmtCommand::start, kNode)});
  b.control(0x0080);  // bit 7 already high before the fault
  b.sim->inject_fault(0x3210);
  EXPECT_EQ(b.sim->state(), State::fault_reaction_active);
  const auto out = b.tick();
  ASSERT_EQ(count_id(out, co::cob_emcy(kNode)), 1);
  const auto e = co::decode_emcy(out[0]);
  EXPECT_EQ(e.error_code, 0x3210);
  EXPECT_EQ(e.error_register, 0x05);  // generic + voltage
  for (int i = 0; i < 3; ++i) b.tick();
  EXPECT_EQ(b.sim->state(), State::fault);
  b.control(0x0080);  // level, not edge
  EXPECT_EQ(b.sim->state(), State::fault);
  b.control(0x0000);
  EXPECT_EQ(b.sim->state(), State::fault);
  const auto reset = b.control(0x0080);  // rising edge
  EXPECT_EQ(b.sim->state(), State::switch_on_disabled);
  ASSERT_EQ(count_id(reset, co::cob_emcy(kNode)), 1);
  EXPECT_EQ(co::decode_emcy(reset[0]).error_code, 0x0000);
}

TEST(SimulatedDrive, ServoIsSecondOrderWithLimitsAndQuantisation) {
  hil_mocks::SimulatedDriveParameters p;
  p.counts_per_unit = 1000.0;
  p.natural_frequency_hz = 10.0;
  p.damping_ratio = 0.5;
  p.max_velocity = 100.0;
  p.follow_delay_syncs = 0;  // targets by event-driven RPDO, no SYNC: follow at once
  p.max_position = 0.5;
  Bench b(p);
  b.tick();
  // Map target position into RPDO2 (event-driven), keep RPDO1 = controlword.
  b.sdo_write(0x1401, 1, 0x80000000U | co::cob_rpdo(2, kNode), 4);
  b.sdo_write(0x1601, 0, 0, 1);
  b.sdo_write(0x1601, 1, 0x607A0020U, 4);
  b.sdo_write(0x1601, 0, 1, 1);
  b.sdo_write(0x1401, 1, co::cob_rpdo(2, kNode), 4);
  b.sdo_write(0x6060, 0, 8, 1);
  b.tick({co::encode_nmt(co::NmtCommand::start, kNode)});
  for (const std::uint16_t cw : std::array<std::uint16_t, 3>{0x0006, 0x0007, 0x000F}) b.control(cw);
  ASSERT_EQ(b.sim->state(), State::operation_enabled);
  const auto target = [&](std::int32_t counts) {
    std::array<std::uint8_t, 4> t{};
    co::write_le(static_cast<std::uint32_t>(counts), t);
    b.tick({drivers::make_can_frame(co::cob_rpdo(2, kNode), t)});
  };
  target(100);  // 0.1 m step
  double peak = 0.0;
  for (int i = 0; i < 1000; ++i) {
    b.tick();
    peak = std::max(peak, b.sim->position());
    EXPECT_EQ(b.sim->position_counts(),
              static_cast<std::int32_t>(std::lround(b.sim->position() * 1000.0)));
  }
  // ζ = 0.5: overshoot exp(−πζ/√(1−ζ²)) = 16.3 %.
  EXPECT_NEAR((peak - 0.1) / 0.1, 0.163, 0.02);
  EXPECT_NEAR(b.sim->position(), 0.1, 1e-4);
  EXPECT_TRUE((b.sim->statusword() & drivers::cia402::sw::kTargetReached) != 0);
  // Position limit: clamped, internal limit bit set.
  target(2000);
  for (int i = 0; i < 1000; ++i) b.tick();
  EXPECT_DOUBLE_EQ(b.sim->position(), 0.5);
  EXPECT_TRUE((b.sim->statusword() & drivers::cia402::sw::kInternalLimitActive) != 0);
}

TEST(SimulatedDrive, VelocityLimit) {
  hil_mocks::SimulatedDriveParameters p;
  p.max_velocity = 0.5;
  p.follow_delay_syncs = 0;  // no SYNC in this bench
  Bench b(p);
  b.tick();
  b.sdo_write(0x1400, 1, 0x80000000U | co::cob_rpdo(1, kNode), 4);
  b.sdo_write(0x1600, 0, 0, 1);
  b.sdo_write(0x1600, 1, 0x60400010U, 4);
  b.sdo_write(0x1600, 2, 0x607A0020U, 4);
  b.sdo_write(0x1600, 0, 2, 1);
  b.sdo_write(0x1400, 1, co::cob_rpdo(1, kNode), 4);
  b.sdo_write(0x6060, 0, 8, 1);
  b.tick({co::encode_nmt(co::NmtCommand::start, kNode)});
  const auto rpdo = [&](std::uint16_t cw, std::int32_t t) {
    std::array<std::uint8_t, 6> d{};
    co::write_le(cw, std::span(d).first(2));
    co::write_le(static_cast<std::uint32_t>(t), std::span(d).subspan(2, 4));
    b.tick({drivers::make_can_frame(co::cob_rpdo(1, kNode), d)});
  };
  for (const std::uint16_t cw : std::array<std::uint16_t, 3>{0x0006, 0x0007, 0x000F}) rpdo(cw, 0);
  rpdo(0x000F, 100000);  // 1 m away at 1e5 counts/m
  double vmax = 0.0;
  for (int i = 0; i < 500; ++i) {
    b.tick();
    vmax = std::max(vmax, std::abs(b.sim->velocity()));
  }
  EXPECT_DOUBLE_EQ(vmax, 0.5);
}

// Like real drives in CSP: statusword bit 12 only some SYNCs after the enable, the target
// ignored (position held) until then.
TEST(SimulatedDrive, FollowsTheCspTargetOnlyAfterTheFollowDelay) {
  hil_mocks::SimulatedDriveParameters p;
  p.follow_delay_syncs = 3;
  Bench b(p);
  b.tick();
  b.sdo_write(0x1400, 1, 0x80000000U | co::cob_rpdo(1, kNode), 4);
  b.sdo_write(0x1600, 0, 0, 1);
  b.sdo_write(0x1600, 1, 0x60400010U, 4);
  b.sdo_write(0x1600, 2, 0x607A0020U, 4);
  b.sdo_write(0x1600, 0, 2, 1);
  b.sdo_write(0x1400, 2, 1, 1);  // synchronous: applied at the SYNC
  b.sdo_write(0x1400, 1, co::cob_rpdo(1, kNode), 4);
  b.sdo_write(0x6060, 0, 8, 1);
  b.tick({co::encode_nmt(co::NmtCommand::start, kNode)});
  const auto rpdo_sync = [&](std::uint16_t cw, std::int32_t t) {
    std::array<std::uint8_t, 6> d{};
    co::write_le(cw, std::span(d).first(2));
    co::write_le(static_cast<std::uint32_t>(t), std::span(d).subspan(2, 4));
    b.tick({drivers::make_can_frame(co::cob_rpdo(1, kNode), d), co::encode_sync()});
  };
  for (const std::uint16_t cw : std::array<std::uint16_t, 3>{0x0006, 0x0007, 0x000F}) {
    rpdo_sync(cw, 0);
  }
  ASSERT_EQ(b.sim->state(), State::operation_enabled);
  const double start = b.sim->position();
  for (int i = 1; i < 3; ++i) {
    EXPECT_EQ(b.sim->statusword() & drivers::cia402::sw::kFollowsCommand, 0) << i;
    rpdo_sync(0x000F, 50000);  // ignored
    EXPECT_DOUBLE_EQ(b.sim->position(), start);
  }
  rpdo_sync(0x000F, 50000);
  EXPECT_NE(b.sim->statusword() & drivers::cia402::sw::kFollowsCommand, 0);
  for (int i = 0; i < 50; ++i) rpdo_sync(0x000F, 50000);
  EXPECT_GT(b.sim->position(), start + 0.1);
  // Following error (fault injection): bit 13 while enabled, gone with the disable.
  b.sim->inject_following_error();
  EXPECT_NE(b.sim->statusword() & drivers::cia402::sw::kFollowingError, 0);
  rpdo_sync(0x0006, 50000);
  EXPECT_EQ(b.sim->statusword() & drivers::cia402::sw::kFollowingError, 0);
}

TEST(SimulatedDrive, RejectsBadParameters) {
  hil_mocks::SimulatedDriveParameters p;
  p.node_id = 0;
  EXPECT_THROW(hil_mocks::SimulatedDrive{p}, std::invalid_argument);
  p.node_id = 1;
  p.natural_frequency_hz = 0.0;
  EXPECT_THROW(hil_mocks::SimulatedDrive{p}, std::invalid_argument);
  p.natural_frequency_hz = 10.0;
  p.device_name.assign(300, 'x');  // more than 255 bytes
  EXPECT_THROW(hil_mocks::SimulatedDrive{p}, std::invalid_argument);
  p.device_name = "x";
  p.follow_delay_syncs = -1;
  EXPECT_THROW(hil_mocks::SimulatedDrive{p}, std::invalid_argument);
}

}  // namespace
}  // namespace teleassist::test
