// Admittance control [DESIGN §3.2]: the translational discretisation is exact at every sample,
// stable for extreme parameters, the rotational mass-spring-damper settles as its discrete
// eigenvalues predict, and every step allocates nothing.
#define EIGEN_RUNTIME_NO_MALLOC
#include "teleassist/rt_core/admittance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "alloc_counter.hpp"

namespace teleassist::rt_core {
namespace {

constexpr double kH = 0.001;

// Analytic solution of M v̇ + D v = f from (x0, v0), in long double so that the reference has
// digits to spare where its closed form cancels (small D).
struct Analytic {
  long double m, d, f, x0, v0;
  [[nodiscard]] double v(double t) const {
    if (d == 0.0L) return static_cast<double>(v0 + f / m * t);
    const long double vinf = f / d;
    return static_cast<double>(vinf + (v0 - vinf) * std::exp(-d / m * t));
  }
  [[nodiscard]] double x(double t) const {
    if (d == 0.0L) return static_cast<double>(x0 + v0 * t + 0.5L * f / m * t * t);
    const long double vinf = f / d;
    const long double tau = m / d;
    return static_cast<double>(x0 + vinf * t + (v0 - vinf) * tau * -std::expm1(-t / tau));
  }
};

TEST(AdmittanceTranslational, StepResponseHasSteadyVelocityAndTimeConstant) {
  TranslationalAdmittance a(kH);
  const Eigen::Vector3d f(10.0, -7.0, 3.5);
  const Eigen::Vector3d m = Eigen::Vector3d::Constant(12.0);
  const Eigen::Vector3d d = Eigen::Vector3d::Constant(70.0);
  const double tau = 12.0 / 70.0;
  int crossing = -1;
  for (int k = 1; k <= 5000; ++k) {
    ASSERT_TRUE(a.step(f, m, d));
    if (crossing < 0 && a.velocity().x() >= (1.0 - std::exp(-1.0)) * 10.0 / 70.0) crossing = k;
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.velocity()[i], f[i] / 70.0, 1e-3 * std::abs(f[i] / 70.0));
  }
  // 63.2 % of the final velocity is reached at t = M/D (within one sample).
  EXPECT_NEAR(crossing * kH, tau, kH);
}

TEST(AdmittanceTranslational, ExactAtEverySampleAgainstTheAnalyticSolution) {
  struct Case {
    double m, d, f, v0;
  };
  for (const Case c :
       {Case{12.0, 70.0, 10.0, 0.0}, Case{10.0, 20.0, -4.0, 0.3}, Case{2.0, 0.0, 1.5, -0.1},
        Case{12.0, 1e-3, 5.0, 0.0}, Case{0.5, 400.0, 20.0, 1.0}}) {
    SCOPED_TRACE(testing::Message() << "M=" << c.m << " D=" << c.d);
    TranslationalAdmittance a(kH);
    a.reset(Eigen::Vector3d::Constant(0.25), Eigen::Vector3d::Constant(c.v0));
    const Analytic truth{c.m, c.d, c.f, 0.25L, c.v0};
    for (int k = 1; k <= 3000; ++k) {
      ASSERT_TRUE(a.step(Eigen::Vector3d::Constant(c.f), Eigen::Vector3d::Constant(c.m),
                         Eigen::Vector3d::Constant(c.d)));
      const double t = k * kH;
      ASSERT_NEAR(a.velocity().x(), truth.v(t), 1e-12 * (1.0 + std::abs(truth.v(t))));
      ASSERT_NEAR(a.position().x(), truth.x(t), 1e-11 * (1.0 + std::abs(truth.x(t))));
    }
  }
}

TEST(AdmittanceTranslational, PureMassLimitIsContinuousInDamping) {
  const auto a0 = MassDamperStep::compute(12.0, 0.0, kH);
  const auto a1 = MassDamperStep::compute(12.0, 1e-8, kH);
  EXPECT_EQ(a0.a, 1.0);
  EXPECT_DOUBLE_EQ(a0.g1, kH / 12.0);
  EXPECT_DOUBLE_EQ(a0.c1, kH);
  EXPECT_DOUBLE_EQ(a0.c2, kH * kH / 24.0);
  EXPECT_NEAR(a1.g1, a0.g1, 1e-15);
  EXPECT_NEAR(a1.c2, a0.c2, 1e-18);
  // Both sides of the series/closed-form switch (|z| = 1e-3) agree.
  const auto below = MassDamperStep::compute(1.0, 0.999, 1e-3);
  const auto above = MassDamperStep::compute(1.0, 1.001, 1e-3);
  EXPECT_NEAR(below.c2, above.c2, 1e-12);
  EXPECT_NEAR(below.g1, above.g1, 1e-9);
}

TEST(AdmittanceTranslational, StableForExtremeAcceptedParameters) {
  // hD/M from 0 to 1e12: the free response never grows, the forced one converges to f/D.
  for (const auto& [m, d] : {std::pair{1e-6, 1e6}, std::pair{1e-3, 1e9}, std::pair{1e6, 0.0},
                             std::pair{1e-9, 0.0}, std::pair{100.0, 1e-300}}) {
    SCOPED_TRACE(testing::Message() << "M=" << m << " D=" << d);
    TranslationalAdmittance a(kH);
    a.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(1.0));
    double previous = 1.0;
    for (int k = 0; k < 1000; ++k) {
      ASSERT_TRUE(a.step(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(m),
                         Eigen::Vector3d::Constant(d)));
      ASSERT_TRUE(a.position().allFinite());
      ASSERT_LE(std::abs(a.velocity().x()), previous);
      previous = std::abs(a.velocity().x());
    }
    if (d > 1.0) {
      for (int k = 0; k < 10; ++k) {
        (void)a.step(Eigen::Vector3d::Constant(3.0), Eigen::Vector3d::Constant(m),
                     Eigen::Vector3d::Constant(d));
      }
      EXPECT_NEAR(a.velocity().x(), 3.0 / d, 1e-9 * 3.0 / d);
    }
  }
}

