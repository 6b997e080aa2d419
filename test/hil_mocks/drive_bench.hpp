#pragma once
// Test bench: a Cia402Drive (+ SyncProducer) on one LoopbackCanPort, a SimulatedDrive on the
// other, a CanNodeRouter on each side and a simulated 1 ms clock. One cycle() is one control
// cycle of the master followed by one tick of the simulated drive.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string_view>

#include "loopback_can_port.hpp"
#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/cia402_drive.hpp"
#include "teleassist/hil_mocks/simulated_drive.hpp"

namespace teleassist::test {

inline config::DriveParameters bench_drive_parameters(int node = 5) {
  config::DriveParameters p;
  p.bus = "can0";
  p.node_id = node;
  p.counts_per_unit = 1.0e5;
  p.heartbeat_period_s = 0.1;
  p.heartbeat_timeout_s = 0.25;
  p.sdo_timeout_s = 0.1;
  p.stale_cycles = 5;
  return p;
}

inline hil_mocks::SimulatedDriveParameters bench_sim_parameters(int node = 5) {
  hil_mocks::SimulatedDriveParameters p;
  p.node_id = node;
  p.counts_per_unit = 1.0e5;
  p.initial_position = 0.25;
  return p;
}

// A CanPort with fixed storage (no allocation on send), to measure the driver alone.
class FixedCapturePort final : public drivers::CanPort {
 public:
  drivers::CanIo send(const drivers::CanFrame& frame) noexcept override {
    if (state_ == drivers::CanBusState::bus_off) return drivers::CanIo::bus_off;
    if (count == frames.size()) return drivers::CanIo::busy;
    frames[count++] = frame;
    return drivers::CanIo::ok;
  }
  drivers::CanIo receive(drivers::CanFrame& /*frame*/) noexcept override {
    return drivers::CanIo::empty;
  }
  [[nodiscard]] drivers::CanBusState state() const noexcept override { return state_; }
  [[nodiscard]] drivers::CanPortCounters counters() const noexcept override { return {}; }
  [[nodiscard]] bool fd_enabled() const noexcept override { return false; }
  [[nodiscard]] std::string_view uri() const noexcept override { return "test:capture"; }
  void set_state(drivers::CanBusState s) noexcept { state_ = s; }

  std::array<drivers::CanFrame, 64> frames{};
  std::size_t count = 0;

 private:
  drivers::CanBusState state_ = drivers::CanBusState::error_active;
};

struct DriveBench {
  static constexpr std::int64_t kPeriodNs = 1000000;

  explicit DriveBench(const config::DriveParameters& dp = bench_drive_parameters(),
                      const hil_mocks::SimulatedDriveParameters& sp = bench_sim_parameters(),
                      double cycle_period_s = 0.001)
      : drive(dp, cycle_period_s), sim(sp) {
    LoopbackCanPort::connect(master_port, drive_port);
    master.attach(drive);
    master.attach(sync);  // after the drive: RPDOs, then SYNC
    slave.attach(sim);
  }

  // One cycle; `step` runs between receive and transmit (the owner's control step).
  void cycle(const std::function<void()>& step = {}) {
    now_ns += kPeriodNs;
    master_port.now_ns = now_ns;
    drive_port.now_ns = now_ns;
    master.receive_all(now_ns);
    if (step) step();
    master.transmit_all(now_ns);
    slave.receive_all(now_ns);
    slave.transmit_all(now_ns);
    ++cycles;
  }
  // Runs until pred() (checked after each cycle) or max_cycles; returns cycles used or -1.
  int run_until(const std::function<bool()>& pred, int max_cycles,
                const std::function<void()>& step = {}) {
    for (int i = 1; i <= max_cycles; ++i) {
      cycle(step);
      if (pred()) return i;
    }
    return -1;
  }
  int configure_and_enable(int max_cycles = 500) {
    const int c1 = run_until(
        [&] { return drive.status().phase == drivers::DrivePhase::operational; }, max_cycles);
    if (c1 < 0) return -1;
    drive.command(drivers::Cia402Request::enable);
    const int c2 = run_until([&] { return drive.status().live; }, max_cycles);
    return c2 < 0 ? -1 : c1 + c2;
  }

  LoopbackCanPort master_port{"test:master"};
  LoopbackCanPort drive_port{"test:drive"};
  drivers::CanNodeRouter<> master{master_port};
  drivers::CanNodeRouter<> slave{drive_port};
  drivers::Cia402Drive drive;
  drivers::SyncProducer sync;
  hil_mocks::SimulatedDrive sim;
  std::int64_t now_ns = 0;
  std::int64_t cycles = 0;
};

}  // namespace teleassist::test
