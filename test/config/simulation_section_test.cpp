// The `simulation` section (DESIGN §8): shipped values, built-in and overridden operator
// profiles, round trip (with and without the section), every validation error naming file, key
// path and expectation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "config_test_support.hpp"
#include "teleassist/config/loader.hpp"

namespace teleassist::config {
namespace {

using test::load_errors;
using test::shipped_config;
using test::TempDir;
using ::testing::HasSubstr;

TEST(ConfigSimulation, ShippedConfigsHaveTheirScenarioAndThreeProfiles) {
  const Configuration hd = load_configuration(shipped_config("hard_drive.yaml"));
  ASSERT_TRUE(hd.simulation.present);
  EXPECT_EQ(hd.simulation.scenario, SimulationScenario::hard_drive);
  EXPECT_EQ(hd.simulation.hard_drive.object_mass_kg, 1.5);
  EXPECT_EQ(hd.simulation.hard_drive.slot.length_m, 0.12);
  EXPECT_EQ(hd.simulation.hard_drive.slot.pull_direction, (std::array<double, 3>{-1, 0, 0}));
  EXPECT_EQ(hd.simulation.hard_drive.pull_out_s, (UniformRange{2.5, 4.0}));
  ASSERT_NE(hd.simulation.selected_profile(), nullptr);
  EXPECT_EQ(hd.simulation.selected_profile()->name, "nominal");
  ASSERT_EQ(hd.simulation.operator_model.profiles.size(), 3U);
  EXPECT_EQ(hd.simulation.operator_model.profiles[1].name, "firm");
  EXPECT_EQ(hd.simulation.operator_model.profiles[1].stiffness_n_per_m, 500.0);
  EXPECT_EQ(hd.simulation.operator_model.profiles[2].name, "gentle");

  const Configuration so = load_configuration(shipped_config("sliding_object_1dof.yaml"));
  ASSERT_TRUE(so.simulation.present);
  EXPECT_EQ(so.simulation.scenario, SimulationScenario::sliding_object_1dof);
  // OIR §3: 3 kg, μs 0.5, μk 0.2, μv 0.
  EXPECT_EQ(so.simulation.sliding_object.object_mass_kg, 3.0);
  EXPECT_EQ(so.simulation.sliding_object.friction.static_coefficient, 0.5);
  EXPECT_EQ(so.simulation.sliding_object.friction.kinetic_coefficient, 0.2);
  EXPECT_EQ(so.simulation.sliding_object.friction.viscous_ns_per_m, 0.0);
  EXPECT_EQ(so.simulation.operator_model.profiles.size(), 3U);
  EXPECT_EQ(so.simulation.selected_profile()->stiffness_n_per_m, 150.0);
}

TEST(ConfigSimulation, AbsentSectionIsNotPresentAndRoundTrips) {
  TempDir dir;
  const auto file = dir.write("none.yaml", "scenario: {name: sliding_object_1dof}\n");
  const Configuration c = load_configuration(file);
  EXPECT_FALSE(c.simulation.present);
  EXPECT_EQ(c.simulation, SimulationParameters{});
  EXPECT_EQ(load_configuration_from_string(to_yaml(c), dir.path() / "again.yaml"), c);
}

TEST(ConfigSimulation, ProfilesStartFromTheBuiltInsAndOverride) {
  TempDir dir;
  const auto file = dir.write("p.yaml",
                              "scenario: {name: hard_drive}\n"
                              "simulation:\n"
                              "  scenario: hard_drive\n"
                              "  operator:\n"
                              "    profile: tired\n"
                              "    profiles:\n"
                              "      firm: {reaction_delay_s: 0.2}\n"
                              "      tired: {speed_scale: 0.5, max_force_n: 30}\n");
  const Configuration c = load_configuration(file);
  const auto& profiles = c.simulation.operator_model.profiles;
  ASSERT_EQ(profiles.size(), 4U);
  EXPECT_EQ(profiles[1].name, "firm");
  EXPECT_EQ(profiles[1].reaction_delay_s, 0.2);
  EXPECT_EQ(profiles[1].stiffness_n_per_m, 500.0);  // built-in firm, not overridden
  EXPECT_EQ(profiles[3].name, "tired");
  EXPECT_EQ(profiles[3].speed_scale, 0.5);
  EXPECT_EQ(profiles[3].stiffness_n_per_m, 300.0);  // from nominal
  EXPECT_EQ(c.simulation.selected_profile()->name, "tired");
  EXPECT_EQ(load_configuration_from_string(to_yaml(c), dir.path() / "again.yaml"), c);
}

TEST(ConfigSimulation, ShippedFilesRoundTrip) {
  for (const char* name : {"hard_drive.yaml", "sliding_object_1dof.yaml"}) {
    SCOPED_TRACE(name);
    const Configuration c = load_configuration(shipped_config(name));
    EXPECT_EQ(load_configuration_from_string(to_yaml(c), shipped_config(name)), c);
  }
}

TEST(ConfigSimulation, PopulationRangesDefaultOverrideAndRoundTrip) {
  TempDir dir;
  const auto file = dir.write("pop.yaml",
                              "scenario: {name: hard_drive}\n"
                              "simulation:\n"
                              "  scenario: hard_drive\n"
                              "  operator:\n"
                              "    population:\n"
                              "      stiffness_n_per_m: [200, 400]\n"
                              "      reaction_delay_s: [0.1, 0.1]\n");
  const Configuration c = load_configuration(file);
  const auto& ranges = c.simulation.operator_model.population.ranges;
  EXPECT_EQ(ranges[0], (UniformRange{200.0, 400.0}));    // stiffness_n_per_m
  EXPECT_EQ(ranges[4], (UniformRange{0.1, 0.1}));        // reaction_delay_s
  EXPECT_EQ(ranges[1], default_population_ranges()[1]);  // not listed: the built-in range
  EXPECT_EQ(load_configuration_from_string(to_yaml(c), dir.path() / "again.yaml"), c);
}

TEST(ConfigSimulation, BuiltInPopulationRangesLieInsideEveryParametersRange) {
  const OperatorRanges ranges = default_population_ranges();
  for (std::size_t i = 0; i < kOperatorParameters.size(); ++i) {
    SCOPED_TRACE(kOperatorParameters[i].key);
    EXPECT_TRUE(kOperatorParameters[i].range.contains(ranges[i].min));
    EXPECT_TRUE(kOperatorParameters[i].range.contains(ranges[i].max));
    EXPECT_LT(ranges[i].min, ranges[i].max);
  }
}

TEST(ConfigSimulation, DrawnOperatorsAreDeterministicPerSeedAndIndexAndInsideTheRanges) {
  const OperatorPopulation population;
  const OperatorProfile a = draw_operator(population, 7, 3);
  EXPECT_EQ(a.name, "population-3");
  EXPECT_EQ(draw_operator(population, 7, 3), a);
  EXPECT_NE(draw_operator(population, 7, 4).stiffness_n_per_m, a.stiffness_n_per_m);
  EXPECT_NE(draw_operator(population, 8, 3).stiffness_n_per_m, a.stiffness_n_per_m);
  // Spread: 200 operators cover the lower and the upper fifth of every range.
  for (std::size_t i = 0; i < kOperatorParameters.size(); ++i) {
    SCOPED_TRACE(kOperatorParameters[i].key);
    const UniformRange& r = population.ranges[i];
    bool low = false;
    bool high = false;
    for (std::size_t k = 0; k < 200; ++k) {
      const double v = draw_operator(population, 11, k).*kOperatorParameters[i].member;
      ASSERT_GE(v, r.min);
      ASSERT_LE(v, r.max);
      low = low || v < r.min + 0.2 * (r.max - r.min);
      high = high || v > r.max - 0.2 * (r.max - r.min);
    }
    EXPECT_TRUE(low);
    EXPECT_TRUE(high);
  }
}

struct BadSimulation {
  const char* yaml;      // the simulation section's body (after "scenario: hard_drive")
  const char* expected;  // "<key path>: expected ..." part of the message
};

class ConfigSimulationErrors : public ::testing::TestWithParam<BadSimulation> {};

TEST_P(ConfigSimulationErrors, NameTheFileKeyAndExpectation) {
  TempDir dir;
  const auto file =
      dir.write("bad.yaml",
                std::string("scenario: {name: hard_drive}\nsimulation:\n  scenario: hard_drive\n") +
                    GetParam().yaml);
  const ConfigErrors errors = load_errors(file);
  ASSERT_EQ(errors.size(), 1U) << errors.what();
  const std::string message = errors.errors()[0].what();
  EXPECT_THAT(message, ::testing::StartsWith(file.string() + ":"));
  EXPECT_THAT(message, HasSubstr(GetParam().expected));
}

// Every profile key with its range.
#define TA_PROFILE(key, value, range)                                                              \
  BadSimulation {                                                                                  \
    "  operator: {profiles: {nominal: {" key ": " value "}}}\n",                                   \
        "simulation.operator.profiles.nominal." key ": expected a number in " range ", got " value \
  }

INSTANTIATE_TEST_SUITE_P(Profiles, ConfigSimulationErrors,
                         ::testing::Values(TA_PROFILE("stiffness_n_per_m", "0", "(0, 5000]"),
                                           TA_PROFILE("damping_ns_per_m", "501", "[0, 500]"),
                                           TA_PROFILE("speed_scale", "0.1", "[0.2, 5]"),
                                           TA_PROFILE("force_noise_n", "-1", "[0, 20]"),
                                           TA_PROFILE("reaction_delay_s", "0.6", "[0, 0.5]"),
                                           TA_PROFILE("tremor_n", "21", "[0, 20]"),
                                           TA_PROFILE("tremor_hz", "0.5", "[1, 30]"),
                                           TA_PROFILE("drift_n", "-0.1", "[0, 20]"),
                                           TA_PROFILE("drift_time_constant_s", "0", "(0, 100]"),
                                           TA_PROFILE("stiffening_per_m", "1001", "[0, 1000]"),
                                           TA_PROFILE("max_stiffness_factor", "0.5", "[1, 20]"),
                                           TA_PROFILE("persistence_time_s", "101", "[0, 100]"),
                                           TA_PROFILE("visual_time_constant_s", "0", "(0, 10]"),
                                           TA_PROFILE("max_force_n", "301", "(0, 300]"),
                                           TA_PROFILE("weight_feedforward", "3", "[0, 2]")));
#undef TA_PROFILE

INSTANTIATE_TEST_SUITE_P(
    Population, ConfigSimulationErrors,
    ::testing::Values(
        BadSimulation{"  operator: {population: {stiffness_n_per_m: [0, 800]}}\n",
                      "simulation.operator.population.stiffness_n_per_m[0]: expected a number "
                      "in (0, 5000], got 0"},
        BadSimulation{"  operator: {population: {reaction_delay_s: [0.05, 0.6]}}\n",
                      "simulation.operator.population.reaction_delay_s[1]: expected a number in "
                      "[0, 0.5], got 0.6"},
        BadSimulation{"  operator: {population: {damping_ns_per_m: [100, 50]}}\n",
                      "simulation.operator.population.damping_ns_per_m: expected [min, max] with "
                      "min <= max, got [100, 50]"},
        BadSimulation{"  operator: {population: {tremor_hz: 10}}\n",
                      "simulation.operator.population.tremor_hz: expected a sequence"},
        BadSimulation{"  operator: {population: {stiffness: [1, 2]}}\n",
                      "simulation.operator.population.stiffness: expected one of the keys"}));

INSTANTIATE_TEST_SUITE_P(
    Every, ConfigSimulationErrors,
    ::testing::Values(
        BadSimulation{"  operator: {profile: sleepy}\n",
                      "simulation.operator.profile: expected one of the profiles (nominal, "
                      "firm, gentle), got \"sleepy\""},
        BadSimulation{"  operator: {profiles: {nominal: {stiffness: 1}}}\n",
                      "simulation.operator.profiles.nominal.stiffness: expected one of the keys"},
        BadSimulation{"  start_delay_s: 61\n",
                      "simulation.start_delay_s: expected a number in [0, 60], got 61"},
        BadSimulation{"  end_rest_s: -1\n",
                      "simulation.end_rest_s: expected a number in [0, 60], got -1"},
        BadSimulation{"  hard_drive: {object_mass_kg: 11}\n",
                      "simulation.hard_drive.object_mass_kg: expected a number in [0, 10], got 11"},
        BadSimulation{"  hard_drive: {lift_height_m: 0.4}\n",
                      "simulation.hard_drive.lift_height_m: expected a number in [0, 0.3]"},
        BadSimulation{"  hard_drive: {grasp_tolerance_m: 0}\n",
                      "simulation.hard_drive.grasp_tolerance_m: expected a number in (0, 0.1]"},
        BadSimulation{"  hard_drive: {settle_s: 11}\n",
                      "simulation.hard_drive.settle_s: expected a number in [0, 10]"},
        BadSimulation{"  hard_drive: {slot: {pull_direction: [0, 0, 1]}}\n",
                      "simulation.hard_drive.slot.pull_direction: expected a horizontal "
                      "direction (non-zero x or y), got [0, 0, 1]"},
        BadSimulation{"  hard_drive: {slot: {pull_direction: [1, 0]}}\n",
                      "simulation.hard_drive.slot.pull_direction: expected a sequence of 3"},
        BadSimulation{"  hard_drive: {slot: {inserted_offset_m: [0, 2, 0]}}\n",
                      "simulation.hard_drive.slot.inserted_offset_m[1]: expected a number in "
                      "[-1, 1], got 2"},
        BadSimulation{"  hard_drive: {slot: {length_m: 0}}\n",
                      "simulation.hard_drive.slot.length_m: expected a number in (0, 0.5]"},
        BadSimulation{"  hard_drive: {slot: {clearance_m: 0.02}}\n",
                      "simulation.hard_drive.slot.clearance_m: expected a number in [0, 0.01]"},
        BadSimulation{"  hard_drive: {slot: {clearance_m: 0.008, entry_tolerance_m: 0.005}}\n",
                      "simulation.hard_drive.slot.entry_tolerance_m: expected >= clearance_m "
                      "(0.008), got 0.005"},
        BadSimulation{"  hard_drive: {slot: {entry_tolerance_m: 0.06}}\n",
                      "simulation.hard_drive.slot.entry_tolerance_m: expected a number in [0, "
                      "0.05]"},
        BadSimulation{"  hard_drive: {slot: {face_half_extent_m: 0.004}}\n",
                      "simulation.hard_drive.slot.face_half_extent_m: expected > "
                      "entry_tolerance_m (0.005), got 0.004"},
        BadSimulation{"  hard_drive: {slot: {wall_stiffness_n_per_m: 0}}\n",
                      "simulation.hard_drive.slot.wall_stiffness_n_per_m: expected a number in "
                      "(0, 1000000]"},
        BadSimulation{"  hard_drive: {slot: {wall_damping_ns_per_m: -1}}\n",
                      "simulation.hard_drive.slot.wall_damping_ns_per_m: expected a number in "
                      "[0, 10000]"},
        BadSimulation{"  hard_drive: {slot: {connector_length_m: 0.12}}\n",
                      "simulation.hard_drive.slot.connector_length_m: expected < length_m "
                      "(0.12), got 0.12"},
        BadSimulation{"  hard_drive: {slot: {connector_friction_factor: 0.5}}\n",
                      "simulation.hard_drive.slot.connector_friction_factor: expected a number "
                      "in [1, 20]"},
        BadSimulation{"  hard_drive: {slot: {friction: {static_coefficient: 6}}}\n",
                      "simulation.hard_drive.slot.friction.static_coefficient: expected a number "
                      "in [0, 5], got 6"},
        BadSimulation{"  hard_drive: {slot: {friction: {static_coefficient: 0.1, "
                      "kinetic_coefficient: 0.2}}}\n",
                      "simulation.hard_drive.slot.friction.kinetic_coefficient: expected <= "
                      "static_coefficient (0.1), got 0.2"},
        BadSimulation{"  hard_drive: {slot: {friction: {viscous_ns_per_m: 1001}}}\n",
                      "simulation.hard_drive.slot.friction.viscous_ns_per_m: expected a number "
                      "in [0, 1000]"},
        BadSimulation{"  hard_drive: {slot: {friction: {stick_stiffness_n_per_m: 0}}}\n",
                      "simulation.hard_drive.slot.friction.stick_stiffness_n_per_m: expected a "
                      "number in (0, 1000000]"},
        BadSimulation{"  hard_drive: {slot: {friction: {stick_damping_ns_per_m: -1}}}\n",
                      "simulation.hard_drive.slot.friction.stick_damping_ns_per_m: expected a "
                      "number in [0, 100000]"},
        BadSimulation{"  hard_drive: {slot: {friction: {stick_velocity_m_per_s: 0}}}\n",
                      "simulation.hard_drive.slot.friction.stick_velocity_m_per_s: expected a "
                      "number in (0, 1]"},
        BadSimulation{"  hard_drive: {exchange: {offset_m: [0, 0, -1.5]}}\n",
                      "simulation.hard_drive.exchange.offset_m[2]: expected a number in [-1, 1]"},
        BadSimulation{"  hard_drive: {exchange: {half_extent_m: [0.1, 0]}}\n",
                      "simulation.hard_drive.exchange.half_extent_m[1]: expected a number in "
                      "(0, 1]"},
        BadSimulation{"  hard_drive: {exchange: {grasp_height_m: 0.3}}\n",
                      "simulation.hard_drive.exchange.grasp_height_m: expected a number in [0, "
                      "0.2]"},
        BadSimulation{"  hard_drive: {exchange: {stiffness_n_per_m: 0}}\n",
                      "simulation.hard_drive.exchange.stiffness_n_per_m: expected a number in "
                      "(0, 1000000]"},
        BadSimulation{"  hard_drive: {exchange: {damping_ns_per_m: 20000}}\n",
                      "simulation.hard_drive.exchange.damping_ns_per_m: expected a number in "
                      "[0, 10000]"},
        BadSimulation{"  hard_drive: {timing: {pull_out_s: [4, 3]}}\n",
                      "simulation.hard_drive.timing.pull_out_s: expected [min, max] with min <= "
                      "max, got [4, 3]"},
        BadSimulation{"  hard_drive: {timing: {carry_s: [0, 3]}}\n",
                      "simulation.hard_drive.timing.carry_s[0]: expected a number in (0, 60]"},
        BadSimulation{"  hard_drive: {timing: {swap_s: [1]}}\n",
                      "simulation.hard_drive.timing.swap_s: expected a sequence of 2"},
        BadSimulation{"  hard_drive: {timing: {insert_s: [1, 61]}}\n",
                      "simulation.hard_drive.timing.insert_s[1]: expected a number in (0, 60]"},
        BadSimulation{"  hard_drive: {timing: {align_s: [3, 2]}}\n",
                      "simulation.hard_drive.timing.align_s: expected [min, max]"},
        BadSimulation{"  hard_drive: {timing: {release_s: [-1, 2]}}\n",
                      "simulation.hard_drive.timing.release_s[0]: expected a number in (0, 60]"},
        BadSimulation{"  sliding_object_1dof: {object_mass_kg: 0}\n",
                      "simulation.sliding_object_1dof.object_mass_kg: expected a number in (0, "
                      "50]"},
        BadSimulation{"  sliding_object_1dof: {phases: 0}\n",
                      "simulation.sliding_object_1dof.phases: expected an integer in [1, 1000], "
                      "got 0"},
        BadSimulation{"  sliding_object_1dof: {transportation_distance_m: [0.3, 0.2]}\n",
                      "simulation.sliding_object_1dof.transportation_distance_m: expected [min, "
                      "max] with min <= max"},
        BadSimulation{"  sliding_object_1dof: {positioning_distance_m: [0, 0.01]}\n",
                      "simulation.sliding_object_1dof.positioning_distance_m[0]: expected a "
                      "number in (0, 1]"},
        BadSimulation{"  sliding_object_1dof: {transportation_s: [0, 1]}\n",
                      "simulation.sliding_object_1dof.transportation_s[0]: expected a number in "
                      "(0, 60]"},
        BadSimulation{"  sliding_object_1dof: {positioning_s: [2, 1]}\n",
                      "simulation.sliding_object_1dof.positioning_s: expected [min, max]"},
        BadSimulation{"  sliding_object_1dof: {travel_limit_m: 2}\n",
                      "simulation.sliding_object_1dof.travel_limit_m: expected a number in (0, "
                      "1]"},
        BadSimulation{"  sliding_object_1dof: {settle_s: -1}\n",
                      "simulation.sliding_object_1dof.settle_s: expected a number in [0, 10]"},
        BadSimulation{"  sliding_object_1dof: {friction: {kinetic_coefficient: 0.6}}\n",
                      "simulation.sliding_object_1dof.friction.kinetic_coefficient: expected <= "
                      "static_coefficient (0.5), got 0.6"},
        BadSimulation{"  enabled: maybe\n", "simulation.enabled: expected true or false"},
        BadSimulation{"  hard_drive: {slot: {width_m: 1}}\n",
                      "simulation.hard_drive.slot.width_m: expected one of the keys"}));

TEST(ConfigSimulation, ScenarioMustMatchAndIsRequired) {
  TempDir dir;
  {
    const auto file = dir.write("mismatch.yaml",
                                "scenario: {name: hard_drive}\n"
                                "simulation: {scenario: sliding_object_1dof}\n");
    const ConfigErrors errors = load_errors(file);
    ASSERT_EQ(errors.size(), 1U) << errors.what();
    EXPECT_THAT(std::string(errors.errors()[0].what()),
                HasSubstr("simulation.scenario: expected the scenario of scenario.name "
                          "(hard_drive), got sliding_object_1dof"));
  }
  {
    const auto file =
        dir.write("missing.yaml", "scenario: {name: hard_drive}\nsimulation: {start_delay_s: 1}\n");
    const ConfigErrors errors = load_errors(file);
    ASSERT_EQ(errors.size(), 1U) << errors.what();
    const std::string message = errors.errors()[0].what();
    EXPECT_THAT(message, ::testing::StartsWith(file.string() + ":"));
    EXPECT_THAT(message, HasSubstr("simulation.scenario: expected"));
    EXPECT_THAT(message, HasSubstr("required"));
  }
  {
    const auto file =
        dir.write("unknown.yaml", "scenario: {name: hard_drive}\nsimulation: {scenario: rack}\n");
    const ConfigErrors errors = load_errors(file);
    ASSERT_EQ(errors.size(), 1U) << errors.what();
    EXPECT_THAT(std::string(errors.errors()[0].what()),
                HasSubstr("simulation.scenario: expected hard_drive or sliding_object_1dof, got "
                          "'rack'"));
  }
}

}  // namespace
}  // namespace teleassist::config