TEST(AdmittanceTranslational, ParametersChangingEveryCycleUseTheirOwnCoefficients) {
  TranslationalAdmittance a(kH);
  double x = 0.0;
  double v = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double m = (k % 2 == 0) ? 12.0 : 10.0 + 0.01 * k;
    const double d = (k % 3 == 0) ? 70.0 : 20.0;
    ASSERT_TRUE(a.step(Eigen::Vector3d::Constant(5.0), Eigen::Vector3d::Constant(m),
                       Eigen::Vector3d::Constant(d)));
    const auto c = MassDamperStep::compute(m, d, kH);
    x += c.c1 * v + c.c2 * 5.0;
    v = c.a * v + c.g1 * 5.0;
    ASSERT_DOUBLE_EQ(a.position().y(), x);
    ASSERT_DOUBLE_EQ(a.velocity().z(), v);
  }
}

TEST(AdmittanceTranslational, RejectsInvalidInputsAndKeepsItsState) {
  TranslationalAdmittance a(kH);
  a.reset(Eigen::Vector3d(1.0, 2.0, 3.0), Eigen::Vector3d(0.1, 0.2, 0.3));
  const Eigen::Vector3d m = Eigen::Vector3d::Constant(12.0);
  const Eigen::Vector3d d = Eigen::Vector3d::Constant(70.0);
  EXPECT_FALSE(a.step(Eigen::Vector3d(NAN, 0, 0), m, d));
  EXPECT_FALSE(a.step(Eigen::Vector3d(INFINITY, 0, 0), m, d));
  EXPECT_FALSE(a.step(Eigen::Vector3d::Zero(), Eigen::Vector3d(12.0, 0.0, 12.0), d));
  EXPECT_FALSE(a.step(Eigen::Vector3d::Zero(), m, Eigen::Vector3d(70.0, -1.0, 70.0)));
  EXPECT_EQ(a.position(), Eigen::Vector3d(1.0, 2.0, 3.0));
  EXPECT_EQ(a.velocity(), Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_TRUE(a.step(Eigen::Vector3d::Zero(), m, d));
}

// --- rotation --------------------------------------------------------------------------------

config::RotationalAdmittanceParameters thms_rotation() {
  return {};  // M_o = 0.02, D_o = 4, K_o = 40 (THMS §V-B)
}

// Linearised discrete model of the implicit step: backward Euler of M θ̈ + D θ̇ + K θ = 0.
std::pair<double, double> predicted_error(double m, double d, double k, double theta0, int steps) {
  const double s = m + kH * d + kH * kH * k;
  double theta = theta0;
  double omega = 0.0;
  for (int i = 0; i < steps; ++i) {
    omega = (m * omega - kH * k * theta) / s;
    theta += kH * omega;
  }
  return {theta, omega};
}

TEST(AdmittanceRotational, ErrorDecaysAsTheDiscreteEigenvaluesPredict) {
  const auto p = thms_rotation();
  RotationalAdmittance r(p, kH);
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  const double theta0 = 0.01;
  r.reset(Eigen::Quaterniond::Identity(), Eigen::Quaterniond(Eigen::AngleAxisd(theta0, axis)));
  for (int k = 1; k <= 1000; ++k) {
    ASSERT_TRUE(r.step(Eigen::Vector3d::Zero()));
    if (k % 50 == 0) {
      const auto [theta, omega] =
          predicted_error(p.mass_kgm2, p.damping_nms_per_rad, p.stiffness_nm_per_rad, theta0, k);
      const Eigen::Vector3d e = r.orientation_error();
      // Small angle: the quaternion spring K sin θ differs from K θ by θ²/6 ≈ 2e-5 relative.
      ASSERT_NEAR(e.dot(axis), theta, 1e-4 * theta0) << k;
      ASSERT_NEAR((e - e.dot(axis) * axis).norm(), 0.0, 1e-12);  // stays on its axis
      ASSERT_NEAR(r.angular_velocity().dot(axis), omega, 1e-3 * std::abs(omega) + 1e-12);
    }
  }
  // The slow continuous pole is −10.56 1/s: after 1 s the error is e^{−10.56} ≈ 2.6e-5 of θ0 (the
  // backward-Euler pole 1/(1 + 0.01056) per step gives ≈ 2.8e-5).
  const double slow =
      (-p.damping_nms_per_rad + std::sqrt(p.damping_nms_per_rad * p.damping_nms_per_rad -
                                          4.0 * p.mass_kgm2 * p.stiffness_nm_per_rad)) /
      (2.0 * p.mass_kgm2);
  EXPECT_NEAR(slow, -10.557, 1e-3);
  EXPECT_LT(r.orientation_error().norm(), 4e-5 * theta0);
  EXPECT_GT(r.orientation_error().norm(), 1e-5 * theta0);
}

TEST(AdmittanceRotational, LargeErrorSettlesWithoutDrift) {
  RotationalAdmittance r(thms_rotation(), kH);
  const Eigen::Quaterniond reference(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()));
  r.reset(reference,
          Eigen::Quaterniond(Eigen::AngleAxisd(2.5, Eigen::Vector3d(0, 1, 1).normalized())) *
              reference);
  for (int k = 0; k < 3000; ++k) ASSERT_TRUE(r.step(Eigen::Vector3d::Zero()));
  EXPECT_LT(r.orientation_error().norm(), 1e-9);
  // Held at the reference: no drift over 100 s, the quaternion stays a unit quaternion.
  for (int k = 0; k < 100000; ++k) (void)r.step(Eigen::Vector3d::Zero());
  EXPECT_LT(r.orientation_error().norm(), 1e-12);
  EXPECT_NEAR(r.orientation().norm(), 1.0, 1e-12);
}

