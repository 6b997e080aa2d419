// The `safety` and `runtime` sections: shipped values, round trip, and every validation error.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "config_test_support.hpp"
#include "teleassist/config/loader.hpp"

namespace teleassist::config {
namespace {

using test::shipped_config;
using ::testing::ElementsAre;

std::vector<std::string> errors_of(const std::string& sections) {
  try {
    (void)load_configuration_from_string("scenario: {name: hard_drive}\n" + sections,
                                         "inline.yaml");
  } catch (const ConfigErrors& e) {
    std::vector<std::string> out;
    for (const auto& error : e.errors()) out.emplace_back(error.what());
    return out;
  }
  return {};
}

TEST(ConfigSafety, ShippedFilesHaveTheDocumentedValues) {
  const Configuration c = load_configuration(shipped_config("hard_drive.yaml"));
  // The defaults except the workspace, which is placed in front of the Panda arms.
  SafetyParameters expected;
  for (WorkspaceParameters* w : {&expected.master_workspace, &expected.slave_workspace}) {
    w->center_m = {0.4, 0.0, 0.5};
    w->half_extent_m = {0.4, 0.5, 0.45};
  }
  // The shipped configurations are HIL benches (shm: buses): they accept the simulator's
  // operator input only (docs/safety.md "Operator input lease").
  expected.console_writer = "teleassist-hil";
  EXPECT_EQ(c.safety, expected);
  EXPECT_EQ(c.runtime, RuntimeParameters{});
  const Configuration s = load_configuration(shipped_config("sliding_object_1dof.yaml"));
  EXPECT_EQ(s.safety.max_velocity_m_per_s, 0.5);
  EXPECT_EQ(s.safety.master_workspace.half_extent_m, (std::array<double, 3>{0.3, 0.01, 0.01}));
  EXPECT_EQ(s.safety.stop_deceleration_m_per_s2, 2.5);
  EXPECT_EQ(s.runtime.priority, 80);
  EXPECT_EQ(s.safety.console_writer, "teleassist-hil");
  EXPECT_EQ(s.safety.operator_input_lease_s, 0.1);
}

TEST(ConfigSafety, NonDefaultValuesRoundTrip) {
  Configuration c = load_configuration_from_string(
      "scenario: {name: hard_drive}\n"
      "safety:\n"
      "  max_human_force_n: 90\n"
      "  workspace:\n"
      "    master: {shape: sphere, center_m: [0.1, -0.2, 0.3], radius_m: 0.25}\n"
      "    slave: {half_extent_m: [0.4, 0.3, 0.2]}\n"
      "  stale_sensor_cycles: 3\n"
      "  stale_drive_cycles: 4\n"
      "  max_consecutive_overruns: 1\n"
      "  require_deadman: false\n"
      "  fault_reset_timeout_s: 2\n"
      "  operator_input_lease_s: 0.25\n"
      "  console_writer: bench-panel.2\n"
      "runtime: {policy: enforce, priority: 99, cpu_affinity: [1, 3], lock_memory: false,\n"
      "          tune_malloc: false, prefault_stack_kib: 0, prefault_heap_mib: 1,\n"
      "          cpu_dma_latency: false}\n",
      "inline.yaml");
  EXPECT_EQ(c.safety.master_workspace.shape, WorkspaceShape::sphere);
  EXPECT_EQ(c.safety.master_workspace.radius_m, 0.25);
  EXPECT_EQ(c.safety.master_workspace.center_m, (std::array<double, 3>{0.1, -0.2, 0.3}));
  EXPECT_EQ(c.safety.slave_workspace.half_extent_m, (std::array<double, 3>{0.4, 0.3, 0.2}));
  EXPECT_FALSE(c.safety.require_deadman);
  EXPECT_EQ(c.safety.operator_input_lease_s, 0.25);
  EXPECT_EQ(c.safety.console_writer, "bench-panel.2");
  EXPECT_EQ(c.runtime.policy, RtPolicy::enforce);
  EXPECT_EQ(c.runtime.cpu_affinity, (std::vector<int>{1, 3}));
  const std::string text = to_yaml(c);
  const Configuration reloaded = load_configuration_from_string(text, "round_trip.yaml");
  EXPECT_EQ(reloaded, c) << text;
  EXPECT_EQ(to_yaml(reloaded), text);
}

TEST(ConfigSafety, LimitsMustBePositive) {
  EXPECT_THAT(errors_of("safety: {max_human_force_n: 0, max_environment_force_n: -1,\n"
                        "         max_velocity_m_per_s: .inf, stop_deceleration_m_per_s2: 0}\n"),
              ElementsAre("inline.yaml:2:29: safety.max_human_force_n: expected a number > 0, "
                          "got 0",
                          "inline.yaml:2:57: safety.max_environment_force_n: expected a number > "
                          "0, got -1",
                          "inline.yaml:3:32: safety.max_velocity_m_per_s: expected a number > 0, "
                          "got .inf",
                          "inline.yaml:3:66: safety.stop_deceleration_m_per_s2: expected a number "
                          "> 0, got 0"));
}

TEST(ConfigSafety, CycleCountsAndTimeout) {
  EXPECT_THAT(
      errors_of("safety: {stale_sensor_cycles: 0, stale_drive_cycles: 1.5,\n"
                "         max_consecutive_overruns: 100001, fault_reset_timeout_s: 0}\n"),
      ElementsAre("inline.yaml:2:31: safety.stale_sensor_cycles: expected an integer in [1, "
                  "100000], got 0",
                  "inline.yaml:2:54: safety.stale_drive_cycles: expected an integer in [1, "
                  "100000], got 1.5",
                  "inline.yaml:3:36: safety.max_consecutive_overruns: expected an integer in [1, "
                  "100000], got 100001",
                  "inline.yaml:3:67: safety.fault_reset_timeout_s: expected a number in (0, 10], "
                  "got 0"));
}

TEST(ConfigSafety, OperatorInputLeaseAndConsoleWriter) {
  EXPECT_THAT(
      errors_of("safety: {operator_input_lease_s: 0.001, console_writer: ''}\n"),
      ElementsAre("inline.yaml:2:34: safety.operator_input_lease_s: expected a number in [0.002, "
                  "10], got 0.001",
                  "inline.yaml:2:57: safety.console_writer: expected the accepted OperatorInput "
                  "writer's identity: 1-64 characters of [A-Za-z0-9._-] (teleassist-console, "
                  "teleassist-hil), got ''"));
  EXPECT_THAT(errors_of("safety: {operator_input_lease_s: 11, console_writer: 'my console'}\n"),
              ElementsAre(::testing::HasSubstr("operator_input_lease_s: expected a number in "
                                               "[0.002, 10], got 11"),
                          ::testing::HasSubstr("console_writer: expected the accepted "
                                               "OperatorInput writer's identity")));
  const Configuration defaults =
      load_configuration_from_string("scenario: {name: hard_drive}\n", "inline.yaml");
  EXPECT_EQ(defaults.safety.console_writer, "teleassist-console");
  EXPECT_EQ(defaults.safety.startup_timeout_s, 30.0);
  EXPECT_THAT(errors_of("safety: {startup_timeout_s: 0.5}\n"),
              ElementsAre(::testing::HasSubstr("safety.startup_timeout_s: expected a number in "
                                               "[1, 3600], got 0.5")));
}

TEST(ConfigSafety, WorkspaceVectorsAndShape) {
  EXPECT_THAT(errors_of("safety:\n"
                        "  workspace:\n"
                        "    master: {center_m: [0, 0], half_extent_m: [0.1, 0, 0.1]}\n"
                        "    slave: {shape: cylinder}\n"),
              ElementsAre("inline.yaml:4:24: safety.workspace.master.center_m: expected a "
                          "sequence of 3 numbers, got a sequence of 2 elements",
                          "inline.yaml:4:53: safety.workspace.master.half_extent_m[1]: expected a "
                          "number > 0, got 0",
                          "inline.yaml:5:20: safety.workspace.slave.shape: expected box or sphere, "
                          "got 'cylinder'"));
}

TEST(ConfigSafety, EachShapeHasItsOwnSizeKey) {
  EXPECT_THAT(errors_of("safety: {workspace: {master: {shape: box, radius_m: 0.2}}}\n"),
              ElementsAre("inline.yaml:2:53: safety.workspace.master.radius_m: expected no "
                          "radius_m for shape box (use half_extent_m), got 0.2"));
  EXPECT_THAT(
      errors_of("safety: {workspace: {slave: {shape: sphere, half_extent_m: [1, 1, 1]}}}\n"),
      ElementsAre("inline.yaml:2:60: safety.workspace.slave.half_extent_m: expected no "
                  "half_extent_m for shape sphere (use radius_m), got a sequence of 3 elements"));
  EXPECT_THAT(errors_of("safety: {workspace: {slave: {shape: sphere, radius_m: 0}}}\n"),
              ElementsAre("inline.yaml:2:55: safety.workspace.slave.radius_m: expected a number "
                          "> 0, got 0"));
}

TEST(ConfigSafety, UnknownKeys) {
  const auto errors = errors_of("safety: {workspace: {both: {}}, max_force_n: 3}\n");
  ASSERT_EQ(errors.size(), 2U);
  EXPECT_THAT(errors[0], ::testing::HasSubstr("safety.workspace.both: expected one of the keys "
                                              "master, slave, got unknown key 'both'"));
  EXPECT_THAT(errors[1], ::testing::HasSubstr("safety.max_force_n: expected one of the keys"));
}

TEST(ConfigRuntime, PriorityPolicyAndPrefaultRanges) {
  EXPECT_THAT(errors_of("runtime: {priority: 0, policy: strict, prefault_stack_kib: -1,\n"
                        "          prefault_heap_mib: 65537, lock_memory: yes}\n"),
              ElementsAre("inline.yaml:2:32: runtime.policy: expected enforce or warn, got "
                          "'strict'",
                          "inline.yaml:2:21: runtime.priority: expected an integer in [1, 99], "
                          "got 0",
                          "inline.yaml:3:50: runtime.lock_memory: expected true or false, got "
                          "'yes'",
                          "inline.yaml:2:60: runtime.prefault_stack_kib: expected an integer in "
                          "[0, 65536], got -1",
                          "inline.yaml:3:30: runtime.prefault_heap_mib: expected an integer in [0, "
                          "65536], got 65537"));
}

TEST(ConfigRuntime, CpuAffinityEntries) {
  EXPECT_THAT(errors_of("runtime: {cpu_affinity: [0, 4096]}\n"),
              ElementsAre("inline.yaml:2:29: runtime.cpu_affinity[1]: expected an integer in [0, "
                          "4095], got 4096"));
  EXPECT_THAT(errors_of("runtime: {cpu_affinity: [2, 1, 2]}\n"),
              ElementsAre("inline.yaml:2:32: runtime.cpu_affinity[2]: expected each CPU at most "
                          "once, got 2 again (also element 0)"));
  EXPECT_THAT(errors_of("runtime: {cpu_affinity: 3}\n"),
              ElementsAre(::testing::HasSubstr("runtime.cpu_affinity: expected a sequence")));
}

TEST(ConfigRuntime, ErrorsNameTheFile) {
  test::TempDir dir;
  const auto file =
      dir.write("bad.yaml", "scenario: {name: hard_drive}\nruntime: {priority: 100}\n");
  const ConfigErrors errors = test::load_errors(file);
  ASSERT_EQ(errors.size(), 1U);
  EXPECT_EQ(std::string(errors.errors()[0].what()),
            file.string() + ":2:21: runtime.priority: expected an integer in [1, 99], got 100");
}

}  // namespace
}  // namespace teleassist::config
