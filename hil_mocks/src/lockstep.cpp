// The lock-step runner (lockstep.hpp; docs/simulation.md).

#include "teleassist/hil_mocks/lockstep.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <utility>

#include "teleassist/classifier_service/classifier_service.hpp"
#include "teleassist/drivers/can_clock.hpp"
#include "teleassist/hil_mocks/plant.hpp"
#include "teleassist/rt_core/controller.hpp"
#include "teleassist/rt_core/telemetry_row.hpp"

namespace teleassist::hil_mocks {

namespace cfg = teleassist::config;
namespace cls = teleassist::classifier;
namespace rt = teleassist::rt_core;
using WallClock = std::chrono::steady_clock;

namespace {

// The time of tick 0. Not 0: the LabelGate and the event-to-label histogram treat timestamps
// ≤ 0 as "none", and a real CLOCK_MONOTONIC is never near 0 either.
constexpr std::int64_t kStartNs = 1'000'000'000;

std::atomic<std::uint64_t> g_trial_counter{0};

// A deterministic, never-zero classifier instance per seed (LabelGate rejects 0): splitmix64.
std::uint64_t instance_for(std::uint64_t seed) noexcept {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  z ^= z >> 31U;
  return z == 0 ? 1 : z;
}

// The controller's EventSink in a lock-step run: a fixed buffer filled by Controller::step
// (RT-safe: no allocation, no lock) and emptied by serve_classifier() after every step. One
// cycle emits at most D events (one per changed signal) and one sample.
class BufferedSink final : public rt::EventSink {
 public:
  static constexpr std::size_t kEvents = 64;
  static constexpr std::size_t kSamples = 8;

  bool push_event(const ipc::FeatureEventRecord& event) noexcept override {
    if (event_count_ == kEvents) return false;
    events_[event_count_++] = event;
    return true;
  }
  bool push_sample(const ipc::SignalSampleRecord& sample) noexcept override {
    if (sample_count_ == kSamples) return false;
    samples_[sample_count_++] = sample;
    return true;
  }

  [[nodiscard]] std::span<const ipc::FeatureEventRecord> events() const noexcept {
    return {events_.data(), event_count_};
  }
  [[nodiscard]] std::span<const ipc::SignalSampleRecord> samples() const noexcept {
    return {samples_.data(), sample_count_};
  }
  void clear() noexcept {
    event_count_ = 0;
    sample_count_ = 0;
  }

 private:
  std::array<ipc::FeatureEventRecord, kEvents> events_{};
  std::array<ipc::SignalSampleRecord, kSamples> samples_{};
  std::size_t event_count_ = 0;
  std::size_t sample_count_ = 0;
};

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument(what);
}

void check_options(const LockstepOptions& o) {
  if (!(o.max_duration_s > 0.0 && o.max_duration_s <= 1e6)) {
    bad(fmt::format("max duration: expected a number of seconds in (0, 1e6], got {}",
                    o.max_duration_s));
  }
  if (!(o.progress_interval_s > 0.0)) {
    bad(fmt::format("progress interval: expected a number of seconds > 0, got {}",
                    o.progress_interval_s));
  }
  if (o.drawn_operator && !o.operator_profile.empty()) {
    bad("operator profile '" + o.operator_profile +
        "': a drawn population operator and a named profile exclude each other");
  }
  if (!(o.safe_stop_tail_s >= 0.0)) {
    bad(fmt::format("safe-stop tail: expected a number of seconds >= 0, got {}",
                    o.safe_stop_tail_s));
  }
}

}  // namespace

cfg::Configuration lockstep_configuration(const cfg::Configuration& config,
                                          const LockstepOptions& options) {
  cfg::Configuration c = config;
  const std::uint64_t n = g_trial_counter.fetch_add(1, std::memory_order_relaxed);
  const auto pid = static_cast<long>(::getpid());
  for (auto& b : c.can.buses) b.uri = fmt::format("mem:lockstep-{}-{}-{}", pid, n, b.name);
  if (options.assistance) c.control.assistance.forced = *options.assistance;
  if (options.correction) c.agreement.enabled = *options.correction;
  if (options.score) c.recognition.classifier.score = *options.score;
  if (options.drawn_operator) {
    // The drawn operator joins the profiles and is selected, so the plant runs it as any other.
    c.simulation.operator_model.profiles.push_back(*options.drawn_operator);
    c.simulation.operator_model.profile = options.drawn_operator->name;
  }
  return c;
}

