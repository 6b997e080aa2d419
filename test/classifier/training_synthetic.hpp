#pragma once
// Deterministic synthetic recordings for the training-pipeline tests and the committed
// reference under test/data/train/ (docs/training.md).
//
// Two feature signals (G = 3 levels each at 0, 10 and 20 signal units). A task execution walks
// through its task's cycle of level pairs (starting at a seeded position); each element is a
// "move" phase (|v_m| = 0.125 m/s, signal noise σ_move) followed by a "hold" phase (v_m = 0,
// noise σ_hold), so the steady state (hold) noise is known. Idle holds level (0, 0), v_m = 0.
// Every task visits all three levels of both signals, so the per-task K-means clusters lie at
// 0, 10, 20 and the thresholds near 5 and 15; the tasks differ in the order of the levels.
// Interactive force (z) and acceleration (x, y, z) depend on whether the active law is the
// task's own law (AGR §2.5: small) or a wrong one (large). Values are rounded to 1/16 (1/64
// for the acceleration), times are i / rate: with a dyadic rate (16, 64 Hz) the CSV numbers
// print short.

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "teleassist/classifier_service/hmm_sampling.hpp"
#include "teleassist/config/control.hpp"
#include "teleassist/ipc/recording.hpp"

namespace teleassist::test {

using config::AssistanceLaw;

struct SyntheticSegment {
  std::uint8_t task = 0;    // ipc TaskId
  double duration_s = 0.0;  // idle segments; task segments last `phases` phases
};

struct SyntheticParameters {
  double rate_hz = 64.0;
  double move_s = 0.125;
  double hold_s = 0.375;
  int phases = 4;  // phases per task execution
  double sigma_move = 1.0;
  double sigma_hold = 0.25;
  double correct_force_n = 4.0;
  double wrong_force_n = 25.0;
  double correct_acceleration = 0.25;
  double wrong_acceleration = 2.0;
};

// The law a task's own assistance is under the default configuration (auto mode).
inline AssistanceLaw own_law(std::uint8_t task) {
  switch (task) {
    case 1:
      return AssistanceLaw::transportation;
    case 2:
      return AssistanceLaw::positioning;
    case 3:
      return AssistanceLaw::carrying;
    default:
      return AssistanceLaw::none;
  }
}

inline double round_to(double v, double step) {
  return std::round(v / step) * step;
}

// `forced`: the law active for the whole trial (simulate --assistance X); nullptr-like
// `automatic` = true: each segment runs under its task's own law (idle: none).
inline std::vector<ipc::RecordingRow> synthetic_trial(const std::vector<SyntheticSegment>& segments,
                                                      bool automatic, AssistanceLaw forced,
                                                      std::uint64_t seed,
                                                      const SyntheticParameters& p = {}) {
  // Level cycles per task (signal 0, signal 1); idle is index 0.
  static const std::array<std::vector<std::array<int, 2>>, 4> kCycles = {{
      {{0, 0}},
      {{0, 0}, {1, 0}, {2, 1}, {1, 2}},
      {{0, 2}, {2, 0}, {0, 1}, {1, 1}},
      {{2, 2}, {1, 1}, {0, 2}, {2, 0}},
  }};
  std::mt19937_64 rng(seed);
  std::vector<ipc::RecordingRow> rows;
  const auto rows_of = [&](double s) { return static_cast<int>(std::lround(s * p.rate_hz)); };
  const auto emit = [&](std::uint8_t task, AssistanceLaw law, std::array<int, 2> levels,
                        bool moving) {
    ipc::RecordingRow r;
    r.cycle = rows.size();
    r.time_s = static_cast<double>(rows.size()) / p.rate_hz;
    r.ground_truth = task;
    r.assistance = law;
    r.grasp = task != 0;
    r.master_velocity_m_per_s = {moving ? 0.125 : 0.0, 0.0, 0.0};
    r.signal_count = 2;
    const double sigma = moving ? p.sigma_move : p.sigma_hold;
    for (std::size_t d = 0; d < 2; ++d) {
      // |f| ≥ 0 like a norm.
      r.signals[d] = std::abs(
          round_to(10.0 * levels[d] + sigma * classifier::standard_normal(rng), 1.0 / 16.0));
    }
    const bool wrong = task != 0 && law != own_law(task);
    if (law == AssistanceLaw::transportation || law == AssistanceLaw::positioning) {
      const double base = wrong ? p.wrong_force_n : p.correct_force_n;
      r.interactive_force_n[2] =
          round_to(base + std::abs(classifier::standard_normal(rng)), 1.0 / 16.0);
    }
    if (law == AssistanceLaw::carrying) {
      const double base = wrong ? p.wrong_acceleration : p.correct_acceleration;
      for (std::size_t k = 0; k < 3; ++k) {
        r.interactive_acceleration_m_per_s2[k] =
            round_to(base + 0.1 * std::abs(classifier::standard_normal(rng)), 1.0 / 64.0);
      }
    }
    rows.push_back(r);
  };
  for (const auto& seg : segments) {
    const AssistanceLaw law = automatic ? own_law(seg.task) : forced;
    if (seg.task == 0) {
      for (int i = 0; i < rows_of(seg.duration_s); ++i) emit(0, law, {0, 0}, false);
      continue;
    }
    const auto& cycle = kCycles[seg.task];
    std::size_t phase = static_cast<std::size_t>(rng() % cycle.size());
    for (int k = 0; k < p.phases; ++k, phase = (phase + 1) % cycle.size()) {
      for (int i = 0; i < rows_of(p.move_s); ++i) emit(seg.task, law, cycle[phase], true);
      for (int i = 0; i < rows_of(p.hold_s); ++i) emit(seg.task, law, cycle[phase], false);
    }
  }
  return rows;
}

// idle, then `rounds` × (transportation, carrying, positioning) separated by idle.
inline std::vector<SyntheticSegment> synthetic_schedule(int rounds, double idle_s = 0.5) {
  std::vector<SyntheticSegment> s{{0, idle_s}};
  for (int r = 0; r < rounds; ++r) {
    for (const std::uint8_t task : {std::uint8_t{1}, std::uint8_t{3}, std::uint8_t{2}}) {
      s.push_back({task, 0.0});
      s.push_back({0, idle_s});
    }
  }
  return s;
}

}  // namespace teleassist::test
