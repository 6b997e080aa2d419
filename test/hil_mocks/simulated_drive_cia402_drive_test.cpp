// Cia402Drive ↔ SimulatedDrive over LoopbackCanPorts with a 1 ms simulated clock: configuration,
// state machine, CSP tracking, fault/heartbeat/EMCY/bus-off/malformed handling, allocation-free
// cyclic part.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "drive_bench.hpp"
#include "teleassist/drivers/canopen.hpp"

namespace teleassist::test {
namespace {

namespace co = drivers::canopen;
using drivers::Cia402Request;
using drivers::DrivePhase;
using drivers::cia402::State;

TEST(SimulatedDriveCia402Drive, ConfiguresTheDriveAndEnablesOperation) {
  DriveBench b;
  const int cycles = b.configure_and_enable();
  ASSERT_GT(cycles, 0) << b.drive.describe_failure();
  // One SDO exchange per cycle: 37 exchanges + reset/boot-up + start + 3 enable steps.
  RecordProperty("cycles_to_operation_enabled", cycles);
  EXPECT_LT(cycles, 60);
  const auto& st = b.drive.status();
  EXPECT_EQ(st.phase, DrivePhase::operational);
  EXPECT_EQ(st.state, State::operation_enabled);
  EXPECT_FALSE(st.configuration_failed);
  // Segmented upload of a name longer than the client's buffer, kept truncated.
  EXPECT_EQ(std::string(st.device_name.data()),
            hil_mocks::SimulatedDriveParameters{}.device_name.substr(0, st.device_name.size() - 1));
  EXPECT_EQ(b.sim.nmt_state(), co::NmtState::operational);
  EXPECT_EQ(b.sim.state(), State::operation_enabled);
  // The object dictionary of the drive holds the driver's configuration.
  EXPECT_EQ(b.sim.mode_of_operation(), 8);
  EXPECT_EQ(b.sim.heartbeat_ms(), 100);
  const auto rx1 = b.sim.pdo_mapping(false, 1);
  ASSERT_EQ(rx1.count, 2);
  EXPECT_EQ(rx1.entries[0].encoded(), 0x60400010U);
  EXPECT_EQ(rx1.entries[1].encoded(), 0x607A0020U);
  const auto tx1 = b.sim.pdo_mapping(true, 1);
  ASSERT_EQ(tx1.count, 2);
  EXPECT_EQ(tx1.entries[0].encoded(), 0x60410010U);
  EXPECT_EQ(tx1.entries[1].encoded(), 0x60640020U);
  const auto tx2 = b.sim.pdo_mapping(true, 2);
  ASSERT_EQ(tx2.count, 1);
  EXPECT_EQ(tx2.entries[0].encoded(), 0x606C0020U);
  EXPECT_EQ(b.sim.pdo_cob_id(false, 1), 0x205U);
  EXPECT_EQ(b.sim.pdo_cob_id(true, 1), 0x185U);
  EXPECT_EQ(b.sim.pdo_cob_id(true, 2), 0x285U);
  EXPECT_EQ(b.sim.pdo_transmission_type(false, 1), 1);
  EXPECT_EQ(b.sim.pdo_transmission_type(true, 1), 1);
  EXPECT_EQ(b.sim.pdo_transmission_type(true, 2), 1);
  for (int k = 2; k <= 4; ++k) {
    EXPECT_NE(b.sim.pdo_cob_id(false, k) & co::kPdoCobIdInvalid, 0U) << "RPDO" << k;
  }
  for (int k = 3; k <= 4; ++k) {
    EXPECT_NE(b.sim.pdo_cob_id(true, k) & co::kPdoCobIdInvalid, 0U) << "TPDO" << k;
  }
  std::array<std::uint8_t, 4> out{};
  std::size_t n = 0;
  ASSERT_EQ(b.sim.od_read(0x60C2, 1, out, n), 0U);
  EXPECT_EQ(out[0], 1);
  ASSERT_EQ(b.sim.od_read(0x60C2, 2, out, n), 0U);
  EXPECT_EQ(static_cast<std::int8_t>(out[0]), -3);
  EXPECT_EQ(st.counters.malformed, 0U);
  EXPECT_EQ(b.sim.counters().sdo_aborts, 0U);
  // Before the enable, the joint state reports the drive's (quantised) initial position.
  EXPECT_NEAR(b.drive.joint_state().position, 0.25, 1e-5);
}

// Issue 17 finding 3: the drive on this bus and node must be the configured one. Master joint k
// and slave joint k share a node ID, so a swapped cable used to drive the other arm unnoticed;
// the 0x1018 identity (vendor, product, serial) now fails the configuration.
TEST(SimulatedDriveCia402Drive, TheConfiguredIdentityIsCheckedAtStartUp) {
  auto sp = bench_sim_parameters();
  sp.vendor_id = 0x0000009A;
  sp.product_code = 0x00030924;
  sp.serial_number = 0x00B0A001;
  auto dp = bench_drive_parameters();
  dp.vendor_id = 0x0000009A;
  dp.product_code = 0x00030924;
  dp.serial_number = 0x00B0A001;
  {
    DriveBench b(dp, sp);
    ASSERT_GT(b.configure_and_enable(), 0) << b.drive.describe_failure();
  }
  // The other arm's drive (same vendor and product, another serial) on this bus and node.
  dp.serial_number = 0x00B0A002;
  DriveBench b(dp, sp);
  EXPECT_LT(b.configure_and_enable(), 0);
  EXPECT_TRUE(b.drive.status().configuration_failed);
  const std::string why = b.drive.describe_failure();
  EXPECT_NE(why.find("identity 0x1018 differs from the configuration"), std::string::npos) << why;
  EXPECT_NE(why.find("at object 0x1018:04"), std::string::npos) << why;
  EXPECT_NE(why.find("expected 0x00B0A002, the drive answered 0x00B0A001"), std::string::npos)
      << why;
}

TEST(SimulatedDriveCia402Drive, EveryCycleSendsTheRpdoBeforeTheSync) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  b.master_port.sent.clear();
  for (int i = 0; i < 20; ++i) b.cycle();
  ASSERT_EQ(b.master_port.sent.size(), 40U);
  for (std::size_t i = 0; i < b.master_port.sent.size(); i += 2) {
    EXPECT_EQ(b.master_port.sent[i].identifier(), 0x205U);
    EXPECT_EQ(b.master_port.sent[i].length, 6);
    EXPECT_EQ(b.master_port.sent[i + 1].identifier(), 0x080U);
    EXPECT_EQ(b.master_port.sent[i + 1].length, 0);
  }
}

TEST(SimulatedDriveCia402Drive, ActualPositionTracksTheCspTargetWithSecondOrderLag) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  const double start = b.drive.joint_state().position;
  const double amplitude = 0.2;
  const double f_hz = 0.5;
  double max_error = 0.0;
  int lagging = 0;
  int compared = 0;
  for (int i = 0; i < 5000; ++i) {
    const double t = static_cast<double>(i) * 1e-3;
    const double target = start + amplitude * std::sin(2.0 * std::numbers::pi * f_hz * t);
    b.cycle([&] {
      const auto js = b.drive.joint_state();
      EXPECT_FALSE(js.stale);
      EXPECT_LE(js.cycles_since_update, 1);
      if (i > 500) {
        // The target of two cycles ago reached the drive at its SYNC; the servo lags behind it.
        // The TPDO is one tick old (≤ 0.63 mm at 0.63 m/s), plus quantisation.
        EXPECT_LT(std::abs(js.position - b.sim.position()), 1e-3);
        const double t_prev = static_cast<double>(i - 1) * 1e-3;
        const double prev = start + amplitude * std::sin(2.0 * std::numbers::pi * f_hz * t_prev);
        max_error = std::max(max_error, std::abs(js.position - prev));
        const double velocity = std::cos(2.0 * std::numbers::pi * f_hz * t_prev);
        if (std::abs(velocity) > 0.5) {
          ++compared;
          if ((prev - js.position) * velocity > 0) ++lagging;
        }
      }
      EXPECT_TRUE(b.drive.set_target(target));
    });
  }
  // Second-order servo following a ramp: steady lag 2ζ/ω_n · v. With ω_n = 2π·30 rad/s, ζ = 1,
  // v_max = 2π·0.5·0.2 m/s: 6.7 mm, plus up to one cycle of transport (0.6 mm).
  const double wn = 2.0 * std::numbers::pi * 30.0;
  const double lag = 2.0 / wn * (2.0 * std::numbers::pi * f_hz * amplitude);
  EXPECT_GT(max_error, 0.9 * lag);
  EXPECT_LT(max_error, 1.2 * lag);
  EXPECT_GT(compared, 1000);
  EXPECT_EQ(lagging, compared);  // always behind the target while moving
  EXPECT_EQ(b.drive.status().counters.setpoints_dropped, 0U);
  // Velocity actual (TPDO2) in SI.
  EXPECT_NEAR(b.drive.joint_state().velocity, b.sim.velocity(), 5e-3);  // one tick old
}

