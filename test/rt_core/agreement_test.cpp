// Agreement criterion and correction [AGR §2.4–2.5, eq. 1–2, Fig. 4–5; DESIGN §3.5].
#define EIGEN_RUNTIME_NO_MALLOC
#include "teleassist/rt_core/agreement.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "alloc_counter.hpp"
#include "teleassist/rt_core/assistance.hpp"

namespace teleassist::rt_core {
namespace {

using classifier::Task;
using config::AssistanceLaw;
constexpr double kH = 0.001;

TEST(AgreementInteractiveForce, TruthTableOfEquationOne) {
  struct Row {
    double fh, fa, expected;
  };
  for (const Row r : {
           Row{5.0, -8.0, 5.0},   // opposite, |f_h| < |f_a| → f_h
           Row{-5.0, 8.0, -5.0},  // opposite, |f_h| < |f_a| → f_h
           Row{5.0, -5.0, 5.0},   // opposite, |f_h| = |f_a| → f_h (≤)
           Row{8.0, -5.0, 5.0},   // opposite, |f_h| > |f_a| → −f_a
           Row{-8.0, 5.0, -5.0},  // opposite, |f_h| > |f_a| → −f_a
           Row{5.0, 8.0, 0.0},    // same sign → 0
           Row{-5.0, -2.0, 0.0},  // same sign → 0
           Row{0.0, 0.0, 0.0},    // both zero
           Row{0.0, 4.0, 0.0},    // f_h = 0: sign differs, |0| ≤ |f_a| → f_h = 0
           Row{4.0, 0.0, 0.0},    // f_a = 0: sign differs, |f_h| > 0 → −f_a = 0
           Row{-0.0, 3.0, 0.0},   // negative zero is zero
       }) {
    EXPECT_EQ(interactive_force(r.fh, r.fa), r.expected) << r.fh << ", " << r.fa;
  }
  EXPECT_EQ(interactive_force(Eigen::Vector3d(5, 8, -8), Eigen::Vector3d(-8, 1, 5)),
            Eigen::Vector3d(5, 0, -5));
}

AgreementSignals forces(const Eigen::Vector3d& fh, const Eigen::Vector3d& fa) {
  AgreementSignals s;
  s.human_force_n = fh;
  s.assistance_force_n = fa;
  return s;
}

TEST(AgreementCriterion, TransportationEvaluatesZAgainstItsThreshold) {
  AgreementCriterion dc(config::AgreementParameters{}, kH);
  // CT opposes 90 % of f_hz: f_i = −f_a = 0.9 f_hz, DC from |f_hz| ≥ 17.8/0.9 = 19.78 N.
  AssistanceLaws laws(config::AssistanceParameters{}, config::AdmittanceParameters{});
  AssistanceTerms t;
  AssistanceInputs in;
  in.human_force_n = {0.0, 0.0, 20.0};
  laws.compute(AssistanceLaw::transportation, in, t);
  EXPECT_TRUE(dc.evaluate(AssistanceLaw::transportation, forces(in.human_force_n, t.force_n)));
  EXPECT_NEAR(dc.interactive_force().z(), 18.0, 1e-12);
  in.human_force_n = {0.0, 0.0, 19.7};
  laws.compute(AssistanceLaw::transportation, in, t);
  EXPECT_FALSE(dc.evaluate(AssistanceLaw::transportation, forces(in.human_force_n, t.force_n)));
  // Exactly at DT counts (≥); x and y are not evaluated under CT.
  EXPECT_TRUE(dc.evaluate(AssistanceLaw::transportation, forces({0, 0, 17.8}, {0, 0, -20})));
  EXPECT_FALSE(dc.evaluate(AssistanceLaw::transportation, forces({0, 0, 17.79}, {0, 0, -20})));
  EXPECT_FALSE(dc.evaluate(AssistanceLaw::transportation, forces({100, -100, 0}, {-200, 200, 0})));
}

TEST(AgreementCriterion, PositioningAndStaticFrictionUseThePositioningThreshold) {
  AgreementCriterion dc(config::AgreementParameters{}, kH);
  for (const auto law : {AssistanceLaw::positioning, AssistanceLaw::static_friction}) {
    EXPECT_TRUE(dc.evaluate(law, forces({0, 0, -19.8}, {0, 0, 30})));
    EXPECT_FALSE(dc.evaluate(law, forces({0, 0, -19.0}, {0, 0, 30})));  // would trip CT
    EXPECT_FALSE(dc.evaluate(law, forces({30, 0, 0}, {-30, 0, 0})));    // x not evaluated
  }
  EXPECT_TRUE(dc.evaluate(AssistanceLaw::transportation, forces({0, 0, -19.0}, {0, 0, 30})));
}

TEST(AgreementCriterion, NoneAndDisabledNeverDisagree) {
  AgreementCriterion dc(config::AgreementParameters{}, kH);
  EXPECT_FALSE(dc.evaluate(AssistanceLaw::none, forces({0, 0, 100}, {0, 0, -100})));
  config::AgreementParameters off;
  off.enabled = false;
  AgreementCriterion disabled(off, kH);
  EXPECT_FALSE(disabled.evaluate(AssistanceLaw::transportation, forces({0, 0, 100}, {0, 0, -100})));
  EXPECT_EQ(disabled.interactive_force().z(), 100.0);  // still computed for telemetry
}

TEST(AgreementCriterion, ConfiguredAxesAndThresholdsAreUsed) {
  config::AgreementParameters p;
  p.transportation = {{true, false, false}, 5.0};
  AgreementCriterion dc(p, kH);
  EXPECT_TRUE(dc.evaluate(AssistanceLaw::transportation, forces({6, 0, 0}, {-10, 0, 0})));
  EXPECT_FALSE(dc.evaluate(AssistanceLaw::transportation, forces({0, 0, 60}, {0, 0, -100})));
}

TEST(AgreementInteractiveAcceleration, DerivativeLowPassedAtEightHertz) {
  InteractiveAcceleration a(8.0, kH);
  const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * 8.0 * kH);
  EXPECT_NEAR(a.alpha(), alpha, 1e-15);
  // Human commands +0.2 m/s, the assistance a velocity ramping the other way at 2 m/s²:
  // |v_h| > |v_a| → ẋ_i = −v_a = 2t, so ẍ_i = 2 m/s², seen through the first-order filter.
  const Eigen::Vector3d vh(0.2, 0.0, 0.0);
  EXPECT_EQ(a.update(vh, Eigen::Vector3d::Zero()).x(), 0.0);  // primes the difference
  for (int n = 1; n <= 50; ++n) {
    const Eigen::Vector3d va(-2.0 * n * kH, 0.0, 0.0);
    const double y = a.update(vh, va).x();
    ASSERT_NEAR(y, 2.0 * (1.0 - std::pow(1.0 - alpha, n)), 1e-9) << n;
  }
  EXPECT_EQ(a.filtered().y(), 0.0);
}

TEST(AgreementCriterion, CarryingUsesTheFilteredInteractiveAcceleration) {
  AgreementCriterion dc(config::AgreementParameters{}, kH);
  const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * 8.0 * kH);
  // First sample n with 2(1 − (1 − α)^n) ≥ 1.2.
  const int expected = static_cast<int>(std::ceil(std::log(0.4) / std::log(1.0 - alpha)));
  AgreementSignals s;
  s.human_velocity_m_per_s = {0.0, 0.0, -0.3};
  (void)dc.evaluate(AssistanceLaw::carrying, s);
  int first = -1;
  for (int n = 1; n <= 200 && first < 0; ++n) {
    s.assistance_velocity_m_per_s = {0.0, 0.0, 2.0 * n * kH};
    // Large interactive forces do not matter under CA.
    s.human_force_n = {0, 0, 100};
    s.assistance_force_n = {0, 0, -100};
    if (dc.evaluate(AssistanceLaw::carrying, s)) first = n;
  }
  EXPECT_EQ(first, expected);
  // A gentler ramp (1 m/s²) stays below DT = 1.2 forever; CT ignores accelerations.
  AgreementCriterion gentle(config::AgreementParameters{}, kH);
  s.human_force_n.setZero();
  s.assistance_force_n.setZero();
  for (int n = 0; n <= 2000; ++n) {
    s.assistance_velocity_m_per_s = {0.0, 0.0, 1.0 * n * kH};
    ASSERT_FALSE(gentle.evaluate(AssistanceLaw::carrying, s));
  }
  AgreementCriterion ct(config::AgreementParameters{}, kH);
  for (int n = 0; n <= 50; ++n) {  // |v_a| stays below |v_h| = 0.3
    s.assistance_velocity_m_per_s = {0.0, 0.0, 5.0 * n * kH};
    ASSERT_FALSE(ct.evaluate(AssistanceLaw::transportation, s));
  }
  EXPECT_GT(std::abs(ct.interactive_acceleration().z()), 1.2);  // filtered all along
}

