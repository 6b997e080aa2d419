// teleassist-hil refuses socketcan: interfaces that are not virtual CAN (issue 17 finding 4):
// a fake /sys/class/net with a vcan, a real controller (device + driver link) and a loopback.
#include "teleassist/hil_mocks/simulated_bus_guard.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "teleassist/config/loader.hpp"

namespace teleassist::hil_mocks {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class SimulatedBusGuard : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("teleassist_busguard_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    interface("vcan0", 280);
    interface("can0", 280);
    fs::create_directories(root_ / "devices/pci0000:00/0000:00:14.0");
    fs::create_directories(root_ / "drivers/peak_usb");
    fs::create_directory_symlink(root_ / "devices/pci0000:00/0000:00:14.0",
                                 root_ / "net/can0/device");
    fs::create_directory_symlink(root_ / "drivers/peak_usb",
                                 root_ / "devices/pci0000:00/0000:00:14.0/driver");
    interface("lo", 772);
  }
  void TearDown() override { fs::remove_all(root_); }
  void interface(const std::string& name, int type) {
    fs::create_directories(root_ / "net" / name);
    std::ofstream(root_ / "net" / name / "type") << type << '\n';
  }
  [[nodiscard]] fs::path net() const { return root_ / "net"; }
  fs::path root_;
};

TEST_F(SimulatedBusGuard, AcceptsVcanOnly) {
  EXPECT_EQ(virtual_can_problem("vcan0", net()), "");
  EXPECT_THAT(virtual_can_problem("can0", net()),
              HasSubstr("socketcan:can0: a real CAN controller (peak_usb), not vcan"));
  EXPECT_THAT(virtual_can_problem("can0", net()), HasSubstr("--allow-real-can"));
  EXPECT_THAT(virtual_can_problem("lo", net()),
              HasSubstr("socketcan:lo: not a CAN interface (link type 772, CAN is 280)"));
  EXPECT_THAT(virtual_can_problem("can7", net()), HasSubstr("no such network interface"));
}

TEST_F(SimulatedBusGuard, NamesEveryRealBusOfAConfiguration) {
  auto c = config::load_configuration(std::string(TELEASSIST_SOURCE_DIR) +
                                      "/config/sliding_object_1dof.yaml");
  EXPECT_TRUE(real_can_buses(c, net()).empty());  // shm: buses
  c.can.buses[0].uri = "socketcan:vcan0";
  c.can.buses[1].uri = "socketcan:can0";
  const auto problems = real_can_buses(c, net());
  ASSERT_EQ(problems.size(), 1U);
  EXPECT_THAT(problems[0], HasSubstr("can.buses '" + c.can.buses[1].name + "': socketcan:can0"));
}

}  // namespace
}  // namespace teleassist::hil_mocks