TEST(SimulatedDriveCia402Drive, DriveFaultDetectedAndClearedByRisingEdgeOfBit7) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  for (int i = 0; i < 10; ++i) b.cycle();
  b.sim.inject_fault(0x2310);
  const int detected = b.run_until([&] { return b.drive.status().fault; }, 50);
  ASSERT_GT(detected, 0);
  // Injected between ticks: EMCY and statusword leave in the next tick, are read one cycle
  // later.
  EXPECT_LE(detected, 3);
  const auto& st = b.drive.status();
  EXPECT_TRUE(st.emcy);
  EXPECT_EQ(st.last_emcy.error_code, 0x2310);
  EXPECT_EQ(st.last_emcy.error_register, 0x03);
  EXPECT_FALSE(st.live);
  EXPECT_FALSE(b.drive.set_target(1.0));
  EXPECT_TRUE(st.needs_stop());
  ASSERT_GT(b.run_until([&] { return b.sim.state() == State::fault; }, 20), 0);

  // Holding bit 7 high does not reset: only the edge does. The driver sends 0 first.
  b.master_port.sent.clear();
  b.drive.command(Cia402Request::fault_reset);
  ASSERT_GT(b.run_until([&] { return b.drive.status().state == State::switch_on_disabled; }, 20),
            0);
  std::vector<std::uint16_t> controlwords;
  for (const auto& f : b.master_port.sent) {
    if (f.identifier() == 0x205U)
      controlwords.push_back(static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8)));
  }
  ASSERT_GE(controlwords.size(), 2U);
  EXPECT_EQ(controlwords[0] & 0x80, 0);
  EXPECT_EQ(controlwords[1] & 0x80, 0x80);
  b.cycle();
  EXPECT_FALSE(b.drive.status().emcy);  // latched flags cleared by the reset
  EXPECT_FALSE(b.drive.status().fault);
  EXPECT_EQ(b.drive.status().request, Cia402Request::disable);
  EXPECT_EQ(b.drive.status().last_emcy.error_code, 0x0000);  // the drive's "error reset" EMCY

  // Re-enabling is explicit; the first target is the actual position.
  b.drive.command(Cia402Request::enable);
  ASSERT_GT(b.run_until([&] { return b.drive.status().live; }, 50), 0);
  EXPECT_EQ(b.sim.state(), State::operation_enabled);
  const double p = b.drive.joint_state().position;
  for (int i = 0; i < 500; ++i) {
    b.cycle([&] { ASSERT_TRUE(b.drive.set_target(p + 0.05)); });
  }
  EXPECT_NEAR(b.sim.position(), p + 0.05, 1e-4);
}

