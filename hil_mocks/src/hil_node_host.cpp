// HilNodeHost: simulated JR3 and CiA 402 nodes on every configured bus (docs/hil.md).
#include "teleassist/hil_mocks/hil_node_host.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "teleassist/drivers/can_port_factory.hpp"
#include "teleassist/drivers/shm_can_port.hpp"
#include "teleassist/drivers/virtual_can_bus.hpp"

namespace teleassist::hil_mocks {
namespace {

const char* jr3_mode_name(SimulatedJr3Mode m) noexcept {
  switch (m) {
    case SimulatedJr3Mode::booting:
      return "booting";
    case SimulatedJr3Mode::stopped:
      return "stopped";
    case SimulatedJr3Mode::sync:
      return "sync";
    case SimulatedJr3Mode::async:
      return "streaming";
  }
  return "?";
}

const config::DeviceParameters& device_of(const config::Configuration& c, config::DeviceRole role) {
  return role == config::DeviceRole::master ? c.devices.master : c.devices.slave;
}

}  // namespace

ProfileWrench profile_wrench(const ForceProfile& profile, bool master, double tool_mass_kg,
                             const std::array<double, 3>& gravity_m_per_s2, double phase_rad,
                             double t_s) noexcept {
  ProfileWrench w;
  if (profile.tool_weight) {
    for (std::size_t k = 0; k < 3; ++k) w.force_n[k] = tool_mass_kg * gravity_m_per_s2[k];
  }
  if (master && t_s >= profile.push_delay_s) {
    const auto& u = profile.push_direction;
    const double norm = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    if (norm > 0.0) {
      const double push =
          profile.push_amplitude_n *
          std::sin(2.0 * std::numbers::pi * profile.push_frequency_hz * t_s + phase_rad);
      for (std::size_t k = 0; k < 3; ++k) w.force_n[k] += push * u[k] / norm;
    }
  }
  return w;
}

HilNodeHost::HilNodeHost(const config::Configuration& config, drivers::CanClock& clock,
                         const HilNodeHostOptions& options)
    : profile_(options.profile), plant_(options.plant), gravity_(config.devices.gravity_m_per_s2) {
  if (!(profile_.push_delay_s >= 0.0 && profile_.push_delay_s <= 3600.0)) {
    throw std::invalid_argument(fmt::format(
        "force profile: push_delay_s expected [0, 3600], got {}", profile_.push_delay_s));
  }
  if (!(profile_.push_amplitude_n >= 0.0 && profile_.push_amplitude_n <= 1000.0)) {
    throw std::invalid_argument(fmt::format(
        "force profile: push_amplitude_n expected [0, 1000], got {}", profile_.push_amplitude_n));
  }
  if (!(profile_.push_frequency_hz >= 0.0 && profile_.push_frequency_hz <= 50.0)) {
    throw std::invalid_argument(fmt::format(
        "force profile: push_frequency_hz expected [0, 50], got {}", profile_.push_frequency_hz));
  }
  std::mt19937_64 rng(profile_.seed);
  phase_rad_ = std::uniform_real_distribution<double>(0.0, 2.0 * std::numbers::pi)(rng);

  const auto& can = config.can;
  for (const auto& b : can.buses) {
    auto bus = std::make_unique<Bus>();
    bus->name = b.name;
    bus->port = drivers::open_can_port(b, clock, options.budget_period_ns);
    bus->router = std::make_unique<drivers::CanNodeRouter<32>>(*bus->port);
    if (options.record_candump) {
      if (b.name.empty() || b.name.size() > 15) {
        throw std::invalid_argument(
            fmt::format("CAN bus '{}': a candump interface name needs 1–15 characters, got {}",
                        b.name, b.name.size()));
      }
      bus->listener = drivers::open_can_port(b, clock, options.budget_period_ns);
      bus->recorder = std::make_unique<drivers::CandumpRecorder>(b.name, options.candump_capacity);
    }
    buses_.push_back(std::move(bus));
  }
  const auto bus_index = [&](const std::string& name, const char* what, int node) {
    const std::size_t i = find_bus(name);
    if (i == buses_.size()) {
      throw std::invalid_argument(
          fmt::format("{} node {}: bus '{}' is not in can.buses", what, node, name));
    }
    return i;
  };
  const auto attach = [&](std::size_t bus, drivers::CanNode& node, const char* what, int id) {
    if (!buses_[bus]->router->attach(node)) {
      throw std::invalid_argument(fmt::format("CAN bus '{}': more than 32 simulated nodes ({} {})",
                                              buses_[bus]->name, what, id));
    }
  };

  for (std::size_t i = 0; i < can.jr3.size(); ++i) {
    const auto& j = can.jr3[i];
    SimulatedJr3Parameters p;
    p.node_id = j.node_id;
    p.seed = profile_.seed + 1000 + i;  // distinct from the phase stream
    Jr3Slot slot;
    slot.node = std::make_unique<SimulatedJr3>(p);
    slot.bus = bus_index(j.bus, "JR3", j.node_id);
    slot.master = j.device == config::DeviceRole::master;
    slot.tool_mass_kg = device_of(config, j.device).tool_load.mass_kg;
    attach(slot.bus, *slot.node, "JR3", j.node_id);
    jr3_.push_back(std::move(slot));
  }
  for (const auto& d : can.drives) {
    SimulatedDriveParameters p;
    p.node_id = d.node_id;
    p.counts_per_unit = d.counts_per_unit;
    // Commissioned like the real drives (docs/can.md "Controller heartbeat"): 0x1016 watches
    // the controller's heartbeat with the drive's heartbeat_timeout_s, 0x6007 = quick stop.
    p.heartbeat_consumer_node = config.can.controller_node_id;
    p.heartbeat_consumer_ms =
        static_cast<int>(std::min(65535.0, std::round(d.heartbeat_timeout_s * 1000.0)));
    p.abort_connection_option = 3;
    // The identity the configuration expects (0x1018), as the real drive would answer it.
    if (d.vendor_id >= 0) p.vendor_id = static_cast<std::uint32_t>(d.vendor_id);
    if (d.product_code >= 0) p.product_code = static_cast<std::uint32_t>(d.product_code);
    if (d.serial_number >= 0) p.serial_number = static_cast<std::uint32_t>(d.serial_number);
    const auto& dev = device_of(config, d.device);
    const auto joint = static_cast<std::size_t>(d.joint);
    if (joint < dev.kinematics.joints.size()) {
      const auto& jp = dev.kinematics.joints[joint];
      p.min_position = jp.lower;
      p.max_position = jp.upper;
      p.max_velocity = jp.max_velocity;
    }
    // Power up at home (the controller starts from the actual position anyway).
    if (joint < dev.home.size()) p.initial_position = dev.home[joint];
    if (p.initial_position < p.min_position || p.initial_position > p.max_position) {
      p.initial_position = 0.5 * (p.min_position + p.max_position);
    }
    DriveSlot slot;
    slot.node = std::make_unique<SimulatedDrive>(p);
    slot.bus = bus_index(d.bus, "drive", d.node_id);
    slot.device =
        d.device == config::DeviceRole::master ? rt_core::kMasterDevice : rt_core::kSlaveDevice;
    slot.joint = joint;
    attach(slot.bus, *slot.node, "drive", d.node_id);
    drives_.push_back(std::move(slot));
  }
}

HilNodeHost::~HilNodeHost() = default;

std::size_t HilNodeHost::find_bus(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < buses_.size(); ++i) {
    if (buses_[i]->name == name) return i;
  }
  return buses_.size();
}

