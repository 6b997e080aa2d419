// load_configuration / to_yaml: shipped configs, round trip, every kind of error.
#include "teleassist/config/loader.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "config_test_support.hpp"

namespace teleassist::config {
namespace {

using test::data_file;
using test::load_errors;
using test::shipped_config;
using test::TempDir;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::vector<std::string> messages(const ConfigErrors& errors) {
  std::vector<std::string> out;
  for (const auto& e : errors.errors()) out.emplace_back(e.what());
  return out;
}

// The single error of `file`, checked to name the file.
ConfigError single_error(const std::filesystem::path& file) {
  const ConfigErrors errors = load_errors(file);
  EXPECT_EQ(errors.size(), 1u) << errors.what();
  if (errors.size() == 0) return ConfigError(file.string(), "", "an error");
  EXPECT_EQ(errors.errors()[0].file(), file.string());
  EXPECT_THAT(errors.errors()[0].what(), ::testing::StartsWith(file.string() + ":"));
  return errors.errors()[0];
}

TEST(ConfigLoader, EveryShippedConfigLoads) {
  std::size_t count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(TELEASSIST_CONFIG_DIR)) {
    if (entry.path().extension() != ".yaml") continue;
    ++count;
    SCOPED_TRACE(entry.path().string());
    try {
      (void)load_configuration(entry.path());
    } catch (const ConfigErrors& e) {
      ADD_FAILURE() << e.what();
    }
  }
  EXPECT_GE(count, 2u);
}

TEST(ConfigLoader, HardDriveHasTheSeedValues) {
  const Configuration c = load_configuration(shipped_config("hard_drive.yaml"));
  EXPECT_EQ(c.scenario.name, Scenario::hard_drive);
  EXPECT_EQ(c.scenario.sample_rate_hz, 1000.0);
  EXPECT_EQ(c.recognition.features.signals.size(), 4u);
  EXPECT_EQ(c.recognition.features.subranges, 4);
  EXPECT_EQ(c.recognition.features.alphabet_size(), 256);
  EXPECT_EQ(c.recognition.features.hysteresis.statistic, HysteresisStatistic::variance);
  EXPECT_EQ(c.recognition.features.hysteresis.factor, 1.5);
  EXPECT_EQ(c.recognition.hmm.state_candidates, (std::vector<int>{3, 4, 5, 6}));
  EXPECT_EQ(c.recognition.hmm.validation_fraction, 0.1);
  EXPECT_EQ(c.recognition.classifier.mode, ClassifierMode::pooled);
  EXPECT_EQ(c.agreement.transportation.interactive_force_n, 17.8);
  EXPECT_EQ(c.agreement.transportation.axes, (AxisSelection{false, false, true}));
  EXPECT_EQ(c.agreement.positioning.interactive_force_n, 19.8);
  EXPECT_EQ(c.agreement.carrying.interactive_acceleration_m_per_s2, Eigen::Vector3d(1.2, 1.2, 1.2));
  EXPECT_EQ(c.agreement.carrying.lowpass_hz, 8.0);
  EXPECT_EQ(c.agreement.adaptation_timer_s, 0.1);
  // The file spells out the defaults, plus the (provisional) model file next to it.
  ASSERT_TRUE(c.recognition.classifier.models.has_value());
  EXPECT_TRUE(std::filesystem::exists(*c.recognition.classifier.models));
  EXPECT_EQ(c.recognition.classifier.models->filename(), "hard_drive.yaml");
  RecognitionParameters recognition = c.recognition;
  recognition.classifier.models.reset();
  EXPECT_EQ(recognition, Configuration{}.recognition);
  EXPECT_EQ(c.agreement, Configuration{}.agreement);
}

TEST(ConfigLoader, SlidingObjectIsOneDof) {
  const Configuration c = load_configuration(shipped_config("sliding_object_1dof.yaml"));
  EXPECT_EQ(c.scenario.name, Scenario::sliding_object_1dof);
  EXPECT_EQ(c.recognition.classifier.mode, ClassifierMode::per_assistance);
  EXPECT_EQ(c.agreement.transportation.axes, (AxisSelection{true, false, false}));
  EXPECT_FALSE(c.agreement.enabled);
}

TEST(ConfigLoader, MinimalFileGetsAllDefaults) {
  const Configuration c =
      load_configuration_from_string("scenario: {name: hard_drive}\n", "min.yaml");
  EXPECT_EQ(c, Configuration{});
}

void expect_round_trip(const Configuration& original) {
  TempDir dir;
  const std::string text = to_yaml(original);
  const auto file = dir.write("resolved.yaml", text);
  Configuration reloaded;
  try {
    reloaded = load_configuration(file);
  } catch (const ConfigErrors& e) {
    FAIL() << e.what() << "\n" << text;
  }
  EXPECT_EQ(reloaded, original) << text;
  EXPECT_EQ(to_yaml(reloaded), text);
}

TEST(ConfigLoader, ToYamlRoundTripsShippedConfigs) {
  expect_round_trip(load_configuration(shipped_config("hard_drive.yaml")));
  expect_round_trip(load_configuration(shipped_config("sliding_object_1dof.yaml")));
}

TEST(ConfigLoader, ToYamlRoundTripsNonDefaultValues) {
  Configuration c;
  c.scenario.name = Scenario::sliding_object_1dof;
  c.scenario.sample_rate_hz = 2000.0 / 3.0;  // not exactly representable in decimal
  auto& f = c.recognition.features;
  f.signals = {FeatureSignal::master_velocity_norm, FeatureSignal::human_force_norm};
  f.subranges = 3;
  f.hysteresis.statistic = HysteresisStatistic::stddev;
  f.hysteresis.factor = 0.1;
  f.hysteresis.values = {0.25, 1e-7};
  f.thresholds = {{0.1, 0.30000000000000004}, {1.0, 2.5}};
  c.recognition.kmeans = {7, 0.0};
  c.recognition.adaptation = {false, -0.5, {-1.0, -2.0}, 12, 0.25};
  c.recognition.hmm = {{2, 8}, 3, 1000, 0.0, 0.0, 0.2, 18446744073709551615ull};
  c.recognition.classifier = {ClassifierMode::per_assistance, ScoreMode::raw, false,
                              std::filesystem::path("/models with space/m \"1\".yaml")};
  c.agreement.enabled = false;
  c.agreement.adaptation_timer_s = 0.05;
  c.agreement.transportation = {{true, false, true}, 3.25};
  c.agreement.positioning = {{false, true, false}, 1e3};
  c.agreement.carrying.axes = {true, true, false};
  c.agreement.carrying.interactive_acceleration_m_per_s2 = {0.5, 1.0, 2.0};
  c.agreement.carrying.lowpass_hz = 300.0;
  expect_round_trip(c);
}

TEST(ConfigLoader, ModelsPathIsResolvedAgainstTheConfigDirectory) {
  TempDir dir;
  std::filesystem::create_directories(dir.path() / "sub");
  const auto file = dir.write("sub/setup.yaml",
                              "scenario: {name: hard_drive}\n"
                              "recognition: {classifier: {models: ../models/m.yaml}}\n");
  const Configuration c = load_configuration(file);
  ASSERT_TRUE(c.recognition.classifier.models);
  EXPECT_EQ(*c.recognition.classifier.models, (dir.path() / "models/m.yaml").lexically_normal());
  const auto absolute = dir.write("abs.yaml",
                                  "scenario: {name: hard_drive}\n"
                                  "recognition: {classifier: {models: /opt/m.yaml}}\n");
  EXPECT_EQ(*load_configuration(absolute).recognition.classifier.models, "/opt/m.yaml");
}

// --- every kind of error names the file, the key path and what was expected -----------------

TEST(ConfigLoader, UnknownNestedKey) {
  const auto file = data_file("unknown_key_nested.yaml");
  const ConfigError e = single_error(file);
  EXPECT_EQ(e.key_path(), "recognition.features.subrange");
  EXPECT_EQ(std::string(e.what()),
            file.string() +
                ":5:5: recognition.features.subrange: expected one of the keys signals, "
                "subranges, hysteresis, thresholds, got unknown key 'subrange' (did you mean "
                "'subranges'?)");
}

TEST(ConfigLoader, UnknownTopLevelKey) {
  const auto file = data_file("unknown_key_top.yaml");
  const ConfigError e = single_error(file);
  EXPECT_EQ(std::string(e.what()),
            file.string() +
                ":3:1: agreemnt: expected one of the keys scenario, recognition, agreement, "
                "control, devices, safety, runtime, can, ipc, simulation, got unknown key "
                "'agreemnt' (did you mean "
                "'agreement'?)");
}

TEST(ConfigLoader, WrongType) {
  const auto file = data_file("wrong_type.yaml");
  EXPECT_EQ(std::string(single_error(file).what()),
            file.string() +
                ":3:19: scenario.sample_rate_hz: expected a number in [10, 10000], got 'fast'");
}

TEST(ConfigLoader, OutOfRange) {
  const auto file = data_file("out_of_range.yaml");
  const ConfigError e = single_error(file);
  EXPECT_EQ(std::string(e.what()),
            file.string() +
                ":6:16: recognition.features.subranges: expected an integer in [2, 16], got 40");
  EXPECT_EQ(e.expected(), "an integer in [2, 16]");
  EXPECT_EQ(e.got(), "40");
  ASSERT_TRUE(e.location());
  EXPECT_EQ(*e.location(), (SourceLocation{6, 16}));
}

TEST(ConfigLoader, WrongSequenceLength) {
  const auto file = data_file("wrong_length.yaml");
  EXPECT_EQ(std::string(single_error(file).what()),
            file.string() +
                ":5:40: agreement.carrying.interactive_acceleration_m_per_s2: expected a sequence "
                "of 3 numbers each > 0, got a sequence of 2 elements");
}

TEST(ConfigLoader, NonIncreasingThresholds) {
  const auto file = data_file("non_increasing_thresholds.yaml");
  EXPECT_EQ(std::string(single_error(file).what()),
            file.string() +
                ":9:21: recognition.features.thresholds[2][2]: expected a threshold > 0.3 "
                "(strictly increasing), got 0.15");
}

TEST(ConfigLoader, MissingFile) {
  const auto file = data_file("does_not_exist.yaml");
  const ConfigError e = single_error(file);
  EXPECT_EQ(std::string(e.what()),
            file.string() + ": expected an existing YAML file, got no such file");
}

TEST(ConfigLoader, YamlSyntaxError) {
  const auto file = data_file("syntax_error.yaml");
  const ConfigError e = single_error(file);
  ASSERT_TRUE(e.location());
  EXPECT_GT(e.location()->line, 0);
  EXPECT_THAT(e.what(), HasSubstr("expected valid YAML, got a syntax error"));
}

TEST(ConfigLoader, BadEnum) {
  const auto file = data_file("bad_enum.yaml");
  EXPECT_EQ(std::string(single_error(file).what()),
            file.string() +
                ":6:18: recognition.features.hysteresis.statistic: expected variance or stddev, "
                "got 'varience' (did you mean 'variance'?)");
}

TEST(ConfigLoader, SeveralProblemsAreAllReported) {
  const auto file = data_file("several_problems.yaml");
  const ConfigErrors errors = load_errors(file);
  const std::string f = file.string();
  EXPECT_THAT(
      messages(errors),
      ElementsAre(
          f + ":4:19: scenario.sample_rate_hz: expected a number in [10, 10000], got -1",
          f + ":7:16: recognition.features.subranges: expected an integer in [2, 16], got 40",
          f + ":9:15: recognition.hmm.restarts: expected an integer in [1, 1000], got 'many'",
          f + ":11:11: recognition.classifier.mode: expected pooled or per_assistance, got "
              "'voting'",
          f + ":14:3: agreement.colour: expected one of the keys enabled, adaptation_timer_s, "
              "transportation, positioning, carrying, got unknown key 'colour'"));
  // what() joins them one per line.
  const std::string joined = errors.what();
  EXPECT_EQ(std::count(joined.begin(), joined.end(), '\n'), 4);
}

// --- cross-field checks ----------------------------------------------------------------------

std::vector<std::string> inline_errors(const std::string& text) {
  try {
    (void)load_configuration_from_string(text, "inline.yaml");
  } catch (const ConfigErrors& e) {
    return messages(e);
  }
  return {};
}

TEST(ConfigLoader, ScenarioIsRequired) {
  EXPECT_THAT(inline_errors("recognition: {}\n"),
              ElementsAre("inline.yaml:1:1: scenario: expected a map, got nothing (required key "
                          "is missing)"));
  EXPECT_THAT(inline_errors("scenario: {}\n"),
              ElementsAre("inline.yaml:1:11: scenario.name: expected hard_drive or "
                          "sliding_object_1dof, got nothing (required key is missing)"));
  EXPECT_THAT(
      inline_errors("- a\n"),
      ElementsAre(
          "inline.yaml:1:1: expected a map with the sections scenario, "
          "recognition, agreement, control, devices, safety, runtime, can, ipc, simulation, got a "
          "sequence of 1 element"));
}

TEST(ConfigLoader, PerSignalListsMustMatchTheSignalCount) {
  EXPECT_THAT(
      inline_errors("scenario: {name: hard_drive}\n"
                    "recognition:\n"
                    "  features:\n"
                    "    signals: [human_force_norm, master_velocity_norm]\n"
                    "    subranges: 3\n"
                    "    hysteresis: {values: [0.1, 0.2, 0.3]}\n"
                    "    thresholds: [[1, 2], [1, 2, 3]]\n"
                    "  adaptation: {decay_c_per_signal: [-1]}\n"),
      ElementsAre("inline.yaml:6:26: recognition.features.hysteresis.values: expected a sequence "
                  "of 2 numbers each >= 0, got a sequence of 3 elements",
                  "inline.yaml:7:26: recognition.features.thresholds[1]: expected a sequence of 2 "
                  "numbers each >= 0, got a sequence of 3 elements",
                  "inline.yaml:8:36: recognition.adaptation.decay_c_per_signal: expected a "
                  "sequence of 2 numbers each < 0, got a sequence of 1 element"));
}

TEST(ConfigLoader, SignalsAreFromTheFourNamesAndUnique) {
  EXPECT_THAT(
      inline_errors("scenario: {name: hard_drive}\n"
                    "recognition: {features: {signals: [human_force_norm, human_force_norm]}}\n"),
      ElementsAre("inline.yaml:2:54: recognition.features.signals[1]: expected each signal at "
                  "most once, got 'human_force_norm' again (also element 0)"));
  const auto errors = inline_errors(
      "scenario: {name: hard_drive}\n"
      "recognition: {features: {signals: [gripper_force]}}\n");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_THAT(errors[0], HasSubstr("recognition.features.signals[0]: expected one of "
                                   "human_force_norm, environment_force_norm, "
                                   "master_position_norm or master_velocity_norm, got "
                                   "'gripper_force'"));
}

TEST(ConfigLoader, EmissionFloorMustLeaveRowsStochastic) {
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "recognition: {hmm: {emission_floor: 0.01}}\n"),
              ElementsAre("inline.yaml:2:37: recognition.hmm.emission_floor: expected a number "
                          "in [0, 0.00390625) so that M·floor < 1 (M = 256 symbols), got 0.01"));
  EXPECT_TRUE(inline_errors("scenario: {name: hard_drive}\n"
                            "recognition: {hmm: {emission_floor: 0}}\n")
                  .empty());
}

