#pragma once
// HilNodeHost: the far side of every configured CAN bus [DESIGN §8, docs/hil.md]. From a
// config::Configuration it opens each bus of `can.buses` (open_can_port: `shm:` for the
// real-time HIL process, `mem:` for an in-process lock-step run) and hosts on it the simulated
// node of every configured JR3 (SimulatedJr3) and CiA 402 drive (SimulatedDrive), one
// CanNodeRouter per bus. step(now) is one 1 ms tick of every node on every bus: drain the
// port, update the plant, let every node send.
//
// The plant: every simulated drive follows its own CSP targets with its built-in second-order
// servo. The force sensors read either a scripted ForceProfile (default: the tool weight and,
// on the master, a slow sinusoidal push) or, with HilNodeHostOptions::plant, the full Plant
// (plant.hpp: environment of the scenario, operator model, ground truth) fed with the drives'
// measured joint positions and velocities.
//
// Fault injection reaches every node through jr3()/drive() (their own hooks) and every bus
// through set_bus_state(), inject_error_frame() and inject_frame(). Optionally each bus gets a
// listening endpoint whose traffic a CandumpRecorder collects (drained in step(), written by a
// non-RT thread with flush_candump()).
//
// RT contract: step() and the fault hooks are noexcept and allocation-free after construction
// (proven by hil_node_host_test); construction opens ports and may throw.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "teleassist/config/parameters.hpp"
#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/can_port.hpp"
#include "teleassist/drivers/candump.hpp"
#include "teleassist/hil_mocks/plant.hpp"
#include "teleassist/hil_mocks/profile_wrench.hpp"
#include "teleassist/hil_mocks/simulated_drive.hpp"
#include "teleassist/hil_mocks/simulated_jr3.hpp"

namespace teleassist::hil_mocks {

// The scripted load of the force sensors (sensor frame assumed aligned with the device base
// frame: good enough for a flange pointing down at home; the real plant will rotate it).
//   slave:  F = m_tool · g
//   master: F = m_tool · g + A · sin(2π f t + φ) · u,  φ = uniform [0, 2π) from `seed`
// plus each sensor's Gaussian noise (SimulatedJr3Parameters, seeded from `seed` + index).
struct ForceProfile {
  double push_amplitude_n = 10.0;  // A: peak operator push on the master sensor; [0, 1000]
  double push_frequency_hz = 0.2;  // f: a slow push back and forth; [0, 50]
  // No push before this time (s since the start), so the JR3s zero with the handle released.
  double push_delay_s = 0.0;                            // [0, 3600]
  std::array<double, 3> push_direction{1.0, 0.0, 0.0};  // u (normalised; zero = no push)
  bool tool_weight = true;  // add m_tool · g from `devices.<device>.tool_load` and gravity
  std::uint64_t seed = 1;   // phase φ and the sensors' noise seeds
};

struct HilNodeHostOptions {
  ForceProfile profile;
  std::int64_t budget_period_ns = 1'000'000;  // bit-time budget of mem:/shm: buses (1 kHz)
  bool record_candump = false;                // a listening endpoint + CandumpRecorder per bus
  std::size_t candump_capacity = 65536;       // frames buffered per bus between flushes
  // The full plant (plant.hpp): when set, step() gathers every drive's measured position and
  // velocity, runs plant->step and loads each JR3 with the plant's sensor wrench instead of
  // `profile`. Not owned; must outlive the host. nullptr = the scripted ForceProfile.
  Plant* plant = nullptr;
};

// RT-safe. The profile's wrench for one device at `t_s` seconds since the start; `tool_mass_kg`
// and `gravity` come from the devices section, `phase_rad` is φ.
[[nodiscard]] ProfileWrench profile_wrench(const ForceProfile& profile, bool master,
                                           double tool_mass_kg,
                                           const std::array<double, 3>& gravity_m_per_s2,
                                           double phase_rad, double t_s) noexcept;

struct HilBusStatus {
  std::uint64_t frames_received = 0;  // by the host's endpoint (the controller's frames)
  std::uint64_t frames_sent = 0;      // by the host's endpoint (the simulated nodes')
  std::uint64_t tx_busy = 0;
  std::uint64_t tx_delayed = 0;
  std::uint64_t unclaimed = 0;  // frames no simulated node accepted
  drivers::CanBusState state = drivers::CanBusState::error_active;
};

class HilNodeHost {
 public:
  // Non-RT. Opens every bus of `config.can` with `clock` as the time base of mem:/shm: buses
  // and creates the simulated nodes. Throws std::invalid_argument for a configuration it cannot
  // host (a bus with more nodes than a router takes, a bus name unusable as a candump
  // interface when recording) and what open_can_port throws.
  explicit HilNodeHost(const config::Configuration& config,
                       drivers::CanClock& clock = drivers::monotonic_can_clock(),
                       const HilNodeHostOptions& options = {});
  ~HilNodeHost();
  HilNodeHost(const HilNodeHost&) = delete;
  HilNodeHost& operator=(const HilNodeHost&) = delete;
  HilNodeHost(HilNodeHost&&) = delete;
  HilNodeHost& operator=(HilNodeHost&&) = delete;