TEST(SimulatedDriveCia402Drive, FaultResetFailsWhenTheDriveStaysInFault) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  b.sim.inject_fault(0x4210, /*persistent=*/true);  // over-temperature: the cause stays
  ASSERT_GT(b.run_until([&] { return b.sim.state() == State::fault; }, 20), 0);
  b.cycle();
  b.drive.command(Cia402Request::fault_reset);
  for (int i = 0; i < 20; ++i) b.cycle();
  EXPECT_EQ(b.sim.state(), State::fault);
  EXPECT_EQ(b.drive.status().counters.fault_reset_failures, 1U);
  EXPECT_EQ(b.drive.status().request, Cia402Request::disable);
  EXPECT_TRUE(b.drive.status().emcy);  // not cleared: the reset did not succeed
  EXPECT_TRUE(b.drive.status().fault);
  // Once the cause is gone, the next reset works.
  b.sim.clear_fault_condition();
  b.drive.command(Cia402Request::fault_reset);
  ASSERT_GT(b.run_until([&] { return b.drive.status().state == State::switch_on_disabled; }, 20),
            0);
  b.cycle();
  EXPECT_FALSE(b.drive.status().emcy);
}

TEST(SimulatedDriveCia402Drive, HeartbeatLossDetectedWithinTheTimeout) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  // Several heartbeats; remember when the drive sent the last one.
  std::int64_t last_hb_ns = 0;
  auto heartbeats = b.sim.counters().heartbeats;
  const auto track = [&] {
    if (b.sim.counters().heartbeats != heartbeats) {
      heartbeats = b.sim.counters().heartbeats;
      last_hb_ns = b.now_ns;
    }
  };
  for (int i = 0; i < 300; ++i) {
    b.cycle();
    track();
  }
  ASSERT_FALSE(b.drive.status().heartbeat_lost);
  ASSERT_GT(b.drive.status().counters.heartbeats, 2U);
  b.sim.set_heartbeat_enabled(false);
  ASSERT_GT(b.run_until([&] { return b.drive.status().heartbeat_lost; }, 1000), 0);
  // heartbeat_timeout_s = 0.25 after the last heartbeat (received one cycle after it was sent).
  const double since_last_s = static_cast<double>(b.now_ns - last_hb_ns) * 1e-9;
  EXPECT_GT(since_last_s, 0.25);
  EXPECT_LE(since_last_s, 0.25 + 0.003);
  EXPECT_FALSE(b.drive.status().live);
  EXPECT_TRUE(b.drive.status().needs_stop());
  // TPDOs still flow, so it is not stale: heartbeat loss is its own flag.
  EXPECT_FALSE(b.drive.status().stale);
  // Latched until a fault reset, even when heartbeats return.
  b.sim.set_heartbeat_enabled(true);
  for (int i = 0; i < 300; ++i) b.cycle();
  EXPECT_TRUE(b.drive.status().heartbeat_lost);
  b.drive.command(Cia402Request::fault_reset);
  for (int i = 0; i < 10; ++i) b.cycle();
  EXPECT_FALSE(b.drive.status().heartbeat_lost);
}