TEST(ConfigLoader, ValidationFractionZeroNeedsASingleCandidate) {
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "recognition: {hmm: {validation_fraction: 0}}\n"),
              ElementsAre(HasSubstr("recognition.hmm.validation_fraction: expected a number in "
                                    "(0, 1) when more than one state count is a candidate")));
  EXPECT_TRUE(inline_errors("scenario: {name: hard_drive}\n"
                            "recognition: {hmm: {validation_fraction: 0, state_candidates: [4]}}\n")
                  .empty());
}

TEST(ConfigLoader, LowpassMustBeBelowNyquist) {
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive, sample_rate_hz: 100}\n"
                            "agreement: {carrying: {lowpass_hz: 50}}\n"),
              ElementsAre("inline.yaml:2:36: agreement.carrying.lowpass_hz: expected a number in "
                          "(0, 50), got 50"));
}

TEST(ConfigLoader, AgreementThresholdsArePositiveAndAxesValid) {
  EXPECT_THAT(
      inline_errors("scenario: {name: hard_drive}\n"
                    "agreement:\n"
                    "  transportation: {axes: [z, z], interactive_force_n: 0}\n"
                    "  positioning: {axes: [w]}\n"
                    "  carrying: {axes: []}\n"),
      ElementsAre("inline.yaml:3:30: agreement.transportation.axes[1]: expected each axis at most "
                  "once, got 'z' again (also element 0)",
                  "inline.yaml:3:55: agreement.transportation.interactive_force_n: expected a "
                  "number > 0, got 0",
                  "inline.yaml:4:24: agreement.positioning.axes[0]: expected one of x, y or z, got "
                  "'w'",
                  "inline.yaml:5:20: agreement.carrying.axes: expected a sequence of 1 to 3 names "
                  "from x, y or z, got a sequence of 0 elements"));
}

TEST(ConfigLoader, DecayMustBeNegative) {
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "recognition: {adaptation: {decay_c: 0}}\n"),
              ElementsAre("inline.yaml:2:37: recognition.adaptation.decay_c: expected a number < "
                          "0, got 0"));
}

}  // namespace
}  // namespace teleassist::config