  // RT-safe. One tick at `now_ns` (the clock's time): per bus receive, plant, transmit; the
  // candump listeners are drained last so the tick's own frames are in the log.
  void step(std::int64_t now_ns) noexcept;
  // RT-safe. The plant's time starts again at 0 in the next step() (teleassist-hil --loop: a
  // new Plant object moved into the one options.plant points at starts from the measured joints).
  void restart_plant_clock() noexcept { restart_plant_clock_ = true; }

  [[nodiscard]] std::size_t bus_count() const noexcept { return buses_.size(); }
  [[nodiscard]] const std::string& bus_name(std::size_t bus) const { return buses_[bus]->name; }
  // The index of the bus called `name`, or bus_count().
  [[nodiscard]] std::size_t find_bus(std::string_view name) const noexcept;
  [[nodiscard]] drivers::CanPort& port(std::size_t bus) const { return *buses_[bus]->port; }
  [[nodiscard]] HilBusStatus bus_status(std::size_t bus) const noexcept;

  // The simulated nodes, in configuration order (can.jr3[i], can.drives[i]).
  [[nodiscard]] std::size_t jr3_count() const noexcept { return jr3_.size(); }
  [[nodiscard]] std::size_t drive_count() const noexcept { return drives_.size(); }
  [[nodiscard]] SimulatedJr3& jr3(std::size_t i) const { return *jr3_[i].node; }
  [[nodiscard]] SimulatedDrive& drive(std::size_t i) const { return *drives_[i].node; }
  [[nodiscard]] std::size_t jr3_bus(std::size_t i) const { return jr3_[i].bus; }
  [[nodiscard]] std::size_t drive_bus(std::size_t i) const { return drives_[i].bus; }
  [[nodiscard]] ProfileWrench jr3_load(std::size_t i) const { return jr3_[i].load; }
  // The plant's outputs of the last step() (all defaults without a plant).
  [[nodiscard]] const PlantOutputs& plant_outputs() const noexcept { return plant_outputs_; }

  // ---- bus faults (RT-safe; false when the port kind cannot do it) ----
  // Sets the state of the whole bus (mem: VirtualCanBus::set_state, shm: set_bus_state) and
  // announces it with an error frame to every endpoint.
  bool set_bus_state(std::size_t bus, drivers::CanBusState state) noexcept;
  bool inject_error_frame(std::size_t bus, const drivers::CanFrame& frame) noexcept;
  // A frame from no node (noise, a malformed frame): under the bus's bit-time budget.
  drivers::CanIo inject_frame(std::size_t bus, const drivers::CanFrame& frame) noexcept;

  // ---- candump (record_candump) ----
  // Non-RT (another thread than step()). Writes what the recorder of `bus` holds.
  std::size_t flush_candump(std::size_t bus, drivers::CandumpWriter& writer);
  [[nodiscard]] std::uint64_t candump_dropped(std::size_t bus) const noexcept;

  // Non-RT. One line: per bus the frames sent/received since the previous call, per node its
  // state (JR3 mode, drive NMT + CiA 402 state).
  [[nodiscard]] std::string status_line();

 private:
  struct Bus {
    std::string name;
    std::unique_ptr<drivers::CanPort> port;
    std::unique_ptr<drivers::CanNodeRouter<32>> router;
    std::unique_ptr<drivers::CanPort> listener;  // candump endpoint
    std::unique_ptr<drivers::CandumpRecorder> recorder;
    std::uint64_t reported_rx = 0;
    std::uint64_t reported_tx = 0;
  };
  struct Jr3Slot {
    std::unique_ptr<SimulatedJr3> node;
    std::size_t bus = 0;
    bool master = true;
    double tool_mass_kg = 0.0;
    ProfileWrench load;
  };
  struct DriveSlot {
    std::unique_ptr<SimulatedDrive> node;
    std::size_t bus = 0;
    std::size_t device = 0;  // rt_core::kMasterDevice / kSlaveDevice
    std::size_t joint = 0;   // < rt_core::kMaxCycleJoints, else not fed to the plant
  };

  std::vector<std::unique_ptr<Bus>> buses_;
  std::vector<Jr3Slot> jr3_;
  std::vector<DriveSlot> drives_;
  ForceProfile profile_;
  Plant* plant_ = nullptr;
  PlantJointState plant_joints_{};
  PlantOutputs plant_outputs_{};
  std::array<double, 3> gravity_{};
  double phase_rad_ = 0.0;
  std::int64_t start_ns_ = 0;
  std::int64_t plant_start_ns_ = 0;
  bool started_ = false;
  bool restart_plant_clock_ = false;
};

}  // namespace teleassist::hil_mocks