TEST(SimulatedDriveCia402Drive, SilentDriveBecomesStaleThenHeartbeatLost) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  for (int i = 0; i < 10; ++i) b.cycle();
  b.sim.set_silent(true);
  const int stale = b.run_until([&] { return b.drive.status().stale; }, 100);
  ASSERT_GT(stale, 0);
  EXPECT_LE(stale, 5 + 1);  // stale_cycles = 5
  EXPECT_TRUE(b.drive.joint_state().stale);
  EXPECT_FALSE(b.drive.set_target(0.0));
  ASSERT_GT(b.run_until([&] { return b.drive.status().heartbeat_lost; }, 400), 0);
}

TEST(SimulatedDriveCia402Drive, DriveStoppedByAnotherMasterIsNotOperational) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  for (int i = 0; i < 10; ++i) b.cycle();
  b.drive_port.inject(co::encode_nmt(co::NmtCommand::stop, 5));
  // The next heartbeat (≤ 100 ms) says "stopped"; TPDOs stop at once.
  ASSERT_GT(b.run_until([&] { return b.drive.status().stale; }, 10), 0);
  ASSERT_GT(b.run_until([&] { return b.drive.status().not_operational; }, 150), 0);
  EXPECT_EQ(b.drive.status().nmt_state, co::NmtState::stopped);
  EXPECT_TRUE(b.drive.status().needs_stop());
  EXPECT_FALSE(b.drive.status().heartbeat_lost);
}

TEST(SimulatedDriveCia402Drive, EmcyWarningIsDecodedAndLatched) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  // A communication EMCY that is no drive fault (e.g. CAN error passive).
  b.drive_port.send(co::encode_emcy(5, 0x8120, 0x11, std::array<std::uint8_t, 2>{0xAA, 0xBB}));
  b.cycle();
  const auto& st = b.drive.status();
  EXPECT_TRUE(st.emcy);
  EXPECT_FALSE(st.fault);
  EXPECT_EQ(st.last_emcy.node, 5);
  EXPECT_EQ(st.last_emcy.error_code, 0x8120);
  EXPECT_EQ(st.last_emcy.error_register, 0x11);
  EXPECT_EQ(st.last_emcy.vendor[0], 0xAA);
  EXPECT_EQ(st.last_emcy.vendor[1], 0xBB);
  EXPECT_EQ(co::emcy_code_text(st.last_emcy.error_code),
            "communication: CAN in error passive mode");
}