TEST(AdmittanceRotational, ConstantTorqueGivesTheStaticDeflection) {
  RotationalAdmittance r(thms_rotation(), kH);
  const Eigen::Vector3d torque(0.0, 0.0, 8.0);  // K sin θ = τ → θ = asin(0.2)
  for (int k = 0; k < 5000; ++k) ASSERT_TRUE(r.step(torque));
  EXPECT_NEAR(r.orientation_error().z(), std::asin(0.2), 1e-9);
  EXPECT_NEAR(r.angular_velocity().norm(), 0.0, 1e-9);
  EXPECT_FALSE(r.step(Eigen::Vector3d(0, NAN, 0)));
  EXPECT_NEAR(r.orientation_error().z(), std::asin(0.2), 1e-9);
}

TEST(AdmittanceRotational, StableForExtremeAcceptedParameters) {
  // Undamped and very stiff (h²K/M = 100, continuous poles ±i 316 1/s): backward Euler decays.
  for (const auto& p : {config::RotationalAdmittanceParameters{1e-4, 0.0, 1e4},
                        config::RotationalAdmittanceParameters{1e-6, 1e3, 1e-3},
                        config::RotationalAdmittanceParameters{10.0, 0.0, 1e-6}}) {
    RotationalAdmittance r(p, kH);
    r.reset(Eigen::Quaterniond::Identity(),
            Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())));
    double previous = r.orientation_error().norm() + 1e-15;
    for (int k = 0; k < 2000; ++k) {
      ASSERT_TRUE(r.step(Eigen::Vector3d::Zero()));
      ASSERT_LE(r.orientation_error().norm(), 0.3 + 1e-12);
    }
    EXPECT_LE(r.orientation_error().norm(), previous);
    EXPECT_TRUE(r.orientation().coeffs().allFinite());
  }
}

// --- bilateral -------------------------------------------------------------------------------

