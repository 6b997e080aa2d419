// Model file (DESIGN §9) and symbol sequence files: round trip and every validation error.

#include "teleassist/classifier_service/model_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "teleassist/config/error.hpp"

namespace teleassist::classifier {
namespace {

using ::testing::HasSubstr;

constexpr const char* kValid = R"(# a tiny model file
format: teleassist-models/1
classifiers:
  - assistance: any
    models:
      - task: transportation
        states: 2
        symbols: 3
        initial: [0.5, 0.5]
        transition: [[0.9, 0.1], [0.2, 0.8]]
        emission: [[0.5, 0.25, 0.25], [0.1, 0.1, 0.8]]
        window: {median: 4, stddev: 1}
      - task: carrying
        states: 1
        symbols: 3
        initial: [1]
        transition: [[1]]
        emission: [[0.2, 0.3, 0.5]]
        window: {median: 2, stddev: 0}
)";

// The message of the ConfigErrors thrown when parsing `text`.
std::string error_of(const std::string& text) {
  try {
    parse_model_file(text, "models.yaml");
  } catch (const config::ConfigErrors& e) {
    return e.what();
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

TEST(ModelFile, ReadsAValidFile) {
  const ModelSet set = parse_model_file(kValid, "models.yaml");
  ASSERT_EQ(set.classifiers.size(), 1U);
  EXPECT_FALSE(set.features.has_value());
  EXPECT_FALSE(set.agreement_thresholds.has_value());
  const auto& c = set.classifiers[0];
  EXPECT_EQ(c.assistance, Assistance::any);
  ASSERT_EQ(c.models.size(), 2U);
  EXPECT_EQ(c.models[1].task, Task::carrying);
  EXPECT_DOUBLE_EQ(c.models[0].hmm.transition(1, 0), 0.2);
  EXPECT_DOUBLE_EQ(c.models[0].windows.median, 4.0);
  EXPECT_EQ(set.symbols(), 3);
}

TEST(ModelFile, RoundTripIsExactTo17SignificantDigits) {
  std::mt19937_64 rng(17);
  ModelSet set;
  set.header_comments = {"round-trip test"};
  set.features = FeatureModel{{"human_force_norm", "master_velocity_norm"},
                              4,
                              {{0.1, 1.0 / 3.0, 2.5}, {1e-7, 0.2, 7.0 / 9.0}},
                              {0.015, 1.0 / 7.0}};
  set.agreement_thresholds =
      AgreementThresholdModel{17.8, 19.8, std::array<double, 3>{1.2, 1.3, 1.4}};
  for (const Assistance a : {Assistance::none, Assistance::carrying}) {
    TaskClassifierModel c;
    c.assistance = a;
    for (const Task t : {Task::transportation, Task::positioning, Task::carrying}) {
      c.models.push_back(
          {t, random_hmm(3 + static_cast<int>(t), 16, rng, 1e-9), {40.3, 8.123456789}});
    }
    set.classifiers.push_back(std::move(c));
  }
  const auto dir = std::filesystem::temp_directory_path() / "teleassist_model_file_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "round_trip.yaml";
  write_model_file(set, path);
  const ModelSet back = read_model_file(path);
  EXPECT_FALSE(std::filesystem::exists(dir / "round_trip.yaml.tmp"));
  ASSERT_EQ(back.classifiers.size(), 2U);
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(back.classifiers[c].assistance, set.classifiers[c].assistance);
    for (std::size_t m = 0; m < 3; ++m) {
      const auto& x = set.classifiers[c].models[m];
      const auto& y = back.classifiers[c].models[m];
      EXPECT_EQ(y.task, x.task);
      EXPECT_EQ(y.hmm.initial, x.hmm.initial);  // bit-exact
      EXPECT_EQ(y.hmm.transition, x.hmm.transition);
      EXPECT_EQ(y.hmm.emission, x.hmm.emission);
      EXPECT_EQ(y.windows.median, x.windows.median);
      EXPECT_EQ(y.windows.stddev, x.windows.stddev);
    }
  }
  EXPECT_EQ(back.header_comments, set.header_comments);
  ASSERT_TRUE(back.features.has_value());
  EXPECT_EQ(back.features->signals, set.features->signals);
  EXPECT_EQ(back.features->thresholds, set.features->thresholds);
  EXPECT_EQ(back.features->hysteresis, set.features->hysteresis);
  ASSERT_TRUE(back.agreement_thresholds.has_value());
  EXPECT_EQ(*back.agreement_thresholds->carrying_interactive_acceleration_m_per_s2,
            *set.agreement_thresholds->carrying_interactive_acceleration_m_per_s2);
  EXPECT_EQ(format_model_file(back), format_model_file(set));
  std::filesystem::remove_all(dir);
}

TEST(ModelFile, TrainingSeedsRoundTripAndTellWhatAnEvaluationWouldReuse) {
  const std::string text = replace(kValid, "classifiers:",
                                   "training_seeds:\n  trials: [[10, 19], [1000, 1000]]\n"
                                   "  populations: [7]\nclassifiers:");
  const ModelSet set = parse_model_file(text, "models.yaml");
  ASSERT_TRUE(set.training_seeds.has_value());
  EXPECT_EQ(set.training_seeds->trial_ranges,
            (std::vector<std::array<std::uint64_t, 2>>{{10, 19}, {1000, 1000}}));
  EXPECT_EQ(set.training_seeds->population_seeds, std::vector<std::uint64_t>{7});
  EXPECT_EQ(format_model_file(parse_model_file(format_model_file(set), "again.yaml")),
            format_model_file(set));
  // Disjoint: before, between and after the ranges, and another population.
  EXPECT_EQ(training_seed_overlap(set, 0, 10, std::nullopt), "");
  EXPECT_EQ(training_seed_overlap(set, 20, 980, 8), "");
  EXPECT_EQ(training_seed_overlap(set, 1001, 25, std::nullopt), "");
  // Overlapping at either end of a range, or the training population.
  EXPECT_EQ(training_seed_overlap(set, 5, 6, std::nullopt),
            "trial seeds 5..10 overlap training seeds 10..19");
  EXPECT_EQ(training_seed_overlap(set, 19, 982, std::nullopt),
            "trial seeds 19..1000 overlap training seeds 10..19; trial seeds 19..1000 overlap "
            "training seeds 1000..1000");
  EXPECT_EQ(training_seed_overlap(set, 2000, 3, 7),
            "population seed 7 drew the training operators");
  // A file without training_seeds overlaps nothing (nothing is known).
  EXPECT_EQ(training_seed_overlap(parse_model_file(kValid, "m.yaml"), 10, 5, 7), "");
  EXPECT_EQ(TrainingSeeds::ranges_of({5, 3, 4, 4, 9, 10, 1}),
            (std::vector<std::array<std::uint64_t, 2>>{{1, 1}, {3, 5}, {9, 10}}));
}

TEST(ModelFileErrors, TrainingSeedsNameTheBadRange) {
  const auto with = [](const std::string& block) {
    return error_of(replace(kValid, "classifiers:", block + "classifiers:"));
  };
  EXPECT_THAT(with("training_seeds:\n  trials: [[19, 10]]\n"),
              HasSubstr("training_seeds.trials[0]: expected [first, last] with first <= last"));
  EXPECT_THAT(with("training_seeds:\n  trials: [[1, 2, 3]]\n"),
              HasSubstr("training_seeds.trials[0]: expected a sequence of 2"));
  EXPECT_THAT(with("training_seeds:\n  trials: [[-1, 2]]\n"),
              HasSubstr("training_seeds.trials[0][0]: expected"));
  EXPECT_THAT(with("training_seeds:\n  populations: [x]\n"),
              HasSubstr("training_seeds.populations[0]: expected"));
  EXPECT_THAT(with("training_seeds:\n  seeds: []\n"), HasSubstr("training_seeds.seeds"));
}

TEST(ModelFileErrors, RowNotSummingToOneNamesTheRow) {
  const auto msg =
      error_of(replace(kValid, "[[0.9, 0.1], [0.2, 0.8]]", "[[0.9, 0.1], [0.2, 0.7]]"));
  EXPECT_THAT(msg, HasSubstr("models.yaml:"));
  EXPECT_THAT(msg, HasSubstr("classifiers[0].models[0].transition[1]"));
  EXPECT_THAT(msg, HasSubstr("summing to 1 within 1e-06"));
}

TEST(ModelFileErrors, InitialNotSummingToOne) {
  EXPECT_THAT(error_of(replace(kValid, "initial: [0.5, 0.5]", "initial: [0.5, 0.6]")),
              HasSubstr("classifiers[0].models[0].initial"));
}

TEST(ModelFileErrors, ProbabilityOutsideZeroOne) {
  const auto msg = error_of(replace(kValid, "[[0.5, 0.25, 0.25]", "[[1.5, -0.25, -0.25]"));
  EXPECT_THAT(msg, HasSubstr("classifiers[0].models[0].emission[0][0]"));
  EXPECT_THAT(msg, HasSubstr("[0, 1]"));
}

TEST(ModelFileErrors, WrongDimensions) {
  EXPECT_THAT(error_of(replace(kValid, "initial: [0.5, 0.5]", "initial: [1.0]")),
              HasSubstr("classifiers[0].models[0].initial"));
  EXPECT_THAT(error_of(replace(kValid, "[0.1, 0.1, 0.8]]", "[0.1, 0.9]]")),
              HasSubstr("classifiers[0].models[0].emission[1]"));
  EXPECT_THAT(error_of(replace(kValid, "symbols: 3\n        initial: [1]",
                               "symbols: 4\n        initial: [1]")),
              HasSubstr("classifiers[0].models[1]"));
}

TEST(ModelFileErrors, WindowSizeBelowOne) {
  EXPECT_THAT(error_of(replace(kValid, "{median: 2, stddev: 0}", "{median: 0, stddev: 0}")),
              HasSubstr("classifiers[0].models[1].window.median"));
  EXPECT_THAT(error_of(replace(kValid, "{median: 2, stddev: 0}", "{median: 2, stddev: -1}")),
              HasSubstr("classifiers[0].models[1].window.stddev"));
}

TEST(ModelFileErrors, WindowSizeMustBeFinite) {
  EXPECT_THAT(
      error_of(replace(kValid, "{median: 2, stddev: 0}", "{median: .inf, stddev: 0}")),
      HasSubstr("classifiers[0].models[1].window.median: expected a number in [1, 1000000]"));
  EXPECT_THAT(error_of(replace(kValid, "{median: 2, stddev: 0}", "{median: 2, stddev: 1e9}")),
              HasSubstr("classifiers[0].models[1].window.stddev"));
}

TEST(ModelFileErrors, EveryClassifierUsesTheSameAlphabet) {
  std::string other = std::string(kValid).substr(std::string(kValid).find("  - assistance: any"));
  other = replace(other, "assistance: any", "assistance: none");
  for (int i = 0; i < 2; ++i) {
    other = replace(other, "symbols: 3", "symbols: 2");
  }
  other = replace(other, "[[0.5, 0.25, 0.25], [0.1, 0.1, 0.8]]", "[[0.5, 0.5], [0.2, 0.8]]");
  other = replace(other, "[[0.2, 0.3, 0.5]]", "[[0.5, 0.5]]");
  EXPECT_THAT(error_of(std::string(kValid) + other),
              HasSubstr("classifiers: expected every classifier over the same 3 symbols, got 2 "
                        "symbols in classifiers[1]"));
}

TEST(ModelFileErrors, UnknownTaskDuplicateTaskAndUnknownKey) {
  EXPECT_THAT(error_of(replace(kValid, "task: carrying", "task: juggling")),
              HasSubstr("classifiers[0].models[1].task"));
  EXPECT_THAT(error_of(replace(kValid, "task: carrying", "task: transportation")),
              HasSubstr("no other model"));
  EXPECT_THAT(error_of(replace(kValid, "states: 1", "states: 1\n        colour: red")),
              HasSubstr("unknown key 'colour'"));
}

TEST(ModelFileErrors, FormatAndMissingClassifiers) {
  EXPECT_THAT(error_of(replace(kValid, "teleassist-models/1", "teleassist-models/9")),
              HasSubstr("format"));
  EXPECT_THAT(error_of("format: teleassist-models/1\n"), HasSubstr("classifiers"));
  EXPECT_THAT(error_of("[1, 2"), HasSubstr("models.yaml"));
}

TEST(ModelFileErrors, EveryProblemIsReported) {
  std::string text = replace(kValid, "initial: [0.5, 0.5]", "initial: [0.5, 0.6]");
  text = replace(text, "task: carrying", "task: juggling");
  try {
    parse_model_file(text, "models.yaml");
    FAIL() << "no error";
  } catch (const config::ConfigErrors& e) {
    EXPECT_GE(e.size(), 2U);
  }
}

TEST(ModelFileErrors, FeaturesMustMatchTheAlphabet) {
  const std::string features =
      "features:\n  signals: [human_force_norm]\n  subranges: 4\n  thresholds: [[1, 2, 3]]\n"
      "  hysteresis: [0.1]\nclassifiers:";
  // 1 signal with 4 subranges: M = 4, but the models have 3 symbols.
  EXPECT_THAT(error_of(replace(kValid, "classifiers:", features)), HasSubstr("4 CFN symbols"));
  EXPECT_THAT(
      error_of(replace(kValid, "classifiers:", replace(features, "[[1, 2, 3]]", "[[1, 3, 2]]"))),
      HasSubstr("features.thresholds[0]: expected strictly increasing"));
  EXPECT_THAT(error_of(replace(
                  kValid, "classifiers:", replace(features, "[human_force_norm]", "[grip_force]"))),
              HasSubstr("features.signals[0]"));
}

TEST(ModelFileErrors, FeaturesMustBeFinite) {
  const std::string features =
      "features:\n  signals: [human_force_norm]\n  subranges: 4\n  thresholds: [[1, 2, .inf]]\n"
      "  hysteresis: [.inf]\nclassifiers:";
  const auto msg = error_of(replace(kValid, "classifiers:", features));
  EXPECT_THAT(msg, HasSubstr("features.thresholds[0][2]"));
  EXPECT_THAT(msg, HasSubstr("features.hysteresis[0]"));
}

// AGR §2.5 thresholds: a criterion's section needs its threshold, a finite number > 0 (three for
// carrying); every problem names the file and the key.
TEST(ModelFileErrors, AgreementThresholdsMustBePositiveFiniteNumbers) {
  const auto with = [](const std::string& section) {
    return replace(kValid, "classifiers:\n",
                   "agreement_thresholds:\n" + section + "classifiers:\n");
  };
  EXPECT_EQ(error_of(with("  transportation: {interactive_force_n: 17.8}\n")), "(no error)");
  const struct {
    const char* section;
    const char* expected;
  } cases[] = {
      {"  transportation: {}\n", "agreement_thresholds.transportation.interactive_force_n"},
      {"  positioning: {interactive_force_n: abc}\n",
       "agreement_thresholds.positioning.interactive_force_n: expected a number"},
      {"  positioning: {interactive_force_n: -19.8}\n",
       "agreement_thresholds.positioning.interactive_force_n: expected a number > 0, got -19.8"},
      {"  transportation: {interactive_force_n: 0}\n",
       "agreement_thresholds.transportation.interactive_force_n: expected a number > 0, got 0"},
      {"  transportation: {interactive_force_n: .nan}\n",
       "agreement_thresholds.transportation.interactive_force_n"},
      {"  carrying: {interactive_acceleration_m_per_s2: [1.2, .inf, 1.2]}\n",
       "agreement_thresholds.carrying.interactive_acceleration_m_per_s2[1]"},
      {"  carrying: {interactive_acceleration_m_per_s2: [1.2, 1.2]}\n",
       "agreement_thresholds.carrying.interactive_acceleration_m_per_s2: expected a sequence of 3 "
       "numbers each > 0, got a sequence of 2 elements"},
      {"  carrying: {interactive_force_n: 1.2}\n",
       "agreement_thresholds.carrying.interactive_force_n"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.section);
    const std::string msg = error_of(with(c.section));
    EXPECT_THAT(msg, HasSubstr("models.yaml:"));
    EXPECT_THAT(msg, HasSubstr(c.expected));
  }
}

TEST(ModelFileErrors, DirectoriesAreNotFiles) {
  EXPECT_THROW(read_model_file(std::filesystem::temp_directory_path()), config::ConfigError);
  try {
    read_sequence_file(std::filesystem::temp_directory_path());
    FAIL() << "no error";
  } catch (const config::ConfigErrors& e) {
    EXPECT_THAT(e.what(), HasSubstr("got a directory"));
  }
}

TEST(ModelFileErrors, MissingFile) {
  try {
    read_model_file("/nonexistent/models.yaml");
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/models.yaml"));
  } catch (const config::ConfigErrors& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/models.yaml"));
  }
}

TEST(ModelFileErrors, WriteFailureNamesTheFile) {
  ModelSet set = parse_model_file(kValid, "models.yaml");
  try {
    write_model_file(set, "/nonexistent/dir/models.yaml");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/dir/models.yaml"));
  }
}

TEST(SequenceFile, ParsesLinesCommentsAndBlankLines) {
  const auto s = parse_sequences("# header\n1 2 3\n\n  4\t5 # tail\n6\r\n", "seq.txt");
  ASSERT_EQ(s.size(), 3U);
  EXPECT_EQ(s[0], (SymbolSequence{1, 2, 3}));
  EXPECT_EQ(s[1], (SymbolSequence{4, 5}));
  EXPECT_EQ(s[2], (SymbolSequence{6}));
}

TEST(SequenceFile, BadTokensNameFileLineAndColumn) {
  try {
    parse_sequences("1 2\n3 x4 5\n-1\n", "seq.txt", 0);
    FAIL() << "no error";
  } catch (const config::ConfigErrors& e) {
    ASSERT_EQ(e.size(), 2U);
    EXPECT_THAT(e.what(), HasSubstr("seq.txt:2:3"));
    EXPECT_THAT(e.what(), HasSubstr("'x4'"));
    EXPECT_THAT(e.what(), HasSubstr("seq.txt:3:1"));
  }
}

TEST(SequenceFile, SymbolsMustBeBelowTheAlphabetSize) {
  try {
    parse_sequences("0 1 2 3\n", "seq.txt", 3);
    FAIL() << "no error";
  } catch (const config::ConfigErrors& e) {
    EXPECT_THAT(e.what(), HasSubstr("seq.txt:1:7"));
    EXPECT_THAT(e.what(), HasSubstr("below the alphabet size 3"));
  }
}

TEST(SequenceFile, MissingFile) {
  EXPECT_THROW(read_sequence_file("/nonexistent/seq.txt"), config::ConfigErrors);
}

}  // namespace
}  // namespace teleassist::classifier