void HilNodeHost::step(std::int64_t now_ns) noexcept {
  if (!started_) {
    start_ns_ = now_ns;
    plant_start_ns_ = now_ns;
    started_ = true;
  }
  if (restart_plant_clock_) {
    plant_start_ns_ = now_ns;
    restart_plant_clock_ = false;
  }
  const double t_s = static_cast<double>(now_ns - start_ns_) * 1e-9;
  for (auto& b : buses_) b->router->receive_all(now_ns);
  // The plant: the drives' servos advance inside their on_cycle (in transmit_all); the sensors
  // read the full plant at the joints measured at the start of this tick (1 ms older than the
  // TPDOs of this tick, like a sensor sampled at the SYNC), or the scripted profile.
  if (plant_ != nullptr) {
    for (const auto& d : drives_) {
      if (d.joint >= rt_core::kMaxCycleJoints) continue;
      plant_joints_.position[d.device][d.joint] = d.node->position();
      plant_joints_.velocity[d.device][d.joint] = d.node->velocity();
    }
    plant_->step(static_cast<double>(now_ns - plant_start_ns_) * 1e-9, plant_joints_,
                 plant_outputs_);
    for (auto& j : jr3_) {
      j.load =
          plant_outputs_.sensor_wrench[j.master ? rt_core::kMasterDevice : rt_core::kSlaveDevice];
      j.node->set_wrench(j.load.force_n, j.load.moment_nm);
    }
  } else {
    for (auto& j : jr3_) {
      j.load = profile_wrench(profile_, j.master, j.tool_mass_kg, gravity_, phase_rad_, t_s);
      j.node->set_wrench(j.load.force_n, j.load.moment_nm);
    }
  }
  for (auto& b : buses_) b->router->transmit_all(now_ns);
  for (auto& b : buses_) {
    if (b->recorder) b->recorder->drain(*b->listener);
  }
}

