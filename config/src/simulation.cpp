// Built-in operator profiles of the simulation section (simulation.hpp).
#include "teleassist/config/simulation.hpp"

#include <string>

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

OperatorRanges default_population_ranges() noexcept {
  // Order of kOperatorParameters; each range and its source in docs/simulation.md
  // ("Operator population").
  return {{
      {150.0, 800.0},  // stiffness_n_per_m: relaxed tracking … co-contracted hand
      {30.0, 140.0},   // damping_ns_per_m
      {0.7, 1.4},      // speed_scale
      {0.1, 0.6},      // force_noise_n
      {0.05, 0.12},    // reaction_delay_s: long-latency reflex
      {0.1, 0.8},      // tremor_n
      {8.0, 12.0},     // tremor_hz: physiological tremor band
      {0.2, 1.0},      // drift_n
      {1.0, 4.0},      // drift_time_constant_s
      {10.0, 40.0},    // stiffening_per_m
      {1.5, 3.0},      // max_stiffness_factor
      {0.5, 2.0},      // persistence_time_s
      {2.0, 6.0},      // persistence_ratio
      {0.15, 0.5},     // visual_time_constant_s: visual feedback loop
      {40.0, 80.0},    // max_force_n
      {0.8, 1.2},      // weight_feedforward
      {0.45, 0.99},    // intrinsic_share: the reflex share of the impedance is 1–55 %
  }};
}

namespace {

// splitmix64 (Steele, Lea, Flood 2014): a fresh, well-mixed 64-bit value per call.
std::uint64_t split_mix_next(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

}  // namespace

OperatorProfile draw_operator(const OperatorPopulation& population, std::uint64_t population_seed,
                              std::size_t index) {
  OperatorProfile p;
  p.name = "population-" + std::to_string(index);
  // One stream per operator: the seed and the index mixed, so operator k does not depend on how
  // many operators were drawn before it.
  std::uint64_t state = population_seed;
  state = split_mix_next(state) ^ (0xD1B54A32D192ED03ULL * (static_cast<std::uint64_t>(index) + 1));
  for (std::size_t i = 0; i < kOperatorParameters.size(); ++i) {
    const UniformRange& r = population.ranges[i];
    // 53 random bits → u in [0, 1).
    const double u = static_cast<double>(split_mix_next(state) >> 11U) * 0x1.0p-53;
    p.*kOperatorParameters[i].member = r.min + u * (r.max - r.min);
  }
  return p;
}

}  // namespace teleassist::config