TEST(AdmittanceBilateral, SlaveVelocityAssistanceAndNominalReference) {
  BilateralAdmittance b(config::AdmittanceParameters{}, kH);
  b.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.1, 0.0, 0.0));
  AssistanceTerms t;
  t.master_added_mass_kg.setConstant(-2.0);
  t.slave_added_mass_kg.setConstant(-2.0);
  t.master_added_damping_ns_per_m.setConstant(-50.0);
  t.slave_added_damping_ns_per_m.setConstant(-50.0);
  t.slave_velocity_scale.setConstant(1.5);
  const Eigen::Vector3d fh(4.0, 0.0, -2.0);
  const Eigen::Vector3d fe(0.0, 0.0, -1.0);
  for (int k = 0; k < 10000; ++k) ASSERT_TRUE(b.step(fh, fe, t));
  // CA "by": D = 70 − 50 = 20 Ns/m on both devices; the commanded slave velocity is × 1.5.
  EXPECT_NEAR(b.master().velocity().x(), 4.0 / 20.0, 1e-9);
  EXPECT_NEAR(b.slave_command_velocity().x(), 1.5 * 4.0 / 20.0, 1e-9);
  EXPECT_NEAR(b.slave_command_velocity().z(), 1.5 * -1.0 / 20.0, 1e-9);
  EXPECT_NEAR(b.slave_assistance_velocity().x(), 0.5 * 4.0 / 20.0, 1e-9);
  // ∫ ẋ_sa = 0.5 × the admittance displacement.
  const Eigen::Vector3d moved = b.slave().position() - Eigen::Vector3d(0.1, 0.0, 0.0);
  EXPECT_NEAR((b.slave_command_position() - b.slave().position() - 0.5 * moved).norm(), 0.0, 1e-12);
  // Nominal reference: f_h − f_e through M_n = 12, D_n = 70.
  EXPECT_NEAR(b.human_commanded_velocity().x(), 4.0 / 70.0, 1e-9);
  EXPECT_NEAR(b.assistance_velocity().x(), 0.3 - 4.0 / 70.0, 1e-9);
  // An invalid blend (effective mass ≤ 0) or input is refused and changes nothing.
  const Eigen::Vector3d before = b.master().position();
  t.slave_added_mass_kg.x() = -12.0;
  EXPECT_FALSE(b.step(fh, fe, t));
  t.slave_added_mass_kg.x() = -2.0;
  EXPECT_FALSE(b.step(Eigen::Vector3d(NAN, 0, 0), fe, t));
  EXPECT_EQ(b.master().position(), before);
}

// Command shaping (docs/control.md): the commanded speeds of master and slave (with ẋ_sa) stay
// at or below max_speed and grow by at most max_rate·h per step — also when CA's ×1.5 velocity
// scaling switches in at once under a push — while braking is never held back.
TEST(AdmittanceBilateral, ShapingBoundsTheCommandedSpeedAndItsGrowthButNotBraking) {
  // Unshaped (the default), a 140 N push drives the commanded speed past the supervisor's 1 m/s.
  BilateralAdmittance unshaped(config::AdmittanceParameters{}, kH);
  unshaped.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  for (int k = 0; k < 500; ++k) {
    ASSERT_TRUE(unshaped.step(Eigen::Vector3d(140.0, 0, 0), Eigen::Vector3d::Zero(), {}));
  }
  EXPECT_GT(unshaped.slave_command_velocity().norm(), 1.0);
  EXPECT_EQ(unshaped.shaped_cycles(), 0U);

  BilateralAdmittance b(config::AdmittanceParameters{}, kH, CommandShaping{0.6, 3.0});
  b.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  AssistanceTerms t;
  const Eigen::Vector3d push(140.0, 0.0, 0.0);  // unshaped: 2 m/s terminal, 11.7 m/s² at first
  double master_before = 0.0;
  double slave_before = 0.0;
  const auto check_step = [&](const Eigen::Vector3d& f) {
    ASSERT_TRUE(b.step(f, Eigen::Vector3d::Zero(), t));
    const double master = b.master().velocity().norm();
    const double slave = b.slave_command_velocity().norm();
    EXPECT_LE(master, 0.6 + 1e-12);
    EXPECT_LE(slave, 0.6 + 1e-12);
    EXPECT_LE(master - master_before, 3.0 * kH + 1e-12);
    EXPECT_LE(slave - slave_before, 3.0 * kH + 1e-12);
    master_before = master;
    slave_before = slave;
  };
  for (int k = 0; k < 100; ++k) check_step(Eigen::Vector3d(10.0, 0.0, 0.0));  // gentle: 0.14 m/s
  EXPECT_EQ(b.shaped_cycles(), 0U);  // a gentle push is not touched
  // CA switches in at once: the commanded slave speed would jump by half.
  t.slave_velocity_scale.setConstant(1.5);
  check_step(Eigen::Vector3d(10.0, 0.0, 0.0));
  EXPECT_GT(b.shaped_cycles(), 0U);
  for (int k = 0; k < 1000; ++k) check_step(push);
  EXPECT_NEAR(b.slave_command_velocity().x(), 0.6, 1e-9);
  // The slave position follows the shaped velocity (the command stays consistent).
  const Eigen::Vector3d x0 = b.slave_command_position();
  check_step(push);
  EXPECT_NEAR((b.slave_command_position() - x0).x(), 0.6 * kH, 1e-9);
  // Braking: a hard pull stops the slave faster than max_rate would let it speed up.
  ASSERT_TRUE(b.step(-push, Eigen::Vector3d::Zero(), t));
  EXPECT_LT(b.master().velocity().norm(), 0.6 - 3.0 * kH);
}

