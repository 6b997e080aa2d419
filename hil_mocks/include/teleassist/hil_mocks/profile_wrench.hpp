#pragma once
// The wrench a simulated force sensor is loaded with (sensor frame, moment about the sensor
// origin): shared by the scripted ForceProfile (hil_node_host.hpp) and the Plant (plant.hpp).

#include <array>

namespace teleassist::hil_mocks {

struct ProfileWrench {
  std::array<double, 3> force_n{};
  std::array<double, 3> moment_nm{};
};

}  // namespace teleassist::hil_mocks
