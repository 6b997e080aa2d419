// Jr3Sensor + Cia402Drive + SyncProducer (drivers) ↔ the simulated nodes of a HilNodeHost over
// in-process `mem:` VirtualCanBuses (real bit-time budget, real frame encoding) in lock step
// with a ManualCanClock: start-up, thousands of cycles of cyclic exchange, every injected fault
// detected by the driver within its configured number of cycles, recovery where defined,
// malformed and unknown frames counted and ignored, an over-subscribed bus visible in the
// counters and at the driver, and the host's tick allocation-free.
#include "teleassist/hil_mocks/hil_node_host.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "hil_controller.hpp"
#include "teleassist/drivers/can_bus_load.hpp"
#include "teleassist/drivers/can_error.hpp"
#include "teleassist/hil_mocks/hil_fault.hpp"

namespace teleassist::hil_mocks {
namespace {

using drivers::CanBusState;

constexpr std::int64_t kCycleNs = 1'000'000;

std::string test_name() {
  return ::testing::UnitTest::GetInstance()->current_test_info()->name();
}

struct LockStep {
  explicit LockStep(config::Configuration c, const HilNodeHostOptions& options = {})
      : cfg(std::move(c)),
        host(std::make_unique<HilNodeHost>(cfg, clock, options)),
        ctl(std::make_unique<test::HilController>(cfg, clock)) {}

  // The controller's joint target: home plus a slow 5 cm sine (well inside the servo's band).
  [[nodiscard]] double target(std::size_t /*drive*/) const {
    const double t = static_cast<double>(clock.now_ns()) * 1e-9;
    return 0.05 * std::sin(2.0 * std::numbers::pi * 0.5 * t);
  }
  // One 1 ms cycle: the controller receives, steps and transmits, then the nodes tick.
  void cycle() {
    clock.advance_ns(kCycleNs);
    const std::int64_t now = clock.now_ns();
    ctl->cycle(now, [&] { ctl->drive_step([&](std::size_t i) { return target(i); }); });
    host->step(now);
  }
  int run_until(const std::function<bool()>& done, int max_cycles) {
    for (int i = 1; i <= max_cycles; ++i) {
      cycle();
      if (done()) return i;
    }
    return -1;
  }
  void start() {
    ASSERT_GT(run_until([&] { return ctl->all_running(); }, 3000), 0)
        << "JR3 state " << drivers::to_string(ctl->jr3[0]->state()) << ", drive phase "
        << drivers::to_string(ctl->drives[0]->status().phase);
  }