TEST(AdmittanceBilateral, ContactShapingStopsTheApproachBeforeTheHardForceLimit) {
  // f_e is the force the slave exerts on the environment (+x: a wall ahead). Soft limit 80 N,
  // firm 140 N: between them the speed commanded into the contact falls linearly to zero.
  CommandShaping shaping{0.6, 3.0};
  shaping.contact_soft_force_n = 80.0;
  shaping.contact_firm_force_n = 140.0;
  BilateralAdmittance b(config::AdmittanceParameters{}, kH, shaping);
  b.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  AssistanceTerms t;
  t.slave_velocity_scale.setConstant(1.5);  // CA: the slave's command is what must stop
  const Eigen::Vector3d push(60.0, 20.0, 0.0);
  for (int k = 0; k < 400; ++k) ASSERT_TRUE(b.step(push, Eigen::Vector3d::Zero(), t));
  const double free_speed_x = b.slave_command_velocity().x();
  ASSERT_GT(free_speed_x, 0.3);
  // A light contact (below the soft limit) is not touched.
  const Eigen::Vector3d light(50.0, 0.0, 0.0);
  ASSERT_TRUE(b.step(push, light, t));
  EXPECT_GT(b.slave_command_velocity().x(), 0.9 * free_speed_x);
  // Half way between soft and firm: at most half the speed limit into the contact, the master
  // alike (the operator feels the contact), the sideways motion untouched.
  const Eigen::Vector3d half(110.0, 0.0, 0.0);
  const double side_before = b.slave_command_velocity().y();
  ASSERT_TRUE(b.step(push + half, half, t));
  EXPECT_LE(b.slave_command_velocity().x(), 0.3 + 1e-12);
  EXPECT_LE(b.master().velocity().x(), 0.3 + 1e-12);
  EXPECT_LE(b.nominal().velocity().x(), 0.3 + 1e-12);
  EXPECT_GT(b.slave_command_velocity().y(), 0.9 * side_before);
  // At the firm limit nothing more is commanded into the contact, whatever the push.
  const Eigen::Vector3d firm(150.0, 0.0, 0.0);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d x0 = b.slave_command_position();
    const double v0 = b.slave_command_velocity().x();
    ASSERT_TRUE(b.step(push + 3.0 * firm, firm, t));
    EXPECT_LE(b.slave_command_velocity().x(), 1e-12);
    EXPECT_LE(b.master().velocity().x(), 1e-12);
    // The position follows the shaped velocity (trapezoid from the last cycle's).
    EXPECT_LE((b.slave_command_position() - x0).x(), 0.5 * kH * std::max(v0, 0.0) + 1e-12);
  }
  // Moving out of the contact is never held back.
  ASSERT_TRUE(b.step(-push, firm, t));
  EXPECT_LT(b.slave_command_velocity().x(), 0.0);
  EXPECT_GT(b.shaped_cycles(), 0U);
}

// Break-away detection (docs/control.md "Break-away") with the shipped derivation's numbers:
// 30 N released faster than a 50 ms low-pass follows, 0.1 m/s for 0.2 s, a 0.2 s ramp to 0.3.
CommandShaping break_away_shaping() {
  CommandShaping s{0.3, 3.0};
  s.release_force_n = 30.0;
  s.release_time_constant_s = 0.05;
  s.release_speed_m_per_s = 0.1;
  s.release_hold_s = 0.2;
  s.release_ramp_s = 0.2;
  return s;
}

