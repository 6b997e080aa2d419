#pragma once
// The lock-step runner [DESIGN §1, §8; docs/simulation.md]: one trial of the whole system in one
// process and one thread, deterministic per seed and as fast as the CPU allows. A
// ManualCanClock is the only time base; the configuration's buses are rewritten to `mem:` URIs
// unique to the trial (in-process VirtualCanBus with real frame encoding and the bit-time
// budget; no shared memory, parallel trials and tests never share a bus). Per 1 ms tick:
//
//   1. clock ← t;  HilNodeHost::step(t): the simulated JR3 and CiA 402 nodes drain the
//      controller's frames of tick t−1 (RPDOs + SYNC), the plant moves, the nodes send their
//      TPDOs and force frames;
//   2. the plant's OperatorInput (deadman, gripper, ground truth) → controller.inbox();
//   3. rt_core::Controller::step(t): reads the frames of step 1, runs the ControlCycle, sends
//      RPDOs + SYNC, pushes feature events and signal samples into the in-process sink;
//   4. the in-process ClassifierService answers the events with TaskLabels and the samples with
//      ThresholdUpdates → controller.inbox() (seen by the controller at tick t+1);
//   5. the telemetry ring is drained into recording rows.
//
// So the controller sees at tick t the plant state of tick t, and its targets act at tick t+1
// (one tick actuation delay, as on the robot: TPDOs of the SYNC of cycle k are read in cycle
// k+1), and a label reaches the cycle one tick after the event that caused it.
//
// Non-RT code (constructs, allocates, throws) around the RT parts it drives: step_nodes() and
// step_controller() are the allocation-free part of a tick (test: LockstepTrial.*Allocat*).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "teleassist/classifier_service/classifier.hpp"
#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/config/parameters.hpp"
#include "teleassist/hil_mocks/evaluation.hpp"
#include "teleassist/hil_mocks/hil_node_host.hpp"
#include "teleassist/hil_mocks/plant.hpp"
#include "teleassist/ipc/recording.hpp"

namespace teleassist::rt_core {
class Controller;
}
namespace teleassist::classifier {
class ClassifierService;
}

namespace teleassist::hil_mocks {

// Progress of a running trial (called from the runner's thread).
struct TrialProgress {
  std::size_t trial = 0;   // 0-based index in run_trials (0 for a single trial)
  std::size_t trials = 1;  // trials in this run
  double simulated_s = 0.0;
  double wall_s = 0.0;
  double expected_s = 0.0;  // the plant's nominal duration, else max_duration_s
  bool done = false;        // last call of this trial
};
using ProgressCallback = std::function<void(const TrialProgress&)>;

struct LockstepOptions {
  std::uint64_t seed = 1;  // plant timing, operator noise, sensor noise (same seed → same rows)
  // Overrides of the configuration (nullopt = as configured): control.assistance.forced
  // (`--assistance`) and agreement.enabled (`--correction`).
  std::optional<config::ForcedAssistance> assistance;
  std::optional<bool> correction;
  // Hard cap on simulated time, (0, 1e6] s. With a plant the trial ends when the plant reports
  // finished (or at this cap); without one this is the trial's length.
  double max_duration_s = 600.0;
  // The classifier's models (not owned, must outlive the call); nullptr = no classifier: no
  // labels, no threshold updates (the assistance stays none unless forced).
  const classifier::ModelSet* models = nullptr;
  // recognition.classifier.score override (the classifier mode always comes from the config).
  std::optional<classifier::ScoreMode> score;
  std::string operator_profile;  // simulation.operator.profile override; empty = as configured
  // An operator drawn from simulation.operator.population (config::draw_operator) instead of
  // a named profile; excludes operator_profile. run_trials: see population_seed.
  std::optional<config::OperatorProfile> drawn_operator;
  // run_trials only: trial i runs operator i of the population drawn with this seed
  // (`--population N --population-seed S`); nullopt = the named profile for every trial.
  std::optional<std::uint64_t> population_seed;
  // End the trial `safe_stop_tail_s` after a latched safe stop: nothing recovers it in a
  // lock-step run, the operator can no longer move the device.
  bool stop_on_safe_stop = true;
  double safe_stop_tail_s = 0.5;
  // With a `simulation` section (and use_plant) the scenario's Plant drives the sensors and the
  // operator input (deadman, gripper, ground truth) and ends the trial. Without: the scripted
  // ForceProfile of HilNodeHost, deadman held, gripper closed, ground truth unknown.
  bool use_plant = true;
  ForceProfile profile;  // HilNodeHost's default 10 N push; use 0 for the undamped 1-DOF object
  ProgressCallback progress;
  double progress_interval_s = 1.0;  // simulated seconds between progress calls
};

struct TrialCounters {
  std::uint64_t ticks = 0;            // 1 ms ticks run
  std::uint64_t start_up_ticks = 0;   // ticks before the cycle started (drive start-up)
  std::uint64_t cycles_run = 0;       // telemetry records (cycles of the ControlCycle)
  std::uint64_t events = 0;           // feature events sent by the controller
  std::uint64_t events_dropped = 0;   // sink full (never in a lock-step run: the sink is drained)
  std::uint64_t samples_dropped = 0;  // signal samples the sink could not take
  std::uint64_t labels_produced = 0;  // TaskLabels the classifier answered events with
  std::uint64_t labels_republished = 0;  // the ranking in force republished against samples
  std::uint64_t labels_accepted = 0;     // by the controller's LabelGate
  std::uint64_t labels_rejected = 0;
  std::uint64_t events_unclassified = 0;  // per_assistance without a classifier for the law
  std::uint64_t threshold_updates = 0;    // ThresholdUpdates published (incl. the initial one)
  std::uint64_t telemetry_dropped = 0;    // must stay 0: the ring is drained every tick
  std::uint64_t safe_stops = 0;           // latched stops (rising edges of the safe-stop state)
  std::uint32_t first_cause = 0;          // rt_core::SafetyCause of the last latched stop
};

struct TrialResult {
  std::uint64_t seed = 0;
  std::vector<ipc::RecordingRow> rows;  // one per cycle, time_s since the trial's first tick
  bool finished = false;                // the plant reported its last phase done
  double simulated_s = 0.0;
  double wall_s = 0.0;
  TrialCounters counters;
  std::filesystem::path recording;  // run_trials: the CSV written (rows are not kept)
  // The operator the plant ran (a named profile or a drawn one); empty name without a plant.
  config::OperatorProfile operator_profile;
  TrialSafety safety;  // max |f_e|, max |ẋ_s|, safe stops and causes, the operator header
  // run_trials with a population: the seed its operator was drawn with (the recording says so).
  std::optional<std::uint64_t> population_seed;
};

// The recording header line of a trial's operator (without "# "):
//   operator population-3 stiffness_n_per_m=412.5 damping_ns_per_m=… (every parameter)
[[nodiscard]] std::string operator_header(const config::OperatorProfile& profile);

// The configuration as a lock-step trial runs it: every bus on a `mem:` URI unique in the process
// (`mem:lockstep-<pid>-<n>-<bus>`), the options' overrides applied.
[[nodiscard]] config::Configuration lockstep_configuration(const config::Configuration& config,
                                                           const LockstepOptions& options);

// One trial as an object: construct, tick() until it returns false, result(). For tests and
// tools that need to look inside (the controller, the host) between ticks.
class LockstepTrial {
 public:
  // Throws std::invalid_argument for options or models that do not fit the configuration (the
  // message names the option or the model file problem) and what the parts' constructors throw.
  LockstepTrial(const config::Configuration& config, const LockstepOptions& options);
  ~LockstepTrial();
  LockstepTrial(const LockstepTrial&) = delete;
  LockstepTrial& operator=(const LockstepTrial&) = delete;
  LockstepTrial(LockstepTrial&&) = delete;
  LockstepTrial& operator=(LockstepTrial&&) = delete;

