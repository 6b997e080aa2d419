// Built-in operator profiles of the simulation section (simulation.hpp).
#include "teleassist/config/simulation.hpp"

namespace teleassist::config {

std::vector<OperatorProfile> default_operator_profiles() {
  // nominal: arm impedance of a relaxed tracking task (a few hundred N/m, tens of Ns/m) and a
  // ~80 ms reflex delay. firm: co-contracted arm, quicker and stiffer. gentle: compliant and
  // slow, with a longer (visual) delay and more tremor. Values in docs/hil.md.
  OperatorProfile nominal;
  nominal.name = "nominal";
  OperatorProfile firm = nominal;
  firm.name = "firm";
  firm.stiffness_n_per_m = 500.0;
  firm.damping_ns_per_m = 100.0;
  firm.speed_scale = 1.3;
  firm.force_noise_n = 0.4;
  firm.reaction_delay_s = 0.05;
  firm.tremor_n = 0.4;
  firm.stiffening_per_m = 30.0;
  OperatorProfile gentle = nominal;
  gentle.name = "gentle";
  gentle.stiffness_n_per_m = 180.0;
  gentle.damping_ns_per_m = 60.0;
  gentle.speed_scale = 0.75;
  gentle.force_noise_n = 0.2;
  gentle.reaction_delay_s = 0.1;
  gentle.tremor_n = 0.5;
  gentle.stiffening_per_m = 15.0;
  return {nominal, firm, gentle};
}

}  // namespace teleassist::config