TEST(AgreementCriterion, NonFiniteSignalsNeverDisagreeAndKeepTheFilter) {
  AgreementCriterion dc(config::AgreementParameters{}, kH);
  AgreementSignals s;
  s.human_velocity_m_per_s = {0.2, 0.0, 0.0};
  for (int n = 0; n <= 10; ++n) {
    s.assistance_velocity_m_per_s = {-2.0 * n * kH, 0.0, 0.0};
    ASSERT_FALSE(dc.evaluate(AssistanceLaw::carrying, s));
  }
  const double before = dc.interactive_acceleration().x();
  ASSERT_GT(before, 0.5);  // 2(1 − (1 − α)^10) ≈ 0.79, below DT = 1.2
  // A NaN sample (e.g. a corrupt sensor frame that slipped through) cannot trip DC, and the
  // low-pass keeps its state instead of being poisoned for ever.
  s.assistance_velocity_m_per_s.x() = NAN;
  s.human_force_n = {0.0, 0.0, NAN};
  s.assistance_force_n = {0.0, 0.0, -30.0};
  EXPECT_FALSE(dc.evaluate(AssistanceLaw::carrying, s));
  EXPECT_FALSE(dc.evaluate(AssistanceLaw::transportation, s));
  EXPECT_EQ(dc.interactive_acceleration().x(), before);
  s.assistance_velocity_m_per_s.x() = -2.0 * 11 * kH;
  (void)dc.evaluate(AssistanceLaw::carrying, s);
  EXPECT_TRUE(std::isfinite(dc.interactive_acceleration().x()));
}