struct LockstepTrial::Impl {
  Impl(const cfg::Configuration& config, const LockstepOptions& o)
      : options(o),
        configuration(lockstep_configuration(config, o)),
        period_ns(static_cast<std::int64_t>(
            std::llround(1e9 * configuration.scenario.sample_period_s()))),
        clock(kStartNs),
        now(kStartNs) {
    check_options(o);
    make_classifier();
    if (o.use_plant && configuration.simulation.present) {
      plant = std::make_unique<Plant>(configuration, o.seed,
                                      o.operator_profile.empty()
                                          ? configuration.simulation.operator_model.profile
                                          : o.operator_profile);
    } else if (!o.operator_profile.empty()) {
      bad("operator profile '" + o.operator_profile +
          "': needs the scenario plant (a simulation section in the configuration)");
    }
    HilNodeHostOptions host_options;
    host_options.profile = o.profile;
    host_options.profile.seed = o.seed;
    host_options.plant = plant.get();
    host = std::make_unique<HilNodeHost>(configuration, clock, host_options);
    controller = std::make_unique<rt::Controller>(configuration, clock, &sink, 1024);
    telemetry = std::make_unique<ipc::SpscRingReader<rt::TelemetryRecord>>(
        controller->telemetry().reader());
    result.seed = o.seed;
    max_ticks = static_cast<std::uint64_t>(
        std::ceil(o.max_duration_s * 1e9 / static_cast<double>(period_ns)));
    expected_s = plant ? std::min(plant->nominal_duration_s(), o.max_duration_s) : o.max_duration_s;
    // One row per tick: room for the expected run (and 10 % more) up front, instead of the
    // vector's doublings copying every row and faulting in new pages (docs/simulation.md "Speed").
    result.rows.reserve(static_cast<std::size_t>(
        std::min<double>(static_cast<double>(max_ticks),
                         std::ceil(1.1 * expected_s * 1e9 / static_cast<double>(period_ns)))));
    // Without a plant the operator is scripted: deadman held, gripper closed (so the label, not
    // the grasp rule, decides the task), no ground truth.
    scripted_operator.deadman_pressed = 1;
    scripted_operator.gripper_closed = 1;
    scripted_operator.ground_truth_task = ipc::kNoLabel;
    // What teleassist-classifier does when it attaches: publish the thresholds in force; the
    // cycle extracts no features before its first update (docs/classifier_service.md).
    if (service) {
      if (auto update = service->threshold_update(now)) {
        controller->inbox().thresholds.write(*update);
        ++counters.threshold_updates;
      }
    }
    wall_start = WallClock::now();
  }

  void make_classifier() {
    if (options.models == nullptr) return;
    const cls::ModelSet& models = *options.models;
    if (const auto problem = cls::check_alphabet(configuration.recognition.features, models);
        !problem.empty()) {
      bad("models: " + problem);
    }
    try {
      service.emplace(models.classifiers,
                      cls::service_options(configuration, models, instance_for(options.seed)));
    } catch (const std::invalid_argument& e) {
      bad(fmt::format("models: {} (recognition.classifier.mode: {})", e.what(),
                      configuration.recognition.classifier.mode == cls::ClassifierMode::pooled
                          ? "pooled"
                          : "per_assistance"));
    }
  }

  void step_nodes() noexcept {
    clock.set_ns(now);
    host->step(now);
    // The plant's operator: deadman, gripper and the ground truth of this tick.
    ipc::OperatorInput op = plant ? host->plant_outputs().operator_input : scripted_operator;
    op.sequence = counters.ticks;
    if (plant && host->plant_outputs().finished) plant_finished = true;
    controller->inbox().operator_input.write(op);
  }

  void step_controller() noexcept {
    controller->step(now, false);
    if (!controller->started()) ++counters.start_up_ticks;
  }