TEST(BreakAwayHold, AQuickUnloadingHoldsAlongTheReleasedForceThenRampsBack) {
  BreakAwayHold off(CommandShaping{0.3, 3.0}, kH);  // no release configured: never holds
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(off.step(Eigen::Vector3d(k < 50 ? 100.0 : 0.0, 0.0, 0.0)), 0.3);
  }
  EXPECT_FALSE(off.holding());

  BreakAwayHold hold(break_away_shaping(), kH);
  // A drive pressed with 50 N in +x while carrying its 14.7 N weight (−z): nothing held.
  const Eigen::Vector3d pressed(50.0, 0.0, -14.7);
  const Eigen::Vector3d carried(0.0, 0.0, -14.7);
  for (int k = 0; k < 500; ++k) EXPECT_EQ(hold.step(pressed), 0.3);
  EXPECT_FALSE(hold.holding());
  // The edge gives way within 3 ms: the hold latches along +x (the released force, not f_e).
  int cycles = 0;
  for (int k = 1; k <= 3; ++k) {
    (void)hold.step(carried + (1.0 - k / 3.0) * (pressed - carried));
    ++cycles;
  }
  ASSERT_TRUE(hold.holding());
  EXPECT_EQ(hold.releases(), 1U);
  EXPECT_NEAR(hold.direction().x(), 1.0, 1e-12);
  // While the low-pass still sees ≥ 30 N released (≈ 26 ms for a 50 N drop at τ = 50 ms) the
  // hold restarts; then it lasts 0.2 s, ramps over 0.2 s without a step and ends.
  double allowed = 0.1;
  int held = 0;
  while (hold.holding() && cycles < 1000) {
    const double before = allowed;
    allowed = hold.step(carried);
    ++cycles;
    if (allowed == 0.1) ++held;
    EXPECT_GE(allowed, before - 1e-15);
    EXPECT_LE(allowed - before, 0.5 * std::numbers::pi * 0.2 * kH / 0.2 + 1e-12);
  }
  EXPECT_EQ(allowed, 0.3);
  EXPECT_GT(held, 200);  // the restarts plus the 0.2 s hold
  EXPECT_LT(held, 240);
  EXPECT_EQ(hold.releases(), 1U);
  // A non-finite force is ignored; reset forgets the contact (no release from the old value).
  (void)hold.step(Eigen::Vector3d::Constant(std::nan("")));
  EXPECT_FALSE(hold.holding());
  for (int k = 0; k < 500; ++k) (void)hold.step(pressed);
  hold.reset();
  EXPECT_EQ(hold.step(carried), 0.3);
  EXPECT_FALSE(hold.holding());
}

TEST(BreakAwayHold, AnImpactOrASlowUnloadingIsNoBreakAway) {
  BreakAwayHold hold(break_away_shaping(), kH);
  // An impact: the force rises by 150 N within 3 ms (released force points away from the
  // contact, |f_e| grows): the contact shaping's business, not a release.
  for (int k = 0; k < 100; ++k) (void)hold.step(Eigen::Vector3d::Zero());
  for (int k = 1; k <= 3; ++k) (void)hold.step(Eigen::Vector3d(50.0 * k, 0.0, 0.0));
  EXPECT_FALSE(hold.holding());
  // The same contact unloading over 1 s (150 N/s: the low-pass lags 7.5 N): no release.
  for (int k = 0; k < 200; ++k) (void)hold.step(Eigen::Vector3d(150.0, 0.0, 0.0));
  for (int k = 1; k <= 1000; ++k) {
    (void)hold.step(Eigen::Vector3d(150.0 * (1.0 - k / 1000.0), 0.0, 0.0));
  }
  EXPECT_FALSE(hold.holding());
  EXPECT_EQ(hold.releases(), 0U);
  // A rebound after the impact (150 N falling to 60 N within 5 ms) is one: the speed back into
  // the face is held.
  for (int k = 0; k < 200; ++k) (void)hold.step(Eigen::Vector3d(150.0, 0.0, 0.0));
  for (int k = 1; k <= 5; ++k) (void)hold.step(Eigen::Vector3d(150.0 - 18.0 * k, 0.0, 0.0));
  EXPECT_TRUE(hold.holding());
  EXPECT_NEAR(hold.direction().x(), 1.0, 1e-12);
}