HilBusStatus HilNodeHost::bus_status(std::size_t bus) const noexcept {
  const Bus& b = *buses_[bus];
  const auto c = b.port->counters();
  HilBusStatus s;
  s.frames_received = c.rx_frames;
  s.frames_sent = c.tx_frames;
  s.tx_busy = c.tx_busy;
  s.tx_delayed = c.tx_delayed;
  s.unclaimed = b.router->counters().unclaimed;
  s.state = b.port->state();
  return s;
}

bool HilNodeHost::set_bus_state(std::size_t bus, drivers::CanBusState state) noexcept {
  drivers::CanPort* p = buses_[bus]->port.get();
  if (auto* v = dynamic_cast<drivers::VirtualCanPort*>(p)) {
    v->bus().set_state(state);
    return true;
  }
  if (auto* s = dynamic_cast<drivers::ShmCanPort*>(p)) {
    s->set_bus_state(state);
    return true;
  }
  return false;
}

bool HilNodeHost::inject_error_frame(std::size_t bus, const drivers::CanFrame& frame) noexcept {
  drivers::CanPort* p = buses_[bus]->port.get();
  if (auto* v = dynamic_cast<drivers::VirtualCanPort*>(p)) {
    v->bus().inject_error_frame(frame);
    return true;
  }
  if (auto* s = dynamic_cast<drivers::ShmCanPort*>(p)) {
    s->inject_error_frame(frame);
    return true;
  }
  return false;
}

drivers::CanIo HilNodeHost::inject_frame(std::size_t bus, const drivers::CanFrame& frame) noexcept {
  drivers::CanPort& p = *buses_[bus]->port;
  if (auto* v = dynamic_cast<drivers::VirtualCanPort*>(&p)) return v->bus().inject_frame(frame);
  // Any other port: the host's own endpoint sends it, every other endpoint receives it.
  return p.send(frame);
}

std::size_t HilNodeHost::flush_candump(std::size_t bus, drivers::CandumpWriter& writer) {
  Bus& b = *buses_[bus];
  return b.recorder ? b.recorder->flush(writer) : 0;
}

std::uint64_t HilNodeHost::candump_dropped(std::size_t bus) const noexcept {
  const Bus& b = *buses_[bus];
  return b.recorder ? b.recorder->dropped() : 0;
}

std::string HilNodeHost::status_line() {
  std::string out;
  for (auto& b : buses_) {
    const auto c = b->port->counters();
    out += fmt::format("{}{} rx={} tx={}", out.empty() ? "" : " ", b->name,
                       c.rx_frames - b->reported_rx, c.tx_frames - b->reported_tx);
    if (b->port->state() != drivers::CanBusState::error_active) out += " BUS-NOT-ACTIVE";
    b->reported_rx = c.rx_frames;
    b->reported_tx = c.tx_frames;
  }
  out += " |";
  for (const auto& j : jr3_) {
    out += fmt::format(" jr3 {}/{} {}", buses_[j.bus]->name, j.node->node_id(),
                       jr3_mode_name(j.node->mode()));
  }
  for (const auto& d : drives_) {
    out += fmt::format(" drive {}/{} {}:{}", buses_[d.bus]->name, d.node->node_id(),
                       drivers::canopen::to_string(d.node->nmt_state()),
                       drivers::cia402::to_string(d.node->state()));
  }
  return out;
}

}  // namespace teleassist::hil_mocks