  drivers::ManualCanClock clock{0};
  config::Configuration cfg;
  std::unique_ptr<HilNodeHost> host;
  std::unique_ptr<test::HilController> ctl;
};

config::Configuration mem_config() {
  return test::hil_test_configuration("mem", "hil-" + test_name());
}

TEST(HilNodeHost, HostsEveryConfiguredNodeOnItsBus) {
  LockStep s(mem_config());
  ASSERT_EQ(s.host->bus_count(), 2U);
  EXPECT_EQ(s.host->bus_name(0), "master");
  EXPECT_EQ(s.host->bus_name(1), "slave");
  ASSERT_EQ(s.host->jr3_count(), 2U);
  ASSERT_EQ(s.host->drive_count(), 2U);
  EXPECT_EQ(s.host->jr3(0).node_id(), 16);
  EXPECT_EQ(s.host->drive(1).node_id(), 1);
  EXPECT_EQ(s.host->drive_bus(1), 1U);
  EXPECT_EQ(s.host->find_bus("slave"), 1U);
  EXPECT_EQ(s.host->find_bus("nope"), 2U);
  EXPECT_EQ(s.host->port(0).uri(), "mem:hil-HostsEveryConfiguredNodeOnItsBus-master");
}

TEST(HilNodeHost, StartsUpAndExchangesForThousandsOfCycles) {
  LockStep s(mem_config());
  s.start();
  // The sensors are zeroed at start-up; from then on the measured change follows the profile.
  const auto m0 = s.ctl->jr3[0]->wrench().force_n;
  const auto l0 = s.host->jr3_load(0).force_n;
  const std::uint64_t pairs0 = s.ctl->jr3[0]->status().counters.pairs;
  double max_force_error = 0.0;
  double max_tracking_error = 0.0;
  for (int i = 0; i < 4000; ++i) {
    s.cycle();
    for (const auto& d : s.ctl->drives) {
      ASSERT_FALSE(d->status().needs_stop()) << "cycle " << i;
      ASSERT_TRUE(d->status().live) << "cycle " << i;
    }
    for (const auto& j : s.ctl->jr3) ASSERT_TRUE(j->wrench_valid()) << "cycle " << i;
    const auto m = s.ctl->jr3[0]->wrench().force_n;
    const auto l = s.host->jr3_load(0).force_n;
    for (std::size_t k = 0; k < 3; ++k) {
      max_force_error = std::max(max_force_error, std::abs((m[k] - m0[k]) - (l[k] - l0[k])));
    }
    for (std::size_t d = 0; d < s.host->drive_count(); ++d) {
      max_tracking_error =
          std::max(max_tracking_error, std::abs(s.host->drive(d).position() - s.target(d)));
    }
  }
  // Filter lag + one cycle of transport + noise of a 10 N, 0.2 Hz push: well under 0.5 N.
  EXPECT_LT(max_force_error, 0.5);
  // The second-order servo (30 Hz, ζ = 1) follows a 5 cm, 0.5 Hz sine within a few mm.
  EXPECT_LT(max_tracking_error, 0.005);
  // One FORCES + MOMENTS pair per cycle, none lost.
  EXPECT_GE(s.ctl->jr3[0]->status().counters.pairs - pairs0, 3990U);
  EXPECT_EQ(s.ctl->jr3[0]->status().counters.unpaired, 0U);
  for (std::size_t b = 0; b < s.host->bus_count(); ++b) {
    const auto st = s.host->bus_status(b);
    EXPECT_EQ(st.unclaimed, 0U) << s.host->bus_name(b);
    EXPECT_EQ(st.tx_busy, 0U);
    EXPECT_EQ(st.tx_delayed, 0U) << "a bus under 70 % load never delays";
    EXPECT_EQ(s.ctl->buses[b]->router->counters().unclaimed, 0U);
    EXPECT_EQ(s.ctl->buses[b]->port->counters().rx_dropped, 0U);
  }
  EXPECT_EQ(s.ctl->drives[0]->status().counters.malformed, 0U);
  EXPECT_EQ(s.ctl->jr3[0]->status().counters.malformed, 0U);
}

TEST(HilNodeHost, Jr3SilenceIsStaleWithinStaleCyclesAndRecovers) {
  LockStep s(mem_config());
  s.start();
  const int stale_cycles = s.cfg.can.jr3[0].stale_cycles;
  s.host->jr3(0).set_silent(true);
  const int n = s.run_until([&] { return s.ctl->jr3[0]->status().stale; }, 100);
  ASSERT_GT(n, 0);
  EXPECT_LE(n, stale_cycles + 1);
  EXPECT_FALSE(s.ctl->jr3[0]->wrench_valid());
  EXPECT_TRUE(s.ctl->jr3[1]->wrench_valid()) << "the other sensor is unaffected";
  s.host->jr3(0).set_silent(false);
  EXPECT_GT(s.run_until([&] { return s.ctl->jr3[0]->wrench_valid(); }, 10), 0);
}

TEST(HilNodeHost, DriveFaultIsDetectedAndClearedByAFaultReset) {
  LockStep s(mem_config());
  s.start();
  HilFault f;
  f.kind = HilFaultKind::drive_fault;
  f.bus = "master";
  ASSERT_EQ(apply_hil_fault(*s.host, f), 1U);
  auto& d = *s.ctl->drives[0];
  // Fault reaction (2 ms) → fault; the EMCY and the statusword arrive in the next cycles.
  const int n = s.run_until([&] { return d.status().fault && d.status().emcy; }, 20);
  ASSERT_GT(n, 0);
  EXPECT_LE(n, 5);
  EXPECT_TRUE(d.status().needs_stop());
  EXPECT_FALSE(d.status().live);
  EXPECT_EQ(d.status().last_emcy.error_code, 0x2310);
  EXPECT_TRUE(s.ctl->drives[1]->status().live) << "the slave's drive is unaffected";
  d.command(drivers::Cia402Request::fault_reset);
  ASSERT_GT(s.run_until([&] { return !d.status().fault; }, 20), 0);
  // drive_step re-enables it; live again from the actual position.
  EXPECT_GT(s.run_until([&] { return d.status().live; }, 50), 0);
}

TEST(HilNodeHost, HeartbeatLossIsDetectedWithinTheConsumerTimeout) {
  LockStep s(mem_config());
  s.start();
  const auto& p = s.cfg.can.drives[0];
  s.host->drive(0).set_heartbeat_enabled(false);
  auto& d = *s.ctl->drives[0];
  const int n = s.run_until([&] { return d.status().heartbeat_lost; }, 1000);
  ASSERT_GT(n, 0);
  // The last heartbeat came at most one producer period before the injection.
  const int timeout = static_cast<int>(std::lround(p.heartbeat_timeout_s / 0.001));
  const int period = static_cast<int>(std::lround(p.heartbeat_period_s / 0.001));
  EXPECT_LE(n, timeout + 2);
  EXPECT_GE(n, timeout - period - 1);
  EXPECT_TRUE(d.status().needs_stop());
}

TEST(HilNodeHost, BusOffDropsSetpointsAndBothNodesRecoverAfterRestart) {
  LockStep s(mem_config());
  s.start();
  auto& d = *s.ctl->drives[0];
  auto& j = *s.ctl->jr3[0];
  ASSERT_TRUE(s.host->set_bus_state(0, CanBusState::bus_off));
  const int n = s.run_until([&] { return d.status().bus_off; }, 10);
  ASSERT_GT(n, 0);
  EXPECT_LE(n, 1);
  EXPECT_EQ(s.ctl->buses[0]->port->state(), CanBusState::bus_off);
  EXPECT_GT(s.run_until([&] { return j.status().stale; }, 20), 0);
  const auto dropped = d.status().counters.setpoints_dropped;
  EXPECT_FALSE(d.set_target(0.01)) << "targets are refused, not queued";
  EXPECT_EQ(d.status().counters.setpoints_dropped, dropped + 1);
  EXPECT_TRUE(s.ctl->drives[1]->status().live) << "the slave bus is unaffected";
  ASSERT_TRUE(s.host->set_bus_state(0, CanBusState::error_active));
  EXPECT_GT(s.run_until([&] { return d.status().live && j.wrench_valid(); }, 100), 0);
  EXPECT_GE(s.ctl->buses[0]->port->counters().bus_off_events, 1U);
}

TEST(HilNodeHost, ErrorFramesMoveTheBusStateWithoutStoppingTheExchange) {
  LockStep s(mem_config());
  s.start();
  HilFault f;
  f.kind = HilFaultKind::error_passive;
  f.bus = "slave";
  ASSERT_EQ(apply_hil_fault(*s.host, f), 1U);
  s.cycle();
  auto& port = *s.ctl->buses[1]->port;
  EXPECT_EQ(port.state(), CanBusState::error_passive);
  EXPECT_GE(port.counters().error_frames, 1U);
  EXPECT_EQ(s.ctl->buses[0]->port->state(), CanBusState::error_active);
  for (int i = 0; i < 100; ++i) {
    s.cycle();
    ASSERT_TRUE(s.ctl->drives[1]->status().live);
    ASSERT_TRUE(s.ctl->jr3[1]->wrench_valid());
  }
  ASSERT_TRUE(
      s.host->inject_error_frame(1, drivers::make_can_state_frame(CanBusState::error_active)));
  s.cycle();
  EXPECT_EQ(port.state(), CanBusState::error_active);
}

TEST(HilNodeHost, MalformedAndUnknownFramesAreCountedAndIgnored) {
  LockStep s(mem_config());
  s.start();
  auto& d = *s.ctl->drives[0];
  auto& j = *s.ctl->jr3[0];
  HilFault f;
  f.kind = HilFaultKind::malformed;
  f.bus = "master";
  ASSERT_EQ(apply_hil_fault(*s.host, f), 2U);
  // A frame of a node nobody configured, and a 29-bit one.
  const std::uint8_t bytes[] = {1, 2, 3};
  ASSERT_EQ(s.host->inject_frame(0, drivers::make_can_frame(0x1A3, bytes)), drivers::CanIo::ok);
  auto ext = drivers::make_can_frame(0x123, bytes);
  ext.id = 0x1234567U | drivers::kCanEffFlag;
  ASSERT_EQ(s.host->inject_frame(0, ext), drivers::CanIo::ok);
  for (int i = 0; i < 20; ++i) s.cycle();
  EXPECT_EQ(d.status().counters.malformed, 1U);
  EXPECT_EQ(j.status().counters.malformed, 1U);
  EXPECT_EQ(s.ctl->buses[0]->router->counters().unclaimed, 2U);
  EXPECT_EQ(s.host->bus_status(0).unclaimed, 2U) << "no simulated node takes them either";
  EXPECT_TRUE(d.status().live);
  EXPECT_FALSE(d.status().needs_stop());
  EXPECT_TRUE(j.wrench_valid());
}

TEST(HilNodeHost, AnOverSubscribedBusDelaysFramesAndTheDriversGoStale) {
  auto c = mem_config();
  // Three more drives on the master bus: 4 × 325 µs + SYNC + JR3 ≈ 157 % of a 1 ms cycle.
  for (int node = 2; node <= 4; ++node) {
    auto d = c.can.drives[0];
    d.node_id = node;
    c.can.drives.push_back(d);
  }
  const auto load = drivers::estimate_can_bus_load(c.can, 1000.0);
  ASSERT_GT(load[0].load, 1.0);
  ASSERT_LT(load[1].load, drivers::kCanLoadLimit);
  LockStep s(c);
  // Start-up traffic (SDO, one frame at a time) fits; the cyclic traffic does not.
  bool any_stale = false;
  for (int i = 0; i < 3000 && !any_stale; ++i) {
    s.cycle();
    for (std::size_t k = 0; k < s.ctl->drives.size(); ++k) {
      if (s.cfg.can.drives[k].bus == "master" && s.ctl->drives[k]->status().stale) {
        any_stale = true;
      }
    }
    if (s.ctl->jr3[0]->status().stale) any_stale = true;
  }
  EXPECT_TRUE(any_stale) << "a driver on the over-subscribed bus sees late data";
  const auto st = s.host->bus_status(0);
  const auto ctl_counters = s.ctl->buses[0]->port->counters();
  EXPECT_GT(st.tx_delayed + ctl_counters.tx_delayed, 0U);
  EXPECT_GT(st.tx_busy + ctl_counters.tx_busy, 0U) << "the backlog fills up";
  // The bus with one drive and a JR3 is untouched.
  EXPECT_EQ(s.host->bus_status(1).tx_delayed, 0U);
  EXPECT_EQ(s.ctl->buses[1]->port->counters().tx_delayed, 0U);
}

TEST(HilNodeHost, TheTickAllocatesNothing) {
  HilNodeHostOptions o;
  o.record_candump = true;
  LockStep s(mem_config(), o);
  s.start();
  std::size_t allocations = 0;
  for (int i = 0; i < 500; ++i) {
    s.clock.advance_ns(kCycleNs);
    const std::int64_t now = s.clock.now_ns();
    s.ctl->cycle(now, [&] { s.ctl->drive_step([&](std::size_t k) { return s.target(k); }); });
    const test::AllocationCounter counter;
    s.host->step(now);
    apply_hil_fault(*s.host, HilFault{HilFaultKind::bus_restart, "", 0.0});
    allocations += counter.count();
  }
  EXPECT_EQ(allocations, 0U);
}

TEST(HilNodeHost, RecordsEveryFrameOfTheBusForCandump) {
  HilNodeHostOptions o;
  o.record_candump = true;
  LockStep s(mem_config(), o);
  for (int i = 0; i < 200; ++i) s.cycle();
  std::ostringstream log;
  drivers::CandumpWriter w(log);
  const std::size_t lines = s.host->flush_candump(0, w);
  // Everything both sides sent on the bus, once.
  const auto sent =
      s.host->port(0).counters().tx_frames + s.ctl->buses[0]->port->counters().tx_frames;
  EXPECT_EQ(lines, sent);
  EXPECT_EQ(s.host->candump_dropped(0), 0U);
  EXPECT_NE(log.str().find(" master 710#"), std::string::npos) << "the JR3 BOOTUP";
  EXPECT_NE(log.str().find(" master 000#"), std::string::npos) << "the controller's NMT";
}

TEST(HilNodeHost, RejectsWhatItCannotHost) {
  auto c = mem_config();
  c.can.buses[0].name = "a-very-long-bus-name";
  for (auto& d : c.can.drives) d.bus = d.bus == "master" ? c.can.buses[0].name : d.bus;
  for (auto& j : c.can.jr3) j.bus = j.bus == "master" ? c.can.buses[0].name : j.bus;
  HilNodeHostOptions o;
  o.record_candump = true;
  drivers::ManualCanClock clock;
  try {
    HilNodeHost host(c, clock, o);
    FAIL() << "accepted a 20-character candump interface";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'a-very-long-bus-name'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("1–15 characters"), std::string::npos);
  }
  auto many = mem_config();
  for (int node = 2; node <= 40; ++node) {
    auto d = many.can.drives[0];
    d.node_id = node;
    many.can.drives.push_back(d);
  }
  EXPECT_THROW(HilNodeHost(many, clock), std::invalid_argument);
  o.profile.push_amplitude_n = -1.0;
  EXPECT_THROW(HilNodeHost(mem_config(), clock, o), std::invalid_argument);
}

TEST(HilForceProfile, ToolWeightOnBothAndThePushOnlyOnTheMaster) {
  ForceProfile p;
  p.push_amplitude_n = 10.0;
  p.push_frequency_hz = 0.25;
  p.push_direction = {0.0, 2.0, 0.0};  // normalised
  const std::array<double, 3> g{0.0, 0.0, -9.81};
  const auto slave = profile_wrench(p, false, 0.5, g, 0.0, 1.0);
  EXPECT_DOUBLE_EQ(slave.force_n[2], -4.905);
  EXPECT_DOUBLE_EQ(slave.force_n[1], 0.0);
  const auto master = profile_wrench(p, true, 0.5, g, 0.0, 1.0);  // sin(π/2) = 1
  EXPECT_NEAR(master.force_n[1], 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(master.force_n[2], -4.905);
  p.tool_weight = false;
  EXPECT_DOUBLE_EQ(profile_wrench(p, true, 0.5, g, 0.0, 1.0).force_n[2], 0.0);
}

TEST(HilForceProfile, TheSeedPicksThePhaseReproducibly) {
  auto run = [](std::uint64_t seed) {
    HilNodeHostOptions o;
    o.profile.seed = seed;
    o.profile.tool_weight = false;
    drivers::ManualCanClock clock;
    HilNodeHost host(
        test::hil_test_configuration("mem", "seed-" + std::to_string(seed) + "-" + test_name()),
        clock, o);
    clock.set_ns(1000);
    host.step(clock.now_ns());
    return host.jr3_load(0).force_n[0];
  };
  EXPECT_DOUBLE_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

TEST(HilFault, ParsesKindBusAndTime) {
  std::string why;
  auto f = parse_hil_fault("drive-fault:master0@2.5", why);
  ASSERT_TRUE(f) << why;
  EXPECT_EQ(f->kind, HilFaultKind::drive_fault);
  EXPECT_EQ(f->bus, "master0");
  EXPECT_DOUBLE_EQ(f->at_s, 2.5);
  f = parse_hil_fault("bus-off@0", why);
  ASSERT_TRUE(f) << why;
  EXPECT_EQ(f->kind, HilFaultKind::bus_off);
  EXPECT_TRUE(f->bus.empty());
  EXPECT_EQ(to_string(HilFaultKind::jr3_silence), "jr3-silence");
  f = parse_hil_fault("jr3-resume@1.5", why);
  ASSERT_TRUE(f) << why;
  EXPECT_EQ(f->kind, HilFaultKind::jr3_resume);
  f = parse_hil_fault("recover@3", why);
  ASSERT_TRUE(f) << why;
  EXPECT_EQ(f->kind, HilFaultKind::recover);
}

// scripts/soak.sh: a silenced (or frozen) sensor talks again after jr3-resume; `recover` is the
// operator's request, which teleassist-hil sends, so the host itself is not touched by it.
TEST(HilFault, Jr3ResumeEndsASilenceAndRecoverTouchesNoNode) {
  LockStep s(mem_config());
  s.start();
  EXPECT_EQ(apply_hil_fault(*s.host, HilFault{HilFaultKind::jr3_silence, "", 0.0}), 2U);
  ASSERT_GT(s.run_until([&] { return s.ctl->jr3[0]->status().stale; }, 100), 0);
  EXPECT_EQ(apply_hil_fault(*s.host, HilFault{HilFaultKind::jr3_resume, "", 0.0}), 2U);
  EXPECT_GT(s.run_until([&] { return s.ctl->jr3[0]->wrench_valid(); }, 10), 0);
  EXPECT_GT(s.run_until([&] { return s.ctl->jr3[1]->wrench_valid(); }, 10), 0);
  EXPECT_EQ(apply_hil_fault(*s.host, HilFault{HilFaultKind::recover, "", 0.0}), 0U);
}

TEST(HilFault, RejectsMalformedSpecificationsNamingTheProblem) {
  struct Case {
    const char* text;
    const char* message;
  };
  const Case cases[] = {
      {"drive-fault", "no '@'"},
      {"drive-fault@", "a time in seconds"},
      {"drive-fault@-1", "a time in seconds"},
      {"drive-fault@1s", "got '1s'"},
      {"drive-fault:@1", "a bus name after ':'"},
      {"melt@1", "got 'melt'"},
  };
  for (const auto& c : cases) {
    std::string why;
    EXPECT_FALSE(parse_hil_fault(c.text, why)) << c.text;
    EXPECT_NE(why.find(c.message), std::string::npos) << c.text << " → " << why;
    EXPECT_EQ(why.rfind("expected", 0), 0U) << why;
  }
}

TEST(HilFault, AnUnknownBusTouchesNothing) {
  LockStep s(mem_config());
  EXPECT_EQ(apply_hil_fault(s.host.operator*(), HilFault{HilFaultKind::bus_off, "nope", 0.0}), 0U);
  EXPECT_EQ(apply_hil_fault(*s.host, HilFault{HilFaultKind::jr3_silence, "", 0.0}), 2U);
}

}  // namespace
}  // namespace teleassist::hil_mocks

// ---------------------------------------------------------------------------------------------
// The full plant (HilNodeHostOptions::plant)

namespace teleassist::hil_mocks {
namespace {

TEST(HilNodeHostPlant, FeedsTheMeasuredJointsToThePlantAndItsWrenchToTheSensors) {
  const auto c = mem_config();
  Plant plant(c, 3);
  HilNodeHostOptions o;
  o.plant = &plant;
  LockStep s(c, o);
  s.start();
  for (int i = 0; i < 1500; ++i) s.cycle();
  // The plant sees the joints as the drives measure them at the start of the tick (their
  // servos advance afterwards, in on_cycle, as the TPDOs are sent).
  std::vector<double> measured;
  for (std::size_t d = 0; d < s.host->drive_count(); ++d) {
    measured.push_back(s.host->drive(d).position());
  }
  s.cycle();
  const PlantOutputs& out = s.host->plant_outputs();
  for (std::size_t d = 0; d < s.host->drive_count(); ++d) {
    // 1-DOF: the tool moves along base x.
    const double tool_x = c.can.drives[d].device == config::DeviceRole::master
                              ? out.master_position_m[0]
                              : out.slave_position_m[0];
    EXPECT_NEAR(tool_x, measured[d], 1e-12);
  }
  EXPECT_NE(out.master_position_m[0], 0.0);  // the target sine moved it
  // Every sensor is loaded with the plant's wrench of its device, not the scripted profile.
  for (std::size_t j = 0; j < s.host->jr3_count(); ++j) {
    const std::size_t device = c.can.jr3[j].device == config::DeviceRole::master
                                   ? rt_core::kMasterDevice
                                   : rt_core::kSlaveDevice;
    EXPECT_EQ(s.host->jr3_load(j).force_n, out.sensor_wrench[device].force_n);
    EXPECT_EQ(s.host->jr3_load(j).moment_nm, out.sensor_wrench[device].moment_nm);
  }
  EXPECT_EQ(out.operator_input.deadman_pressed, 1);
  EXPECT_EQ(out.operator_input.gripper_closed, 1);
}

TEST(HilNodeHostPlant, TheTickWithThePlantAllocatesNothing) {
  const auto c = mem_config();
  Plant plant(c, 4);
  HilNodeHostOptions o;
  o.plant = &plant;
  LockStep s(c, o);
  s.start();
  std::size_t allocations = 0;
  for (int i = 0; i < 1500; ++i) {
    s.clock.advance_ns(kCycleNs);
    const std::int64_t now = s.clock.now_ns();
    s.ctl->cycle(now, [&] { s.ctl->drive_step([&](std::size_t k) { return s.target(k); }); });
    const test::AllocationCounter counter;
    s.host->step(now);
    allocations += counter.count();
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_GE(s.host->plant_outputs().phase_index, 0);  // into the first phase (after 1 s)
}

// teleassist-hil --loop: a new Plant moved into the host's and its clock restarted begins with
// the start delay again (phase -1), then the first phase.
TEST(HilNodeHostPlant, ARestartedPlantClockBeginsTheScenarioAgain) {
  const auto c = mem_config();
  Plant plant(c, 4);
  HilNodeHostOptions o;
  o.plant = &plant;
  LockStep s(c, o);
  s.start();
  for (int i = 0; i < 1500; ++i) s.cycle();
  ASSERT_GE(s.host->plant_outputs().phase_index, 0);
  plant = Plant(c, 5);
  s.host->restart_plant_clock();
  s.cycle();
  EXPECT_EQ(s.host->plant_outputs().phase_index, -1);
  for (int i = 0; i < 1500; ++i) s.cycle();
  EXPECT_GE(s.host->plant_outputs().phase_index, 0);
}

TEST(HilNodeHostPlant, WithoutAPlantTheOutputsStayDefault) {
  LockStep s(mem_config());
  s.start();
  EXPECT_EQ(s.host->plant_outputs().phase_index, -1);
  EXPECT_EQ(s.host->plant_outputs().ground_truth_task, ipc::kNoLabel);
}

}  // namespace
}  // namespace teleassist::hil_mocks