TEST(SimulatedDriveCia402Drive, BusOffDropsSetpointsAndRecoversFromTheActualPosition) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  double target = b.drive.joint_state().position;
  for (int i = 0; i < 200; ++i) {
    target += 1e-4;  // a ramp at 0.1 m/s
    b.cycle([&] { ASSERT_TRUE(b.drive.set_target(target)); });
  }
  b.master_port.set_state(drivers::CanBusState::bus_off);
  b.master_port.sent.clear();
  int dropped = 0;
  for (int i = 0; i < 100; ++i) {
    target += 1e-4;  // the owner's trajectory keeps going: these must never reach the drive
    b.cycle([&] { dropped += b.drive.set_target(target) ? 0 : 1; });
    ASSERT_TRUE(b.drive.status().bus_off);
  }
  EXPECT_EQ(dropped, 100);
  EXPECT_TRUE(b.master_port.sent.empty());
  // The drive settled at the last target it received.
  const std::int32_t settled = b.sim.position_counts();
  b.master_port.set_state(drivers::CanBusState::error_active);
  // Recovery: the first RPDO carries the actual position reported after the recovery.
  std::vector<std::int32_t> targets;
  for (int i = 0; i < 10; ++i) {
    target += 1e-4;
    b.cycle([&] { b.drive.set_target(target); });
    for (const auto& f : b.master_port.sent) {
      if (f.identifier() == 0x205U) {
        std::int32_t t = 0;
        std::memcpy(&t, f.data.data() + 2, 4);
        targets.push_back(t);
      }
    }
    b.master_port.sent.clear();
  }
  ASSERT_FALSE(targets.empty());
  EXPECT_EQ(targets.front(), settled);
  EXPECT_LT(std::abs(b.sim.target_counts() - static_cast<std::int32_t>(std::lround(target * 1e5))),
            2);  // live again afterwards
  EXPECT_GT(b.drive.status().counters.bus_off_cycles, 99U);
  // No target of the bus-off period ever reached the drive: the drive never jumped.
  EXPECT_LT(std::abs(targets.front() - settled), 1);
}

TEST(SimulatedDriveCia402Drive, QuickStopDropsTargetsAndReEnablesFromActual) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  const double p0 = b.drive.joint_state().position;
  for (int i = 0; i < 100; ++i) b.cycle([&] { b.drive.set_target(p0 + 1e-3 * i); });
  b.drive.command(Cia402Request::quick_stop);
  ASSERT_GT(b.run_until([&] { return b.sim.state() == State::quick_stop_active; }, 10), 0);
  EXPECT_FALSE(b.drive.set_target(p0));
  for (int i = 0; i < 200; ++i) b.cycle([&] { b.drive.set_target(p0 + 0.5); });
  EXPECT_NEAR(b.sim.velocity(), 0.0, 1e-9);
  const std::int32_t stopped_at = b.sim.position_counts();
  b.drive.command(Cia402Request::enable);
  b.master_port.sent.clear();
  ASSERT_GT(b.run_until([&] { return b.drive.status().live; }, 50), 0);
  for (const auto& f : b.master_port.sent) {
    if (f.identifier() != 0x205U) continue;
    std::int32_t t = 0;
    std::memcpy(&t, f.data.data() + 2, 4);
    EXPECT_EQ(t, stopped_at);  // every RPDO on the way up holds the actual position
  }
  EXPECT_EQ(b.sim.position_counts(), stopped_at);
}

TEST(SimulatedDriveCia402Drive, HoldFreezesTheTarget) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  const double p0 = b.drive.joint_state().position;
  for (int i = 0; i < 300; ++i) b.cycle([&] { b.drive.set_target(p0 + 0.02); });
  b.drive.command(Cia402Request::hold);
  const std::int32_t held = b.sim.position_counts();
  for (int i = 0; i < 300; ++i) b.cycle([&] { EXPECT_FALSE(b.drive.set_target(p0 - 0.5)); });
  EXPECT_EQ(b.sim.state(), State::operation_enabled);
  EXPECT_LE(std::abs(b.sim.position_counts() - held), 2);
}

