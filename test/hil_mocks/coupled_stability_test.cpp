// Coupled stability at the corners of the operator population (issue 11 item 3, docs/control.md
// "Coupled stability"): whole lock-step hard-drive trials (controller, simulated drives and JR3s,
// the scenario's plant with its rack, rails and exchange table) with the operator at a corner of
// simulation.operator.population — stiff + late and soft + fast — under each assistance law
// forced for the whole trial, and under every pair of laws switched back and forth at the
// moments that load the switch most (pulling against the rails, lifting the drive, carrying,
// inserting, aligning). Each trial must finish without a safe stop, keep the contact force
// below 90 % of the supervisor's limit and keep the scale-aware passivity observer's energy
// above a stated bound.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

#include "teleassist/classifier_service/model_file.hpp"
#include "teleassist/config/loader.hpp"
#include "teleassist/config/simulation.hpp"
#include "teleassist/hil_mocks/evaluation.hpp"
#include "teleassist/hil_mocks/lockstep.hpp"
#include "teleassist/hil_mocks/plant.hpp"
#include "teleassist/rt_core/controller.hpp"
#include "teleassist/rt_core/safety_supervisor.hpp"

namespace teleassist::hil_mocks {
namespace {

using config::ForcedAssistance;

enum class Corner { stiff_and_late, soft_and_fast };

const char* to_string(Corner c) {
  return c == Corner::stiff_and_late ? "stiff_late" : "soft_fast";
}

// A corner of the population: every parameter at the end of its range that makes the coupled
// loop worse for that corner. Both corners take the least damping (D_h), the least intrinsic
// share (the most delayed impedance), the most noise, tremor and drift, the quickest and
// strongest persistence and the strongest arm. Stiff + late: the stiffest (K, stiffening and
// its bound), slowest-moving, latest reacting operator with the slowest visual loop. Soft +
// fast: the softest, fastest-moving operator with the shortest delays.
config::OperatorProfile corner_operator(Corner corner) {
  const config::OperatorRanges ranges = config::default_population_ranges();
  const auto low = [&](double config::OperatorProfile::*member) {
    for (std::size_t i = 0; i < config::kOperatorParameters.size(); ++i) {
      if (config::kOperatorParameters[i].member == member) return ranges[i].min;
    }
    ADD_FAILURE() << "no population range";
    return 0.0;
  };
  const auto high = [&](double config::OperatorProfile::*member) {
    for (std::size_t i = 0; i < config::kOperatorParameters.size(); ++i) {
      if (config::kOperatorParameters[i].member == member) return ranges[i].max;
    }
    ADD_FAILURE() << "no population range";
    return 0.0;
  };
  using P = config::OperatorProfile;
  P p;
  p.name = std::string("corner-") + to_string(corner);
  p.damping_ns_per_m = low(&P::damping_ns_per_m);
  p.intrinsic_share = low(&P::intrinsic_share);
  p.force_noise_n = high(&P::force_noise_n);
  p.tremor_n = high(&P::tremor_n);
  p.tremor_hz = high(&P::tremor_hz);
  p.drift_n = high(&P::drift_n);
  p.drift_time_constant_s = low(&P::drift_time_constant_s);
  p.persistence_time_s = low(&P::persistence_time_s);
  p.persistence_ratio = high(&P::persistence_ratio);
  p.max_force_n = high(&P::max_force_n);
  p.weight_feedforward = high(&P::weight_feedforward);
  const bool stiff = corner == Corner::stiff_and_late;
  p.stiffness_n_per_m = stiff ? high(&P::stiffness_n_per_m) : low(&P::stiffness_n_per_m);
  p.stiffening_per_m = stiff ? high(&P::stiffening_per_m) : low(&P::stiffening_per_m);
  p.max_stiffness_factor = stiff ? high(&P::max_stiffness_factor) : low(&P::max_stiffness_factor);
  p.speed_scale = stiff ? low(&P::speed_scale) : high(&P::speed_scale);
  p.reaction_delay_s = stiff ? high(&P::reaction_delay_s) : low(&P::reaction_delay_s);
  p.visual_time_constant_s =
      stiff ? high(&P::visual_time_constant_s) : low(&P::visual_time_constant_s);
  return p;
}

const config::Configuration& hard_drive() {
  static const config::Configuration c =
      config::load_configuration(std::string(TELEASSIST_SOURCE_DIR) + "/config/hard_drive.yaml");
  return c;
}

// The moments of a trial at which a switch meets the largest push: (phase name, share of the
// phase's motion). The lift of carry_to_exchange is the lurch (a push held against CT's
// 10 % z scaling meeting CA's velocity scaling).
struct SwitchPoint {
  const char* phase;
  double share;
};
constexpr std::array<SwitchPoint, 5> kSwitchPoints{{{"pull_out", 0.5},
                                                    {"carry_to_exchange", 0.3},
                                                    {"carry_back", 0.5},
                                                    {"insert", 0.5},
                                                    {"align", 0.5}}};

struct CornerRun {
  TrialResult result;
  double min_scaled_network_energy_j = 0.0;
  std::size_t switches = 0;
};

// One lock-step trial with the corner's operator; the forced assistance starts as `first` and,
// when `second` differs, alternates between the two at every kSwitchPoints moment.
CornerRun run_corner(Corner corner, ForcedAssistance first, ForcedAssistance second,
                     std::uint64_t seed) {
  LockstepOptions o;
  o.seed = seed;
  o.max_duration_s = 120.0;
  o.assistance = first;
  o.drawn_operator = corner_operator(corner);
  LockstepTrial trial(hard_drive(), o);
  CornerRun run;
  std::int32_t phase = -1;
  double phase_start_s = 0.0;
  ForcedAssistance current = first;
  std::size_t next_point = 0;
  while (trial.tick()) {
    const PlantOutputs& plant = trial.host().plant_outputs();
    if (plant.phase_index != phase) {
      phase = plant.phase_index;
      phase_start_s = trial.simulated_s();
    }
    if (first != second && next_point < kSwitchPoints.size() && phase >= 0) {
      const PlantPhase& info = trial.plant()->phase(static_cast<std::size_t>(phase));
      const SwitchPoint& point = kSwitchPoints[next_point];
      if (std::string(info.name) == point.phase &&
          trial.simulated_s() >= phase_start_s + point.share * info.motion_s) {
        current = current == first ? second : first;
        trial.controller().force_assistance(current);
        ++next_point;
        ++run.switches;
      }
    }
    run.min_scaled_network_energy_j = std::min(
        run.min_scaled_network_energy_j, trial.controller().passivity().scaled_network_energy_j());
  }
  run.result = trial.take_result();
  return run;
}

// Bounds. Contact: the contact shaping stops the approach from 40 % of max_environment_force_n
// on, but an impact's first milliseconds (the wall's damper times the impact speed, while the
// slave's servo follows the stopped command) come before the cycle can act; the bound is the
// supervisor's own limit minus 10 %: a trial that needs the supervisor is a failure.
// Passivity: the scaled network can give back what the controller stores — CA's potential field
// (½ k R² = 0.36 J at the rim plus its capture band) and the virtual masses' kinetic energy
// (½ · 12 kg · (0.3 m/s)² = 0.54 J per device, ×10 when a switch lifts CT's κ_f from 0.1) —
// so −5 J is the stated bound (docs/control.md "Passivity observer").
constexpr double kMaxContactForceShare = 0.9;
constexpr double kMinScaledNetworkEnergyJ = -5.0;

void expect_stable(const CornerRun& run, const config::Configuration& c) {
  const TrialResult& r = run.result;
  const TrialSafety safety = trial_safety(r.rows, r.finished, r.operator_profile.name);
  EXPECT_TRUE(r.finished) << "simulated " << r.simulated_s << " s";
  EXPECT_EQ(r.counters.safe_stops, 0U)
      << "first stop: " << safety.causes << " (max |f_e| " << safety.max_environment_force_n
      << " N, max commanded " << safety.max_commanded_speed_m_per_s << " m/s)";
  EXPECT_LT(safety.max_environment_force_n,
            kMaxContactForceShare * c.safety.max_environment_force_n);
  EXPECT_GE(run.min_scaled_network_energy_j, kMinScaledNetworkEnergyJ)
      << "unscaled network minimum " << safety.min_network_energy_j << " J";
  // Report, not assert: the figures a reader compares with docs/control.md.
  std::printf("corner %s: max |f_e| %.1f N, max commanded %.3f m/s, min E %.2f J, scaled %.2f J\n",
              r.operator_profile.name.c_str(), safety.max_environment_force_n,
              safety.max_commanded_speed_m_per_s, safety.min_network_energy_j,
              run.min_scaled_network_energy_j);
}

constexpr std::array<ForcedAssistance, 4> kLaws{
    ForcedAssistance::none, ForcedAssistance::transportation, ForcedAssistance::positioning,
    ForcedAssistance::carrying};

struct CornerCase {
  Corner corner;
  ForcedAssistance first;
  ForcedAssistance second;  // == first: the law for the whole trial
};

std::string case_name(const ::testing::TestParamInfo<CornerCase>& info) {
  std::string name = std::string(to_string(info.param.corner)) + "_" +
                     std::string(config::to_string(info.param.first));
  if (info.param.second != info.param.first) {
    name += "_and_" + std::string(config::to_string(info.param.second));
  }
  return name;
}

std::vector<CornerCase> per_law_cases() {
  std::vector<CornerCase> cases;
  for (Corner corner : {Corner::stiff_and_late, Corner::soft_and_fast}) {
    for (ForcedAssistance law : kLaws) cases.push_back({corner, law, law});
  }
  return cases;
}

std::vector<CornerCase> switch_cases() {
  std::vector<CornerCase> cases;
  for (Corner corner : {Corner::stiff_and_late, Corner::soft_and_fast}) {
    for (std::size_t i = 0; i < kLaws.size(); ++i) {
      for (std::size_t j = i + 1; j < kLaws.size(); ++j) {
        cases.push_back({corner, kLaws[i], kLaws[j]});
      }
    }
  }
  return cases;
}

class CornerPerLaw : public ::testing::TestWithParam<CornerCase> {};
class CornerSwitch : public ::testing::TestWithParam<CornerCase> {};

// The law forced for the whole trial (none: never assisted; a task's law while the drive is
// held): no safe stop, the contact force bounded, the scaled network passive within the bound.
TEST_P(CornerPerLaw, FinishesWithoutASafeStopAndStaysPassive) {
  const CornerRun run = run_corner(GetParam().corner, GetParam().first, GetParam().first, 3);
  expect_stable(run, hard_drive());
}

// Every pair of laws, switched A → B → A → B → A → B at the five loaded moments: each direction
// of each switch at least twice, under load.
TEST_P(CornerSwitch, SwitchingUnderLoadFinishesWithoutASafeStopAndStaysPassive) {
  const CornerRun run = run_corner(GetParam().corner, GetParam().first, GetParam().second, 3);
  EXPECT_EQ(run.switches, kSwitchPoints.size());
  expect_stable(run, hard_drive());
}

// The break-away of the population runs (docs/control.md "Break-away", docs/evaluation.md): the
// classical (no correction) trial of operator 9 of population seed 3000, trial seed 28, with
// the shipped models. Under a wrong CA label the drive, below the slot after a failed insertion,
// is pressed against an edge with about 50 N while the operator pushes; lowered, it slips past
// the edge, and without a hold the held push drove it into the next face at 0.26 m/s: 238 N, a
// safe stop. The trial must first show the break-away (else the plant, the models or the
// population changed and this test needs another trial: `teleassist eval --population … ` and
// a look for a contact force that falls by ≥ 30 N within 5 ms while the operator pushes), then
// finish without a stop, the contact force below 90 % of the supervisor's limit.
TEST(CoupledStability, APopulationBreakAwayNoLongerReachesTheSupervisor) {
  const config::Configuration& c = hard_drive();
  static const classifier::ModelSet models = classifier::read_model_file(
      std::string(TELEASSIST_SOURCE_DIR) + "/config/models/hard_drive.yaml");
  LockstepOptions o;
  o.seed = 28;
  o.correction = false;
  o.models = &models;
  o.drawn_operator = config::draw_operator(c.simulation.operator_model.population, 3000, 9);
  const TrialResult r = run_lockstep_trial(c, o);
  const auto norm = [](const ipc::RecordedVec3& v) {
    return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  };
  constexpr std::size_t kDropCycles = 5;
  std::size_t break_away = 0;
  for (std::size_t k = kDropCycles; k < r.rows.size() && break_away == 0; ++k) {
    const ipc::RecordedVec3& before = r.rows[k - kDropCycles].environment_force_n;
    const ipc::RecordedVec3& now = r.rows[k].environment_force_n;
    const ipc::RecordedVec3 released{before[0] - now[0], before[1] - now[1], before[2] - now[2]};
    if (norm(released) >= 30.0 && norm(now) < norm(before) &&
        norm(r.rows[k].human_force_n) >= 30.0) {
      break_away = k;
    }
  }
  ASSERT_GT(break_away, 0U) << "no break-away in this trial any more (see the comment above)";
  const TrialSafety safety = trial_safety(r.rows, r.finished, r.operator_profile.name);
  double after_n = 0.0;  // the largest contact force in the second after the break-away
  for (std::size_t k = break_away; k < std::min(r.rows.size(), break_away + 1000); ++k) {
    after_n = std::max(after_n, norm(r.rows[k].environment_force_n));
  }
  std::printf(
      "break-away at %.3f s: max |f_e| %.1f N in the second after it, %.1f N in the "
      "trial\n",
      r.rows[break_away].time_s, after_n, safety.max_environment_force_n);
  EXPECT_TRUE(r.finished) << "simulated " << r.simulated_s << " s";
  EXPECT_EQ(r.counters.safe_stops, 0U) << "first stop: " << safety.causes;
  EXPECT_LT(safety.max_environment_force_n,
            kMaxContactForceShare * c.safety.max_environment_force_n);
}

INSTANTIATE_TEST_SUITE_P(CoupledStability, CornerPerLaw, ::testing::ValuesIn(per_law_cases()),
                         case_name);
INSTANTIATE_TEST_SUITE_P(CoupledStability, CornerSwitch, ::testing::ValuesIn(switch_cases()),
                         case_name);

}  // namespace
}  // namespace teleassist::hil_mocks
