// The simulator's refusal of real CAN interfaces (simulated_bus_guard.hpp).

#include "teleassist/hil_mocks/simulated_bus_guard.hpp"

#include <fmt/format.h>

#include <fstream>
#include <system_error>

#include "teleassist/drivers/can_port_factory.hpp"

namespace teleassist::hil_mocks {

namespace fs = std::filesystem;

namespace {

constexpr int kArphrdCan = 280;  // linux/if_arp.h ARPHRD_CAN

}  // namespace

std::string virtual_can_problem(const std::string& iface, const fs::path& sys_class_net) {
  const fs::path link = sys_class_net / iface;
  std::error_code ec;
  if (!fs::exists(link, ec)) {
    return fmt::format("socketcan:{}: no such network interface ({} missing)", iface,
                       link.string());
  }
  int type = -1;
  std::ifstream(link / "type") >> type;
  if (type != kArphrdCan) {
    return fmt::format("socketcan:{}: not a CAN interface (link type {}, CAN is {})", iface, type,
                       kArphrdCan);
  }
  if (fs::exists(link / "device", ec)) {
    std::string driver = "unknown driver";
    const fs::path driver_link = link / "device" / "driver";
    if (fs::is_symlink(driver_link, ec))
      driver = fs::read_symlink(driver_link, ec).filename().string();
    return fmt::format(
        "socketcan:{}: a real CAN controller ({}), not vcan: teleassist-hil would put simulated "
        "drives and JR3s on a robot's bus; use vcan (docs/hil.md) or, on a bench without a "
        "robot, --allow-real-can",
        iface, driver);
  }
  return {};
}

std::vector<std::string> real_can_buses(const config::Configuration& config,
                                        const fs::path& sys_class_net) {
  std::vector<std::string> problems;
  for (const auto& b : config.can.buses) {
    const auto uri = drivers::parse_can_uri(b.uri, b.name);
    if (uri.scheme != drivers::CanUriScheme::socketcan) continue;
    if (auto problem = virtual_can_problem(std::string(uri.name), sys_class_net);
        !problem.empty()) {
      problems.push_back(fmt::format("can.buses '{}': {}", b.name, problem));
    }
  }
  return problems;
}

}  // namespace teleassist::hil_mocks
