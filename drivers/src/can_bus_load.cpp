// Worst-case cyclic bus load of a configuration.
#include "teleassist/drivers/can_bus_load.hpp"

#include "teleassist/drivers/can_bit_timing.hpp"

namespace teleassist::drivers {

std::vector<CanBusLoad> estimate_can_bus_load(const config::CanParameters& can,
                                              double cycle_rate_hz) {
  std::vector<CanBusLoad> out;
  const double cycle_s = 1.0 / cycle_rate_hz;
  for (const auto& bus : can.buses) {
    const auto rate = static_cast<double>(bus.bitrate_bps);
    const auto frame_s = [rate](std::uint32_t bytes) {
      return static_cast<double>(can_classic_frame_bits(false, bytes)) / rate;
    };
    CanBusLoad load;
    load.bus = bus.name;
    double wire = 0.0;
    for (const auto& d : can.drives) {
      if (d.bus != bus.name) continue;
      ++load.drives;
      wire += frame_s(kCia402Rpdo1Bytes) + frame_s(kCia402Tpdo1Bytes) + frame_s(kCia402Tpdo2Bytes);
      wire += frame_s(1) * cycle_s / d.heartbeat_period_s;
    }
    const bool sync_on_bus = load.drives > 0;  // every bus with drives has a SyncProducer
    if (sync_on_bus) wire += frame_s(0);       // SYNC
    for (const auto& j : can.jr3) {
      if (j.bus != bus.name) continue;
      ++load.jr3;
      const double pair_s = 2.0 * frame_s(kJr3FrameBytes);
      // One pair per SYNC while acquisition runs, whatever the mode (firmware main.cpp).
      if (sync_on_bus) wire += pair_s;
      if (j.acquisition == config::Jr3Acquisition::async)
        wire += pair_s * cycle_s / j.sample_period_s;
    }
    load.wire_time_per_cycle_s = wire;
    load.load = wire / cycle_s;
    out.push_back(load);
  }
  return out;
}

}  // namespace teleassist::drivers