  void serve_classifier() {
    if (service) {
      for (const auto& event : sink.events()) {
        if (auto label = service->on_event(event, now)) {
          controller->inbox().label.write(*label);
          ++counters.labels_produced;
        }
      }
      for (const auto& sample : sink.samples()) {
        if (auto update = service->on_sample(sample, now)) {
          controller->inbox().thresholds.write(*update);
          ++counters.threshold_updates;
        }
        if (auto label = service->republish(sample, now)) {
          controller->inbox().label.write(*label);
          ++counters.labels_republished;
        }
      }
    }
    sink.clear();
  }

  void record() {
    rt::TelemetryRecord r;
    while (telemetry->pop(r)) {
      result.rows.push_back(rt::to_recording_row(r, kStartNs));
      const bool stopped = r.safety_state != rt::SafetyState::running;
      if (stopped && !was_stopped) {
        ++counters.safe_stops;
        if (!stop_seen_ns) stop_seen_ns = r.time_ns;
      }
      was_stopped = stopped;
    }
  }

  bool advance() {
    ++counters.ticks;
    now += period_ns;
    const double sim = simulated_s();
    if (options.progress && sim >= next_progress_s) {
      next_progress_s += options.progress_interval_s;
      report(false);
    }
    if (plant_finished || counters.ticks >= max_ticks) return false;
    if (options.stop_on_safe_stop && stop_seen_ns &&
        now - *stop_seen_ns >= static_cast<std::int64_t>(options.safe_stop_tail_s * 1e9)) {
      return false;
    }
    return true;
  }

  [[nodiscard]] double simulated_s() const noexcept {
    return static_cast<double>(now - kStartNs) * 1e-9;
  }

  void report(bool done) const {
    TrialProgress p;
    p.simulated_s = simulated_s();
    p.wall_s = std::chrono::duration<double>(WallClock::now() - wall_start).count();
    p.expected_s = expected_s;
    p.done = done;
    options.progress(p);
  }

  void fill_counters() noexcept {
    const auto& k = controller->counters();
    counters.cycles_run = result.rows.size();
    counters.events = k.events_sent.load();
    counters.events_dropped = k.events_dropped.load();
    counters.samples_dropped = k.samples_dropped.load();
    counters.labels_accepted = k.labels_accepted.load();
    counters.labels_rejected = k.labels_rejected.load();
    counters.telemetry_dropped = k.telemetry_dropped.load();
    counters.first_cause = k.first_cause.load();
    counters.events_unclassified = service ? service->stats().unclassified : 0;
  }

  LockstepOptions options;
  cfg::Configuration configuration;  // owned: the controller and the host keep references
  std::int64_t period_ns;
  drivers::ManualCanClock clock;
  std::int64_t now;
  std::optional<cls::ClassifierService> service;
  BufferedSink sink;
  std::unique_ptr<Plant> plant;  // before the host: the host holds a pointer to it
  std::unique_ptr<HilNodeHost> host;
  std::unique_ptr<rt::Controller> controller;
  std::unique_ptr<ipc::SpscRingReader<rt::TelemetryRecord>> telemetry;
  ipc::OperatorInput scripted_operator{};
  TrialCounters counters;
  TrialResult result;
  std::uint64_t max_ticks = 0;
  double expected_s = 0.0;
  double next_progress_s = 0.0;
  bool was_stopped = false;
  std::optional<std::int64_t> stop_seen_ns;
  bool plant_finished = false;
  WallClock::time_point wall_start;
  bool taken = false;
};

LockstepTrial::LockstepTrial(const cfg::Configuration& config, const LockstepOptions& options)
    : impl_(std::make_unique<Impl>(config, options)) {
  impl_->next_progress_s = options.progress_interval_s;
}

LockstepTrial::~LockstepTrial() = default;

bool LockstepTrial::tick() {
  step_nodes();
  step_controller();
  serve_classifier();
  record();
  return advance();
}

void LockstepTrial::step_nodes() noexcept {
  impl_->step_nodes();
}
void LockstepTrial::step_controller() noexcept {
  impl_->step_controller();
}
void LockstepTrial::serve_classifier() {
  impl_->serve_classifier();
}
void LockstepTrial::record() {
  impl_->record();
}
bool LockstepTrial::advance() {
  return impl_->advance();
}