// --- correction state machine ----------------------------------------------------------------

struct Cycle {
  Task first, second;
  bool dc;
};

std::vector<Task> run(CorrectionStateMachine& sm, const std::vector<Cycle>& script) {
  std::vector<Task> out;
  out.reserve(script.size());
  for (const auto& c : script) out.push_back(sm.step({c.first, c.second}, c.dc));
  return out;
}

void append(std::vector<Cycle>& script, int n, Cycle c) {
  for (int i = 0; i < n; ++i) script.push_back(c);
}

TEST(AgreementCorrection, FigureFiveExample) {
  // AGR §2.4 / Fig. 5: the operator positions (T3). A new symbol makes T(1) = T4 (carrying);
  // the carrying assistance raises the interactive accelerations → rising edge of DC → the
  // runner-up T3 is output; the operator adapts and DC drops; later T(1) changes back → NORMAL.
  CorrectionStateMachine sm(config::AgreementParameters{}, kH);
  EXPECT_EQ(sm.timer_cycles(), 100);
  std::vector<Cycle> s;
  append(s, 10, {Task::positioning, Task::transportation, false});  // 0..9 normal, T3
  append(s, 5, {Task::carrying, Task::positioning, false});         // 10..14 wrong T4 active
  append(s, 30, {Task::carrying, Task::positioning, true});         // 15..44 DC = 1
  append(s, 200, {Task::carrying, Task::positioning, false});       // 45..244 adapted, DC = 0
  append(s, 10, {Task::positioning, Task::carrying, false});        // 245.. T(1) back to T3
  const auto out = run(sm, s);
  for (std::size_t k = 0; k < 10; ++k) EXPECT_EQ(out[k], Task::positioning) << k;
  for (std::size_t k = 10; k < 15; ++k) EXPECT_EQ(out[k], Task::carrying) << k;
  // From the rising edge on: T(2) at entry, also after the timer ran out with DC = 0.
  for (std::size_t k = 15; k < 245; ++k) EXPECT_EQ(out[k], Task::positioning) << k;
  EXPECT_EQ(out[245], Task::positioning);  // current T(1) ≠ T(1) at entry → NORMAL, T(1)
  EXPECT_EQ(sm.mode(), CorrectionStateMachine::Mode::normal);
}

