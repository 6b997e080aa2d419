// The lock-step runner (hil_mocks/lockstep.hpp, docs/simulation.md): rt_core::Controller +
// HilNodeHost (+ the scenario Plant) over per-trial mem: buses with a ManualCanClock and an
// in-process ClassifierService. Start-up within a bounded number of ticks, labels from the
// shipped provisional models accepted and the event-to-label histogram filled, no telemetry
// record lost, bit-exact determinism per seed (and different seeds differ), forced assistance
// constant while grasped, correction off → corrected = raw, the RT part of a tick
// allocation-free, run_trials' files readable, and bad options named.
#include "teleassist/hil_mocks/lockstep.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <string>

#include "alloc_counter.hpp"
#include "teleassist/classifier_service/classifier_service.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/ipc/recording.hpp"
#include "teleassist/rt_core/controller.hpp"

namespace teleassist::hil_mocks {
namespace {

namespace fs = std::filesystem;
using config::AssistanceLaw;
using config::ForcedAssistance;
using ::testing::HasSubstr;

config::Configuration shipped(const std::string& name) {
  return config::load_configuration(std::string(TELEASSIST_SOURCE_DIR) + "/config/" + name);
}

const classifier::ModelSet& sliding_models() {
  static const classifier::ModelSet models = classifier::read_model_file(
      std::string(TELEASSIST_SOURCE_DIR) + "/config/models/sliding_object_1dof.yaml");
  return models;
}

const classifier::ModelSet& hard_drive_models() {
  static const classifier::ModelSet models = classifier::read_model_file(
      std::string(TELEASSIST_SOURCE_DIR) + "/config/models/hard_drive.yaml");
  return models;
}

LockstepOptions sliding_options(std::uint64_t seed, double max_s) {
  LockstepOptions o;
  o.seed = seed;
  o.models = &sliding_models();
  o.max_duration_s = max_s;
  return o;
}

TEST(LockstepTrial, DrivesEnableAndTheCycleStartsWithinAFewHundredTicks) {
  for (const char* file : {"sliding_object_1dof.yaml", "hard_drive.yaml"}) {
    SCOPED_TRACE(file);
    LockstepOptions o;
    o.max_duration_s = 2.0;
    LockstepTrial trial(shipped(file), o);
    EXPECT_TRUE(trial.has_plant());
    int ticks = 0;
    while (!trial.controller().started() && ticks < 1000) {
      ASSERT_TRUE(trial.tick());
      ++ticks;
    }
    EXPECT_TRUE(trial.controller().started()) << "not started after " << ticks << " ticks";
    EXPECT_EQ(trial.controller().drives_enabled(),
              static_cast<int>(trial.controller().drive_count()));
    // Every bus of the trial is an in-process mem: bus of its own.
    for (const auto& b : trial.configuration().can.buses)
      EXPECT_THAT(b.uri, HasSubstr("mem:lockstep-"));
    const TrialResult r = trial.take_result();
    // The tick that started the cycle already ran it (and recorded its first row).
    EXPECT_EQ(r.counters.start_up_ticks, static_cast<std::uint64_t>(ticks - 1));
    EXPECT_EQ(r.rows.size(), 1U);
    EXPECT_EQ(r.counters.safe_stops, 0U);
  }
}

// The 1-DOF scenario end to end: the plant's operator moves the object, the classifier's
// thresholds (published at start) activate the extraction, every event gets a label that the
// LabelGate accepts, and the recording has one row per cycle with the ground truth.
TEST(LockstepTrial, SlidingObjectTrialLabelsEveryEventAndLosesNoRecord) {
  LockstepTrial trial(shipped("sliding_object_1dof.yaml"), sliding_options(7, 120.0));
  ASSERT_TRUE(trial.has_classifier());
  while (trial.tick()) {
  }
  const auto& histogram = trial.controller().event_to_label();
  const std::uint64_t latencies = histogram.count.load();
  const std::uint64_t max_latency = histogram.max_ns.load();
  const TrialResult r = trial.take_result();
  const TrialCounters& k = r.counters;
  EXPECT_TRUE(r.finished);
  EXPECT_EQ(k.safe_stops, 0U) << "first cause " << k.first_cause;
  EXPECT_EQ(k.telemetry_dropped, 0U);
  EXPECT_EQ(k.events_dropped, 0U);
  EXPECT_EQ(k.samples_dropped, 0U);
  EXPECT_GE(k.threshold_updates, 1U);  // the initial thresholds
  EXPECT_GT(k.events, 50U);
  // per_assistance: every event has a classifier (none and static friction are both modelled).
  EXPECT_EQ(k.labels_produced + k.events_unclassified, k.events);
  EXPECT_GT(k.labels_accepted, 0U);
  EXPECT_EQ(k.labels_rejected, 0U);
  EXPECT_GT(latencies, 0U);            // event_to_label filled
  EXPECT_LE(max_latency, 2'000'000U);  // one tick (+ the label's own event time)
  EXPECT_EQ(r.rows.size(), k.cycles_run);
  EXPECT_EQ(r.rows.size() + k.start_up_ticks, k.ticks);
  std::size_t fresh = 0;
  std::size_t with_truth = 0;
  for (std::size_t i = 1; i < r.rows.size(); ++i) {
    EXPECT_EQ(r.rows[i].cycle, r.rows[i - 1].cycle + 1);  // no record lost
    fresh += r.rows[i].label_status == ipc::RecordedLabelStatus::fresh ? 1U : 0U;
    with_truth += r.rows[i].ground_truth != ipc::kNoLabel ? 1U : 0U;
  }
  EXPECT_GT(fresh, r.rows.size() / 2);
  EXPECT_GT(with_truth, r.rows.size() / 2);
}

// THMS §IV-B2, AGR §2.4: the last ranking stays in force until the next symbol. A label is valid
// while the classifier lives (it republishes the ranking against the signal samples), not for a
// fixed time after the last symbol: a quiet phase longer than ipc.labels.timeout_s keeps its label.
TEST(LockstepTrial, AQuietPhaseKeepsItsLabelWhileTheClassifierLives) {
  const config::Configuration config = shipped("sliding_object_1dof.yaml");
  LockstepTrial trial(config, sliding_options(7, 120.0));
  while (trial.tick()) {
  }
  const TrialResult r = trial.take_result();
  std::size_t first_fresh = r.rows.size();
  for (std::size_t i = 0; i < r.rows.size() && first_fresh == r.rows.size(); ++i) {
    if (r.rows[i].label_status == ipc::RecordedLabelStatus::fresh) first_fresh = i;
  }
  ASSERT_LT(first_fresh, r.rows.size());
  double longest_quiet_s = 0.0;
  double last_symbol_s = r.rows[first_fresh].time_s;
  std::size_t without_label = 0;
  for (std::size_t i = first_fresh; i < r.rows.size(); ++i) {
    if (r.rows[i].symbol_count > 0) last_symbol_s = r.rows[i].time_s;
    longest_quiet_s = std::max(longest_quiet_s, r.rows[i].time_s - last_symbol_s);
    without_label += r.rows[i].label_status != ipc::RecordedLabelStatus::fresh ? 1U : 0U;
  }
  // The trial has a phase without symbols longer than the label timeout (else this proves nothing).
  EXPECT_GT(longest_quiet_s, 2.0 * config.ipc.labels.timeout_s);
  EXPECT_EQ(without_label, 0U) << "of " << r.rows.size() - first_fresh << " cycles after the first "
                               << "label; longest quiet phase " << longest_quiet_s << " s";
}

TEST(LockstepTrial, SameSeedSameRowsDifferentSeedDifferentRows) {
  const auto c = shipped("sliding_object_1dof.yaml");
  const TrialResult a = run_lockstep_trial(c, sliding_options(11, 6.0));
  const TrialResult b = run_lockstep_trial(c, sliding_options(11, 6.0));
  const TrialResult other = run_lockstep_trial(c, sliding_options(12, 6.0));
  ASSERT_GT(a.rows.size(), 4000U);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    ASSERT_TRUE(a.rows[i] == b.rows[i]) << "row " << i << " differs";
  }
  EXPECT_EQ(a.counters.labels_accepted, b.counters.labels_accepted);
  EXPECT_FALSE(a.rows == other.rows);
}

// --assistance positioning on the 1-DOF scenario: static friction compensation (the law
// task_assistance maps positioning to) on every settled row while the object is held, whatever
// the classifier says (it keeps classifying: fresh labels are recorded); `none` never assists.
TEST(LockstepTrial, ForcedAssistanceIsConstantWhileGrasped) {
  LockstepOptions o = sliding_options(3, 10.0);
  o.assistance = ForcedAssistance::positioning;
  const TrialResult r = run_lockstep_trial(shipped("sliding_object_1dof.yaml"), o);
  ASSERT_GT(r.rows.size(), 5000U);
  std::size_t grasped = 0;
  std::size_t labelled = 0;
  for (const auto& row : r.rows) {
    labelled += row.label_status == ipc::RecordedLabelStatus::fresh ? 1U : 0U;
    if (!row.grasp || row.blend_weight < 1.0) continue;
    ++grasped;
    EXPECT_EQ(row.assistance, AssistanceLaw::static_friction) << "t = " << row.time_s;
  }
  EXPECT_GT(grasped, r.rows.size() / 2);
  EXPECT_GT(labelled, 0U);
  EXPECT_GT(r.counters.labels_accepted, 0U);
  EXPECT_EQ(r.counters.safe_stops, 0U);

  o.assistance = ForcedAssistance::none;
  const TrialResult unassisted = run_lockstep_trial(shipped("sliding_object_1dof.yaml"), o);
  ASSERT_GT(unassisted.rows.size(), 5000U);
  for (const auto& row : unassisted.rows) {
    ASSERT_EQ(row.assistance, AssistanceLaw::none) << "t = " << row.time_s;
  }
}

TEST(LockstepTrial, CorrectionOffReportsTheRawLabel) {
  // hard_drive enables the agreement criterion; off, the corrected label is T(1) on every row.
  LockstepOptions o;
  o.seed = 5;
  o.models = &hard_drive_models();
  o.max_duration_s = 6.0;
  o.correction = false;
  const TrialResult r = run_lockstep_trial(shipped("hard_drive.yaml"), o);
  ASSERT_GT(r.rows.size(), 3000U);
  for (const auto& row : r.rows) {
    ASSERT_EQ(row.corrected_label, row.raw_label) << "t = " << row.time_s;
    ASSERT_FALSE(row.disagreement);
  }
  EXPECT_EQ(r.counters.telemetry_dropped, 0U);
}

// AGR §2.5: the agreement thresholds learnt into the model file are the ones the RT criterion
// uses (they travel with the feature thresholds in the ThresholdUpdate). The same trial with the
// model file's thresholds far below every interactive force and acceleration fires DC, with them
// far above never does; the configured thresholds (agreement.*) are the same in both runs.
TEST(LockstepTrial, TheModelFileAgreementThresholdsDecideTheDisagreement) {
  const auto disagreement_rows = [](double threshold) {
    classifier::ModelSet models = hard_drive_models();
    models.agreement_thresholds = classifier::AgreementThresholdModel{
        threshold, threshold, std::array<double, 3>{threshold, threshold, threshold}};
    LockstepOptions o;
    o.seed = 7;
    o.models = &models;
    o.max_duration_s = 10.0;
    o.correction = true;
    const TrialResult r = run_lockstep_trial(shipped("hard_drive.yaml"), o);
    EXPECT_GT(r.rows.size(), 5000U);
    return std::count_if(r.rows.begin(), r.rows.end(),
                         [](const ipc::RecordingRow& row) { return row.disagreement; });
  };
  const auto low = disagreement_rows(1e-6);
  const auto high = disagreement_rows(1e9);
  EXPECT_GT(low, 0) << "thresholds of 1e-6 in the model file";
  EXPECT_EQ(high, 0) << "thresholds of 1e9 in the model file";
}

TEST(LockstepTrial, OptionsOverrideTheConfiguration) {
  const auto c = shipped("hard_drive.yaml");
  LockstepOptions o;
  o.assistance = ForcedAssistance::carrying;
  o.correction = false;
  o.score = classifier::ScoreMode::raw;
  const auto a = lockstep_configuration(c, o);
  const auto b = lockstep_configuration(c, o);
  EXPECT_EQ(a.control.assistance.forced, ForcedAssistance::carrying);
  EXPECT_FALSE(a.agreement.enabled);
  EXPECT_EQ(a.recognition.classifier.score, classifier::ScoreMode::raw);
  ASSERT_EQ(a.can.buses.size(), c.can.buses.size());
  for (std::size_t i = 0; i < a.can.buses.size(); ++i) {
    EXPECT_THAT(a.can.buses[i].uri, ::testing::StartsWith("mem:lockstep-"));
    EXPECT_NE(a.can.buses[i].uri, b.can.buses[i].uri);  // unique per trial
  }
  const auto same = lockstep_configuration(c, LockstepOptions{});
  EXPECT_EQ(same.control, c.control);
  EXPECT_EQ(same.agreement, c.agreement);
}

// The RT part of every tick (the nodes, the plant and Controller::step) allocates nothing; the
// classifier and the recorder (serve_classifier, record) may, and are outside the count.
TEST(LockstepTrial, TheRtPartOfATickAllocatesNothing) {
  for (const char* file : {"sliding_object_1dof.yaml", "hard_drive.yaml"}) {
    SCOPED_TRACE(file);
    LockstepOptions o;
    o.seed = 2;
    o.models = std::string(file) == "hard_drive.yaml" ? &hard_drive_models() : &sliding_models();
    o.max_duration_s = 60.0;
    LockstepTrial trial(shipped(file), o);
    for (int i = 0; i < 200; ++i) ASSERT_TRUE(trial.tick());  // construction-time warm-up
    std::size_t allocations = 0;
    for (int i = 0; i < 4000; ++i) {
      {
        test::AllocationCounter counter;
        trial.step_nodes();
        trial.step_controller();
        allocations += counter.count();
      }
      trial.serve_classifier();
      trial.record();
      ASSERT_TRUE(trial.advance());
    }
    EXPECT_EQ(allocations, 0U);
    EXPECT_TRUE(trial.controller().started());
    EXPECT_GT(trial.counters().labels_accepted, 0U);
  }
}

TEST(LockstepTrial, RunTrialsWritesOneReadableRecordingPerSeed) {
  const fs::path dir = fs::temp_directory_path() / "teleassist_lockstep_run_trials";
  fs::remove_all(dir);
  std::vector<TrialProgress> progress;
  LockstepOptions o = sliding_options(0, 3.0);
  o.progress = [&](const TrialProgress& p) { progress.push_back(p); };
  const auto results = run_trials(shipped("sliding_object_1dof.yaml"), o, 2, 40, dir);
  ASSERT_EQ(results.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(results[i].seed, 40 + i);
    EXPECT_EQ(results[i].recording, dir / trial_file_name(i));
    EXPECT_TRUE(results[i].rows.empty());
    const auto rows = ipc::read_recording(results[i].recording);
    EXPECT_EQ(rows.size(), results[i].counters.cycles_run);
    // The file is the same trial as a direct run with that seed.
    EXPECT_TRUE(
        rows ==
        run_lockstep_trial(shipped("sliding_object_1dof.yaml"), sliding_options(40 + i, 3.0)).rows);
  }
  EXPECT_EQ(trial_file_name(7), "trial_007.csv");
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back().trial, 1U);
  EXPECT_EQ(progress.back().trials, 2U);
  EXPECT_TRUE(progress.back().done);
  EXPECT_NEAR(progress.back().simulated_s, 3.0, 1e-9);
  fs::remove_all(dir);
  EXPECT_THROW((void)run_trials(shipped("sliding_object_1dof.yaml"), o, 0, 1, dir),
               std::invalid_argument);
}