TEST(SimulatedDriveCia402Drive, MalformedFramesAreCountedAndIgnored) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  for (int i = 0; i < 10; ++i) b.cycle();
  const auto before = b.drive.status();
  b.sim.inject_malformed(hil_mocks::MalformedFrame::short_tpdo1);
  b.sim.inject_malformed(hil_mocks::MalformedFrame::bad_heartbeat_state);
  b.sim.inject_malformed(hil_mocks::MalformedFrame::short_emcy);
  b.sim.inject_malformed(hil_mocks::MalformedFrame::short_sdo_response);
  for (int i = 0; i < 3; ++i) b.cycle();
  const auto& st = b.drive.status();
  EXPECT_EQ(st.counters.malformed, before.counters.malformed + 4);
  EXPECT_FALSE(st.emcy);
  EXPECT_FALSE(st.fault);
  EXPECT_EQ(st.nmt_state, before.nmt_state);
  EXPECT_TRUE(st.live);
  EXPECT_NEAR(b.drive.joint_state().position, b.sim.position(), 1e-4);
  // A TPDO3 (disabled by the configuration) from a confused node: counted as unexpected.
  b.drive_port.send(drivers::make_can_frame(0x385, std::array<std::uint8_t, 2>{1, 2}));
  b.cycle();
  EXPECT_EQ(b.drive.status().counters.unexpected, before.counters.unexpected + 1);
}

TEST(SimulatedDriveCia402Drive, UnexpectedRebootIsFlaggedAndReconfigured) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  b.sim.power_cycle();
  ASSERT_GT(b.run_until([&] { return b.drive.status().rebooted; }, 5), 0);
  EXPECT_FALSE(b.drive.status().live);
  ASSERT_GT(b.run_until([&] { return b.drive.status().phase == DrivePhase::operational; }, 500), 0);
  EXPECT_TRUE(b.drive.status().rebooted);
  EXPECT_EQ(b.drive.status().counters.reboots, 1U);
  EXPECT_EQ(b.sim.mode_of_operation(), 8);
  for (int i = 0; i < 20; ++i) b.cycle();
  EXPECT_EQ(b.sim.state(), State::switch_on_disabled);  // not re-enabled on its own
}

// ---- issue 16: what real drives do ---------------------------------------------------------

// Item 3: 0x60C2 sub 1 is UNSIGNED8, so a period that is not whole milliseconds needs an
// exponent that makes the mantissa fit (500 µs = 5 · 10⁻⁴, not 500 · 10⁻⁶ truncated to 244).
TEST(SimulatedDriveCia402Drive, InterpolationPeriodFitsTheUnsigned8Mantissa) {
  for (const double period_s : {0.0005, 0.0015, 0.000125, 0.002, 0.25}) {
    DriveBench b(bench_drive_parameters(), bench_sim_parameters(), period_s);
    ASSERT_GT(b.run_until([&] { return b.drive.status().phase == DrivePhase::operational; }, 500),
              0)
        << b.drive.describe_failure();
    std::array<std::uint8_t, 4> out{};
    std::size_t n = 0;
    ASSERT_EQ(b.sim.od_read(0x60C2, 1, out, n), 0U);
    const int mantissa = out[0];
    ASSERT_EQ(b.sim.od_read(0x60C2, 2, out, n), 0U);
    const int exponent = static_cast<std::int8_t>(out[0]);
    EXPECT_NEAR(mantissa * std::pow(10.0, exponent), period_s, 1e-12)
        << period_s << " s written as " << mantissa << " · 10^" << exponent;
  }
}

TEST(Cia402InterpolationPeriod, PeriodsWithoutAnExactUnsigned8MantissaAreRejected) {
  try {
    drivers::Cia402Drive drive(bench_drive_parameters(), 0.000333);
    ADD_FAILURE() << "333 µs accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0x60C2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("333"), std::string::npos) << e.what();
  }
}