TEST(AgreementCorrection, TimerExpiryWithDcStillOneReturnsToNormal) {
  CorrectionStateMachine sm(config::AgreementParameters{}, kH);
  std::vector<Cycle> s;
  append(s, 3, {Task::transportation, Task::carrying, false});
  append(s, 300, {Task::transportation, Task::carrying, true});  // edge at 3, DC never drops
  append(s, 5, {Task::transportation, Task::carrying, false});
  append(s, 5, {Task::transportation, Task::carrying, true});  // a new edge at 308
  const auto out = run(sm, s);
  for (std::size_t k = 3; k < 103; ++k) EXPECT_EQ(out[k], Task::carrying) << k;  // T(2), 100 ms
  // 100 cycles after entry the timer has expired with DC still 1: wrongly triggered → NORMAL,
  // and the lasting DC = 1 is no new rising edge.
  for (std::size_t k = 103; k < 308; ++k) EXPECT_EQ(out[k], Task::transportation) << k;
  EXPECT_EQ(out[308], Task::carrying);  // re-entry only on a new rising edge
  EXPECT_EQ(sm.mode(), CorrectionStateMachine::Mode::correction);
}

TEST(AgreementCorrection, FirstRankChangingDuringCorrectionEndsIt) {
  CorrectionStateMachine sm(config::AgreementParameters{}, kH);
  std::vector<Cycle> s;
  append(s, 2, {Task::carrying, Task::transportation, false});
  append(s, 20, {Task::carrying, Task::transportation, true});    // edge at 2
  append(s, 1, {Task::positioning, Task::transportation, true});  // 22: T(1) changed
  append(s, 3, {Task::positioning, Task::transportation, true});  // DC stays 1: no re-entry
  const auto out = run(sm, s);
  EXPECT_EQ(out[1], Task::carrying);
  for (std::size_t k = 2; k < 22; ++k) EXPECT_EQ(out[k], Task::transportation) << k;
  // The new T(1) goes out at once; the ranking's new T(2) does not matter.
  for (std::size_t k = 22; k < 26; ++k) EXPECT_EQ(out[k], Task::positioning) << k;
}

TEST(AgreementCorrection, SecondRankIsTheOneAtEntry) {
  CorrectionStateMachine sm(config::AgreementParameters{}, kH);
  EXPECT_EQ(sm.step({Task::carrying, Task::positioning}, true), Task::positioning);
  // The runner-up changes while T(1) stays: the output keeps T(2) at entry.
  EXPECT_EQ(sm.step({Task::carrying, Task::transportation}, false), Task::positioning);
  EXPECT_EQ(sm.step({Task::carrying, Task::transportation}, true), Task::positioning);
}

TEST(AgreementCorrection, DisabledPassesTheClassificationThrough) {
  config::AgreementParameters p;
  p.enabled = false;
  CorrectionStateMachine sm(p, kH);
  EXPECT_EQ(sm.step({Task::carrying, Task::positioning}, true), Task::carrying);
  EXPECT_EQ(sm.mode(), CorrectionStateMachine::Mode::normal);
}

TEST(AgreementCorrection, TimerIsRoundedToWholeCycles) {
  config::AgreementParameters p;
  p.adaptation_timer_s = 0.0104;
  EXPECT_EQ(CorrectionStateMachine(p, kH).timer_cycles(), 10);
  p.adaptation_timer_s = 1e-5;
  EXPECT_EQ(CorrectionStateMachine(p, kH).timer_cycles(), 1);
}

TEST(AgreementRealTime, CriterionAndCorrectionAreAllocationFree) {
  AgreementCriterion dc(config::AgreementParameters{}, kH);
  CorrectionStateMachine sm(config::AgreementParameters{}, kH);
  AgreementSignals s;
  Eigen::internal::set_is_malloc_allowed(false);
  std::size_t count = 0;
  {
    test::AllocationCounter counter;
    for (int k = 0; k < 500; ++k) {
      s.human_force_n = {0.0, 0.0, (k % 50 < 25) ? 30.0 : 1.0};
      s.assistance_force_n = -0.9 * s.human_force_n;
      s.assistance_velocity_m_per_s = {0.001 * k, 0.0, 0.0};
      const auto law = static_cast<AssistanceLaw>(k % config::kAssistanceLawCount);
      (void)sm.step({Task::transportation, Task::positioning}, dc.evaluate(law, s));
      (void)interactive_force(1.0, -2.0);
    }
    dc.reset();
    sm.reset();
    count = counter.count();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(count, 0u);
}

}  // namespace
}  // namespace teleassist::rt_core