// In the bilateral admittance the hold removes only the velocity along the released force — on
// master, slave (with CA's scaling) and nominal alike, the positions following the held
// velocities — and the sideways motion is untouched.
TEST(AdmittanceBilateral, ABreakAwayHoldsOnlyTheSpeedAlongTheReleasedForce) {
  BilateralAdmittance b(config::AdmittanceParameters{}, kH, break_away_shaping());
  b.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  AssistanceTerms t;
  t.slave_velocity_scale.setConstant(1.5);
  const Eigen::Vector3d push(50.0, 0.0, 8.0);
  const Eigen::Vector3d edge(50.0, 0.0, 0.0);
  for (int k = 0; k < 2000; ++k) ASSERT_TRUE(b.step(push, edge, t));
  const double sideways = b.slave_command_velocity().z();
  ASSERT_GT(sideways, 0.1);  // 1.5 · 8 N / 70 Ns/m, below the 0.3 m/s limit
  ASSERT_LT(std::abs(b.slave_command_velocity().x()), 1e-9);
  const std::uint64_t shaped_before = b.shaped_cycles();
  for (int k = 0; k < 150; ++k) {
    const Eigen::Vector3d x0 = b.slave_command_position();
    const Eigen::Vector3d contact =
        k < 2 ? Eigen::Vector3d((0.5 - 0.5 * k) * edge) : Eigen::Vector3d::Zero();
    ASSERT_TRUE(b.step(push, contact, t));
    EXPECT_LE(b.slave_command_velocity().x(), 0.1 + 1e-12) << "cycle " << k;
    EXPECT_LE(b.master().velocity().x(), 0.1 + 1e-12) << "cycle " << k;
    EXPECT_LE(b.nominal().velocity().x(), 0.1 + 1e-12) << "cycle " << k;
    EXPECT_GT(b.slave_command_velocity().z(), 0.95 * sideways) << "cycle " << k;
    // The commanded position follows the held velocity: at most 0.1 m/s · h per cycle.
    EXPECT_LE((b.slave_command_position() - x0).x(), 0.1 * kH + 1e-12);
  }
  EXPECT_NEAR(b.slave_command_velocity().x(), 0.1, 1e-9);  // the push is still there
  EXPECT_GT(b.shaped_cycles(), shaped_before + 100);
  EXPECT_TRUE(b.break_away().holding());
  b.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_FALSE(b.break_away().holding());
}

TEST(PassivityObserver, SumsThePowerIntoTheMasterAndOutOfTheSlave) {
  PassivityObserver o(kH);
  EXPECT_EQ(o.master_port_energy_j(), 0.0);
  // 10 N pushing the master at 0.2 m/s for 1 s: 2 J in; the slave gives 5 N · 0.2 m/s to the
  // environment: 1 J out. The network kept 1 J (dissipated): passive.
  for (int k = 0; k < 1000; ++k) {
    o.step(Eigen::Vector3d(10.0, 0, 0), Eigen::Vector3d(0.2, 0, 0), Eigen::Vector3d(5.0, 0, 0),
           Eigen::Vector3d(0.2, 0, 0));
  }
  EXPECT_NEAR(o.master_port_energy_j(), 2.0, 1e-9);
  EXPECT_NEAR(o.network_energy_j(), 1.0, 1e-9);
  // An active network: the master pushes the operator back (force against the motion) while the
  // slave takes nothing from the environment: the energy falls below zero.
  for (int k = 0; k < 1000; ++k) {
    o.step(Eigen::Vector3d(-20.0, 0, 0), Eigen::Vector3d(0.2, 0, 0), Eigen::Vector3d::Zero(),
           Eigen::Vector3d::Zero());
  }
  EXPECT_NEAR(o.master_port_energy_j(), -2.0, 1e-9);
  EXPECT_NEAR(o.network_energy_j(), -3.0, 1e-9);
  // A non-finite sample is skipped, reset starts again.
  o.step(Eigen::Vector3d::Constant(std::nan("")), Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero(),
         Eigen::Vector3d::Zero());
  EXPECT_NEAR(o.master_port_energy_j(), -2.0, 1e-9);
  o.reset();
  EXPECT_EQ(o.network_energy_j(), 0.0);
}