// Item 5: in CSP a drive ignores the target while statusword bit 12 is 0, which lasts a few
// cycles after the enable. Targets advanced meanwhile would be a step when it starts following:
// the driver holds the target at the actual position until bit 12 is set.
TEST(SimulatedDriveCia402Drive, TargetsWaitForStatuswordBit12AfterTheEnable) {
  hil_mocks::SimulatedDriveParameters sp = bench_sim_parameters();
  sp.follow_delay_syncs = 4;
  DriveBench b(bench_drive_parameters(), sp);
  ASSERT_GT(b.run_until([&] { return b.drive.status().phase == DrivePhase::operational; }, 500), 0);
  b.drive.command(Cia402Request::enable);
  double ramp = b.drive.joint_state().position;
  bool followed = false;
  int live_while_ignored = 0;
  for (int i = 0; i < 40 && !followed; ++i) {
    b.cycle([&] {
      ramp += 1e-3;  // 100 counts per cycle
      (void)b.drive.set_target(ramp);
    });
    const std::uint16_t sw = b.sim.statusword();
    if (b.sim.state() == State::operation_enabled &&
        (sw & drivers::cia402::sw::kFollowsCommand) == 0 && b.drive.status().live) {
      ++live_while_ignored;
    }
    if ((sw & drivers::cia402::sw::kFollowsCommand) != 0) {
      followed = true;
      // The target the drive takes up is where it stands, not where the ramp got to.
      EXPECT_LE(std::abs(b.sim.target_counts() - b.sim.position_counts()), 2)
          << "step of " << b.sim.target_counts() - b.sim.position_counts() << " counts";
    }
  }
  ASSERT_TRUE(followed);
  EXPECT_EQ(live_while_ignored, 0);
  // Once following, live targets continue from there.
  EXPECT_GT(b.run_until([&] { return b.drive.status().live; }, 10), 0);
}

// Item 5: statusword bit 13 in CSP is a following error, a reason to stop.
TEST(SimulatedDriveCia402Drive, FollowingErrorIsAStopCause) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  EXPECT_FALSE(b.drive.status().needs_stop());
  b.sim.inject_following_error();
  b.cycle();
  b.cycle();
  EXPECT_TRUE(b.drive.status().needs_stop());
  EXPECT_FALSE(b.drive.status().live);
  EXPECT_FALSE(b.drive.set_target(b.drive.joint_state().position));
}

// Item 7: CiA 301 allows an expedited upload without size indication (e = 1, s = 0: 4 bytes of
// unspecified length); 0x6061 (INTEGER8) answered that way is still mode 8.
TEST(SimulatedDriveCia402Drive, ConfiguresADriveThatUploadsWithoutSizeIndication) {
  hil_mocks::SimulatedDriveParameters sp = bench_sim_parameters();
  sp.expedited_size_indicated = false;
  DriveBench b(bench_drive_parameters(), sp);
  EXPECT_GT(b.configure_and_enable(), 0) << b.drive.describe_failure();
  EXPECT_FALSE(b.drive.status().configuration_failed);
}

// Item 7: a 0x1008 device name longer than the client's buffer is truncated, not aborted (the
// object is optional and only informative).
TEST(SimulatedDriveCia402Drive, ALongDeviceNameIsTruncatedNotAFailure) {
  hil_mocks::SimulatedDriveParameters sp = bench_sim_parameters();
  sp.device_name = std::string(200, 'x') + " drive";
  DriveBench b(bench_drive_parameters(), sp);
  ASSERT_GT(b.configure_and_enable(), 0) << b.drive.describe_failure();
  const auto& name = b.drive.status().device_name;
  EXPECT_EQ(std::string(name.data()), std::string(name.size() - 1, 'x'));
  EXPECT_EQ(b.drive.status().last_sdo_abort, 0U);
}

// Item 9: CiA 301 sets no limit on pre-operational → operational after NMT start; a drive whose
// heartbeat still says pre-operational a few cycles after the start is not latched.
TEST(SimulatedDriveCia402Drive, APreOperationalHeartbeatSoonAfterTheStartIsNotALatch) {
  DriveBench b;
  ASSERT_GT(b.run_until([&] { return b.drive.status().phase == DrivePhase::operational; }, 500), 0);
  for (int i = 0; i < 5; ++i) {  // the drive is slow to leave pre-operational
    b.master_port.inject(co::encode_heartbeat(5, co::NmtState::pre_operational));
    b.cycle();
  }
  EXPECT_FALSE(b.drive.status().not_operational);
  EXPECT_FALSE(b.drive.status().needs_stop());
}