  // One 1 ms tick (steps 1–5 above); false once the trial is over (finished, cap, safe stop).
  bool tick();
  // The parts of a tick, in this order: step_nodes() (1, 2) and step_controller() (3) are
  // noexcept and allocation-free; serve_classifier() (4) and record() (5) allocate.
  void step_nodes() noexcept;
  void step_controller() noexcept;
  void serve_classifier();
  void record();
  // Moves the time to the next tick and decides whether the trial goes on.
  bool advance();

  // The result so far (rows recorded up to now); call once, at the end.
  [[nodiscard]] TrialResult take_result();

  [[nodiscard]] std::int64_t now_ns() const noexcept;
  [[nodiscard]] double simulated_s() const noexcept;
  [[nodiscard]] const config::Configuration& configuration() const noexcept;
  [[nodiscard]] rt_core::Controller& controller() noexcept;
  [[nodiscard]] HilNodeHost& host() noexcept;
  [[nodiscard]] bool has_plant() const noexcept;
  [[nodiscard]] const Plant* plant() const noexcept;  // nullptr: scripted ForceProfile
  [[nodiscard]] bool has_classifier() const noexcept;
  [[nodiscard]] const classifier::ClassifierService* classifier() const noexcept;
  [[nodiscard]] const TrialCounters& counters() noexcept;  // refreshed from the controller
  [[nodiscard]] const std::vector<ipc::RecordingRow>& rows() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// One whole trial. Same configuration, options and seed → bit-identical rows.
[[nodiscard]] TrialResult run_lockstep_trial(const config::Configuration& config,
                                             const LockstepOptions& options);

// `trials` trials with seeds seed, seed + 1, …, written to `out_dir/trial_000.csv`, … (format
// teleassist-recording/1; the directory is created). options.seed is ignored; progress reports
// trial k of N. Returns one result per trial with `rows` empty and `recording` set. Throws
// std::invalid_argument for trials == 0 and std::runtime_error when a file cannot be written.
[[nodiscard]] std::vector<TrialResult> run_trials(const config::Configuration& config,
                                                  const LockstepOptions& options,
                                                  std::size_t trials, std::uint64_t seed,
                                                  const std::filesystem::path& out_dir);

// Writes result.rows to result.recording (ipc::write_recording) with the operator_header()
// line in the recording's header when the trial had a plant.
void write_trial_recording(const TrialResult& result);

// "trial_007.csv" for index 7.
[[nodiscard]] std::string trial_file_name(std::size_t index);

}  // namespace teleassist::hil_mocks
