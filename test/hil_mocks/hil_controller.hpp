#pragma once
// The controller's side of the buses for the HIL tests: every configured bus opened with
// open_can_port (mem: or shm:), a Jr3Sensor per JR3, a Cia402Drive per drive and a SyncProducer
// after the drives of each bus, one CanNodeRouter per bus — what teleassist-rt does, without the
// control law. cycle(now) = receive, the test's step, transmit.
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "teleassist/config/loader.hpp"
#include "teleassist/config/parameters.hpp"
#include "teleassist/drivers/can_node.hpp"
#include "teleassist/drivers/can_port_factory.hpp"
#include "teleassist/drivers/cia402_drive.hpp"
#include "teleassist/drivers/jr3_sensor.hpp"

namespace teleassist::test {

// The shipped 1-DOF configuration (2 buses, a drive and a JR3 on each) with its buses renamed
// to `scheme:PREFIX-NAME`, so concurrent tests never share a bus.
inline config::Configuration hil_test_configuration(const std::string& scheme,
                                                    const std::string& prefix) {
  auto c = config::load_configuration(std::string(TELEASSIST_SOURCE_DIR) +
                                      "/config/sliding_object_1dof.yaml");
  for (auto& b : c.can.buses) b.uri = scheme + ":" + prefix + "-" + b.name;
  return c;
}

struct HilController {
  HilController(const config::Configuration& c, drivers::CanClock& clock) {
    for (const auto& b : c.can.buses) {
      auto bus = std::make_unique<Bus>();
      bus->name = b.name;
      bus->port = drivers::open_can_port(b, clock);
      bus->router = std::make_unique<drivers::CanNodeRouter<32>>(*bus->port);
      buses.push_back(std::move(bus));
    }
    for (const auto& j : c.can.jr3) {
      jr3.push_back(std::make_unique<drivers::Jr3Sensor>(j));
      find(j.bus).router->attach(*jr3.back());
    }
    for (const auto& d : c.can.drives) {
      drives.push_back(std::make_unique<drivers::Cia402Drive>(d));
      find(d.bus).router->attach(*drives.back());
    }
    for (auto& b : buses) b->router->attach(b->sync);  // after every drive: RPDOs, then SYNC
  }

  struct Bus {
    std::string name;
    std::unique_ptr<drivers::CanPort> port;
    std::unique_ptr<drivers::CanNodeRouter<32>> router;
    drivers::SyncProducer sync;
  };
  Bus& find(const std::string& name) {
    for (auto& b : buses) {
      if (b->name == name) return *b;
    }
    throw std::invalid_argument("no bus " + name);
  }

  void cycle(std::int64_t now_ns, const std::function<void()>& step = {}) {
    for (auto& b : buses) b->router->receive_all(now_ns);
    if (step) step();
    for (auto& b : buses) b->router->transmit_all(now_ns);
  }

  // Every drive enabled once operational; live drives follow `target(i)`.
  void drive_step(const std::function<double(std::size_t)>& target) {
    for (std::size_t i = 0; i < drives.size(); ++i) {
      auto& d = *drives[i];
      if (d.status().phase == drivers::DrivePhase::operational &&
          d.status().request == drivers::Cia402Request::disable && !d.status().fault) {
        d.command(drivers::Cia402Request::enable);
      }
      if (d.status().live) d.set_target(target(i));
    }
  }

  [[nodiscard]] bool all_running() const {
    for (const auto& j : jr3) {
      if (j->state() != drivers::Jr3SensorState::running || !j->wrench_valid()) return false;
    }
    for (const auto& d : drives) {
      if (!d->status().live) return false;
    }
    return true;
  }

  std::vector<std::unique_ptr<Bus>> buses;
  std::vector<std::unique_ptr<drivers::Jr3Sensor>> jr3;
  std::vector<std::unique_ptr<drivers::Cia402Drive>> drives;
};

}  // namespace teleassist::test