TEST(SimulatedDriveCia402Drive, StillPreOperationalAfterTheNmtStartTimeoutLatches) {
  config::DriveParameters dp = bench_drive_parameters();
  dp.nmt_start_timeout_s = 0.02;
  DriveBench b(dp);
  ASSERT_GT(b.run_until([&] { return b.drive.status().phase == DrivePhase::operational; }, 500), 0);
  for (int i = 0; i < 30; ++i) {
    b.master_port.inject(co::encode_heartbeat(5, co::NmtState::pre_operational));
    b.cycle();
    EXPECT_EQ(b.drive.status().not_operational, i >= 20) << i;
  }
}

// Item 10: stale_cycles 1 (accepted by the config) means "a TPDO every cycle", not "always stale".
TEST(SimulatedDriveCia402Drive, StaleCyclesOfOneFollowsTargetsWhileTpdosArriveEveryCycle) {
  config::DriveParameters dp = bench_drive_parameters();
  dp.stale_cycles = 1;
  DriveBench b(dp);
  ASSERT_GT(b.configure_and_enable(), 0);
  int accepted = 0;
  for (int i = 0; i < 100; ++i) {
    b.cycle([&] {
      EXPECT_FALSE(b.drive.joint_state().stale);
      if (b.drive.set_target(b.drive.joint_state().position)) ++accepted;
    });
  }
  EXPECT_EQ(accepted, 100);
  b.sim.set_silent(true);
  b.cycle();
  b.cycle();
  EXPECT_TRUE(b.drive.joint_state().stale);
  EXPECT_TRUE(b.drive.status().needs_stop());
}

TEST(SimulatedDriveCia402Drive, CyclicPartIsAllocationFree) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  std::array<drivers::CanFrame, 64> rx{};
  FixedCapturePort capture;
  std::size_t allocations = 0;
  double target = b.drive.joint_state().position;
  for (int i = 0; i < 2000; ++i) {
    b.now_ns += DriveBench::kPeriodNs;
    b.master_port.now_ns = b.now_ns;
    b.drive_port.now_ns = b.now_ns;
    std::size_t n = 0;
    while (n < rx.size() && b.master_port.receive(rx[n]) == drivers::CanIo::ok) ++n;
    capture.count = 0;
    target += 1e-5;
    {
      AllocationCounter counter;
      for (std::size_t k = 0; k < n; ++k) {
        if (b.drive.accepts(rx[k])) b.drive.on_frame(rx[k], b.now_ns);
      }
      (void)b.drive.joint_state();
      (void)b.drive.set_target(target);
      b.drive.on_cycle(b.now_ns, capture);
      b.sync.on_cycle(b.now_ns, capture);
      allocations += counter.count();
    }
    for (std::size_t k = 0; k < capture.count; ++k) b.master_port.send(capture.frames[k]);
    b.slave.receive_all(b.now_ns);
    b.slave.transmit_all(b.now_ns);
    if (i == 1000) b.sim.inject_fault(0x2310);  // the fault path too
    if (i == 1100) b.drive.command(Cia402Request::fault_reset);
    if (i == 1200) b.drive.command(Cia402Request::enable);
    if (i == 1500) b.sim.set_heartbeat_enabled(false);  // and heartbeat loss
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_TRUE(b.drive.status().heartbeat_lost);
  EXPECT_GT(b.drive.status().counters.tpdo1, 1900U);
}

TEST(SimulatedDriveCia402Drive, SimulatedDriveTickIsAllocationFree) {
  DriveBench b;
  ASSERT_GT(b.configure_and_enable(), 0);
  std::array<drivers::CanFrame, 64> rx{};
  FixedCapturePort capture;
  std::size_t allocations = 0;
  for (int i = 0; i < 1000; ++i) {
    b.now_ns += DriveBench::kPeriodNs;
    b.master.receive_all(b.now_ns);
    b.drive.set_target(0.3);
    b.master.transmit_all(b.now_ns);
    std::size_t n = 0;
    while (n < rx.size() && b.drive_port.receive(rx[n]) == drivers::CanIo::ok) ++n;
    capture.count = 0;
    {
      AllocationCounter counter;
      for (std::size_t k = 0; k < n; ++k) {
        if (b.sim.accepts(rx[k])) b.sim.on_frame(rx[k], b.now_ns);
      }
      b.sim.on_cycle(b.now_ns, capture);
      allocations += counter.count();
    }
    for (std::size_t k = 0; k < capture.count; ++k) b.drive_port.send(capture.frames[k]);
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_NEAR(b.sim.position(), 0.3, 1e-4);
}

}  // namespace
}  // namespace teleassist::test