TrialResult LockstepTrial::take_result() {
  Impl& s = *impl_;
  if (s.taken) throw std::logic_error("LockstepTrial::take_result called twice");
  s.taken = true;
  s.fill_counters();
  s.result.finished = s.plant_finished;
  s.result.simulated_s = s.simulated_s();
  s.result.wall_s = std::chrono::duration<double>(WallClock::now() - s.wall_start).count();
  s.result.counters = s.counters;
  if (s.plant) s.result.operator_profile = s.plant->operator_profile();
  s.result.safety =
      trial_safety(s.result.rows, s.result.finished,
                   s.plant ? operator_header(s.result.operator_profile) : std::string());
  if (s.options.progress) s.report(true);
  return std::move(s.result);
}

std::int64_t LockstepTrial::now_ns() const noexcept {
  return impl_->now;
}
double LockstepTrial::simulated_s() const noexcept {
  return impl_->simulated_s();
}
const cfg::Configuration& LockstepTrial::configuration() const noexcept {
  return impl_->configuration;
}
rt::Controller& LockstepTrial::controller() noexcept {
  return *impl_->controller;
}
HilNodeHost& LockstepTrial::host() noexcept {
  return *impl_->host;
}
bool LockstepTrial::has_plant() const noexcept {
  return impl_->plant != nullptr;
}
const Plant* LockstepTrial::plant() const noexcept {
  return impl_->plant.get();
}
bool LockstepTrial::has_classifier() const noexcept {
  return impl_->service.has_value();
}
const cls::ClassifierService* LockstepTrial::classifier() const noexcept {
  return impl_->service ? &*impl_->service : nullptr;
}
const TrialCounters& LockstepTrial::counters() noexcept {
  impl_->fill_counters();
  return impl_->counters;
}
const std::vector<ipc::RecordingRow>& LockstepTrial::rows() const noexcept {
  return impl_->result.rows;
}

namespace {

TrialResult run_one(const cfg::Configuration& config, const LockstepOptions& options,
                    std::size_t index, std::size_t count) {
  LockstepOptions o = options;
  if (options.progress) {
    o.progress = [&options, index, count](TrialProgress p) {
      p.trial = index;
      p.trials = count;
      options.progress(p);
    };
  }
  LockstepTrial trial(config, o);
  while (trial.tick()) {
  }
  return trial.take_result();
}

}  // namespace

TrialResult run_lockstep_trial(const cfg::Configuration& config, const LockstepOptions& options) {
  return run_one(config, options, 0, 1);
}

std::string operator_header(const cfg::OperatorProfile& profile) {
  std::string line = "operator " + profile.name;
  for (const auto& info : cfg::kOperatorParameters) {
    line += fmt::format(" {}={}", info.key, profile.*info.member);
  }
  return line;
}

void write_trial_recording(const TrialResult& result) {
  std::vector<std::string> header;
  if (!result.operator_profile.name.empty())
    header.push_back(operator_header(result.operator_profile));
  // The seeds, so that training records what it learnt from (model file training_seeds).
  header.push_back(fmt::format("seed {}", result.seed));
  if (result.population_seed)
    header.push_back(fmt::format("population_seed {}", *result.population_seed));
  ipc::write_recording(result.recording, result.rows, header);
}

std::string trial_file_name(std::size_t index) {
  return fmt::format("trial_{:03d}.csv", index);
}

std::vector<TrialResult> run_trials(const cfg::Configuration& config,
                                    const LockstepOptions& options, std::size_t trials,
                                    std::uint64_t seed, const std::filesystem::path& out_dir) {
  if (trials == 0) bad("trials: expected at least 1, got 0");
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    throw std::runtime_error(
        fmt::format("cannot create the output directory {}: {}", out_dir.string(), ec.message()));
  }
  std::vector<TrialResult> results;
  results.reserve(trials);
  for (std::size_t i = 0; i < trials; ++i) {
    LockstepOptions o = options;
    o.seed = seed + i;
    if (options.population_seed) {
      o.drawn_operator = cfg::draw_operator(config.simulation.operator_model.population,
                                            *options.population_seed, i);
    }
    TrialResult r = run_one(config, o, i, trials);
    r.population_seed = options.population_seed;
    r.recording = out_dir / trial_file_name(i);
    write_trial_recording(r);
    r.rows.clear();
    r.rows.shrink_to_fit();
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace teleassist::hil_mocks