// --population: trial i runs operator i of the population (the same operator for the same
// population seed and index, whatever the trial seed), named in its recording's header.
TEST(LockstepTrial, PopulationTrialsRunTheDrawnOperatorAndNameItInTheRecording) {
  const fs::path dir =
      fs::temp_directory_path() / ("teleassist_lockstep_population_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto c = shipped("sliding_object_1dof.yaml");
  LockstepOptions o = sliding_options(0, 2.0);
  o.population_seed = 77;
  const auto results = run_trials(c, o, 2, 5, dir);
  ASSERT_EQ(results.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    const config::OperatorProfile drawn =
        config::draw_operator(c.simulation.operator_model.population, 77, i);
    EXPECT_EQ(results[i].operator_profile, drawn);
    const auto header = ipc::read_recording_header_lines(results[i].recording);
    ASSERT_EQ(header.size(), 3U);
    EXPECT_EQ(header[0], operator_header(drawn));
    // The seeds, for training's record of them (model file training_seeds).
    EXPECT_EQ(header[1], "seed " + std::to_string(5 + i));
    EXPECT_EQ(header[2], "population_seed 77");
    EXPECT_THAT(header[0], ::testing::StartsWith("operator population-" + std::to_string(i) +
                                                 " stiffness_n_per_m="));
    EXPECT_EQ(results[i].safety.operator_header, header[0]);
  }
  EXPECT_NE(results[0].operator_profile.stiffness_n_per_m,
            results[1].operator_profile.stiffness_n_per_m);
  // A named-profile run records the profile it ran.
  const auto named = run_lockstep_trial(c, sliding_options(5, 1.0));
  EXPECT_EQ(named.operator_profile.name, "nominal");
  fs::remove_all(dir);
}

TEST(LockstepTrial, BadOptionsAreNamed) {
  const auto c = shipped("sliding_object_1dof.yaml");
  const auto message = [&](const LockstepOptions& o) -> std::string {
    try {
      LockstepTrial trial(c, o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(no error)";
  };
  LockstepOptions o;
  o.max_duration_s = 0.0;
  EXPECT_THAT(message(o), HasSubstr("max duration: expected a number of seconds in (0, 1e6]"));
  o = {};
  o.operator_profile = "sleepy";
  EXPECT_THAT(message(o), HasSubstr("'sleepy'"));
  o = {};
  o.operator_profile = "firm";
  o.drawn_operator = config::draw_operator(c.simulation.operator_model.population, 1, 0);
  EXPECT_THAT(message(o), HasSubstr("a drawn population operator and a named profile exclude "
                                    "each other"));
  // The 1-DOF models (M = 256: 4 signals × 2 bits) against 8 subranges (4 × 3 bits, M = 4096).
  auto wide = c;
  wide.recognition.features.subranges = 8;
  wide.recognition.features.thresholds.clear();
  wide.recognition.features.hysteresis.values.clear();
  o = {};
  o.models = &sliding_models();
  try {
    LockstepTrial trial(wide, o);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("models: "));
  }
}

}  // namespace
}  // namespace teleassist::hil_mocks