// The scale-aware observer (docs/control.md "Passivity observer"): an ideal velocity-scaled
// teleoperator (slave 1.5 × the master, the forces equal) is lossless in the scaled network and
// active by the scaling in the unscaled one; a force-scaled one (CT) is active unscaled and
// dissipative scaled; where the scale is 1 both are the same.
TEST(PassivityObserver, TheScaledNetworkMapsTheSlavePortBackThroughTheVelocityScale) {
  PassivityObserver o(kH);
  const Eigen::Vector3d f(0.0, 0.0, 15.0);  // lifting the drive
  const Eigen::Vector3d v_m(0.0, 0.0, 0.2);
  const Eigen::Vector3d scale(1.0, 1.0, 1.5);
  for (int k = 0; k < 1000; ++k) o.step(f, v_m, f, scale.cwiseProduct(v_m), scale);
  EXPECT_NEAR(o.master_port_energy_j(), 3.0, 1e-9);
  EXPECT_NEAR(o.network_energy_j(), 3.0 - 4.5, 1e-9);  // active by the scaling
  EXPECT_NEAR(o.scaled_network_energy_j(), 0.0, 1e-9);
  o.reset();
  for (int k = 0; k < 1000; ++k) o.step(f, v_m, 0.5 * f, v_m, Eigen::Vector3d::Ones());
  EXPECT_NEAR(o.network_energy_j(), 1.5, 1e-9);
  EXPECT_DOUBLE_EQ(o.scaled_network_energy_j(), o.network_energy_j());
  // CT's force scaling κ_f = 0.1 in z: the operator holds 80 N up, the admittance feels 8 N
  // against the carried drive's 14.7 N and sinks at 6.7 cm/s (D = 100 Ns/m). The operator absorbs
  // 5.4 W while the weight gives 0.98 W: unscaled the network is active, scaled it dissipates
  // (4.4 W = D ẋ²/κ_f).
  o.reset();
  const Eigen::Vector3d hold(0.0, 0.0, 80.0);
  const Eigen::Vector3d weight(0.0, 0.0, 14.7);
  const Eigen::Vector3d sinking(0.0, 0.0, (0.1 * 80.0 - 14.7) / 100.0);
  for (int k = 0; k < 1000; ++k) {
    o.step(hold, sinking, weight, sinking, Eigen::Vector3d(1.0, 1.0, 0.1));
  }
  EXPECT_NEAR(o.network_energy_j(), 80.0 * -0.067 + 14.7 * 0.067, 1e-9);
  EXPECT_NEAR(o.scaled_network_energy_j(), 100.0 * 0.067 * 0.067 / 0.1, 1e-9);
  // A scale that is not finite and > 0 counts as 1.
  o.reset();
  o.step(f, v_m, f, v_m, Eigen::Vector3d(1.0, 1.0, 0.0));
  EXPECT_DOUBLE_EQ(o.scaled_network_energy_j(), o.network_energy_j());
}

TEST(PassivityObserver, TheAdmittanceDrivenByAnOperatorSpringIsPassive) {
  // The master admittance (12 kg, 70 Ns/m) in free space under a spring-like operator pulling it
  // back and forth: the damper dissipates, E stays ≥ 0 at every sample.
  BilateralAdmittance b(config::AdmittanceParameters{}, kH, CommandShaping{0.6, 3.0});
  b.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  PassivityObserver o(kH);
  double min_energy = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const double target = 0.1 * std::sin(2.0 * std::numbers::pi * k * kH);
    const Eigen::Vector3d f_h(300.0 * (target - b.master().position().x()), 0, 0);
    o.step(f_h, b.master().velocity(), Eigen::Vector3d::Zero(), b.slave().velocity());
    ASSERT_TRUE(b.step(f_h, Eigen::Vector3d::Zero(), {}));
    min_energy = std::min(min_energy, o.network_energy_j());
  }
  EXPECT_GE(min_energy, -1e-6);
  EXPECT_GT(o.network_energy_j(), 0.1);
}

TEST(AdmittanceRealTime, EveryStepIsAllocationFree) {
  TranslationalAdmittance a(kH);
  RotationalAdmittance r(thms_rotation(), kH);
  BilateralAdmittance b(config::AdmittanceParameters{}, kH, break_away_shaping());
  AssistanceTerms t;
  t.slave_velocity_scale.setConstant(1.5);
  Eigen::internal::set_is_malloc_allowed(false);
  std::size_t count = 0;
  {
    test::AllocationCounter counter;
    for (int k = 0; k < 100; ++k) {
      const double m = 12.0 - 0.01 * k;
      (void)a.step(Eigen::Vector3d::Constant(1.0), Eigen::Vector3d::Constant(m),
                   Eigen::Vector3d::Constant(70.0));
      (void)r.step(Eigen::Vector3d(0.1, 0.0, 0.0));
      (void)b.step(Eigen::Vector3d::Constant(1.0), Eigen::Vector3d::Zero(), t);
      (void)b.step(Eigen::Vector3d::Constant(300.0), Eigen::Vector3d::Zero(), t);  // shaped
      // A contact that comes and goes: contact shaping, then a break-away hold.
      (void)b.step(Eigen::Vector3d::Constant(90.0),
                   Eigen::Vector3d::Constant(k % 20 < 10 ? 90.0 : 0.0), t);
      (void)b.assistance_velocity();
      (void)b.slave_command_position();
      (void)b.slave_assistance_velocity();
      (void)r.orientation_error();
      (void)MassDamperStep::compute(m, 1.0 * k, kH);
    }
    a.reset(Eigen::Vector3d::Zero());
    r.reset(Eigen::Quaterniond::Identity(), Eigen::Quaterniond::Identity());
    b.reset(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
    count = counter.count();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(count, 0u);
  EXPECT_GT(b.break_away().releases(), 0u);  // the hold was exercised
}

}  // namespace
}  // namespace teleassist::rt_core
