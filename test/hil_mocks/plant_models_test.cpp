// The laws of the HIL plant one at a time (plant_models.hpp): stick-slip friction (static vs
// kinetic, break-away, re-sticking, viscous), one-sided walls and clearance walls, the
// minimum-jerk reference, the tremor band and the operator's impedance (tracking, lag, delay,
// stiffening, persistence, strength bound), each allocation-free.
#include "teleassist/hil_mocks/plant_models.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "alloc_counter.hpp"

namespace teleassist::hil_mocks {
namespace {

using Eigen::Vector3d;

constexpr double kPeriod = 0.001;

config::FrictionParameters oir_friction() {
  config::FrictionParameters f;  // OIR §3 defaults: μs 0.5, μk 0.2, μv 0
  f.stick_stiffness_n_per_m = 5000.0;
  f.stick_damping_ns_per_m = 0.0;
  return f;
}

TEST(StickSlipFriction, HoldsUpToTheStaticLimitThenSlidesAtTheKineticForce) {
  StickSlipFriction<1> f(oir_friction());
  const double normal = 3.0 * 9.81;  // N = m g of the 3 kg object
  f.reset({0.0});
  // Creep forward at 5 mm/s: the stick spring loads up to μs N = 14.7 N (2.94 mm), then the
  // contact breaks away and slides at μk N = 5.9 N.
  double x = 0.0;
  double peak = 0.0;
  std::vector<double> forces;
  for (int i = 0; i < 2000; ++i) {
    x += 5e-3 * kPeriod;
    const double force = f.update({x}, {5e-3}, normal)[0];
    forces.push_back(force);
    peak = std::max(peak, -force);
  }
  EXPECT_NEAR(peak, 0.5 * normal, 0.5 * normal * 0.01);
  // Before the break-away the force is the spring's, opposing the displacement.
  EXPECT_NEAR(forces[99], -5000.0 * 100 * 5e-6, 1e-9);
  EXPECT_NEAR(forces.back(), -0.2 * normal, 1e-9);
  EXPECT_EQ(f.break_aways(), 1U);
}

TEST(StickSlipFriction, CreepingSlowerThanTheStickVelocityIsStickSlip) {
  StickSlipFriction<1> f(oir_friction());
  const double normal = 3.0 * 9.81;
  f.reset({0.0});
  // At 1 mm/s (< stick_velocity 2 mm/s) every slip sticks again at once: the force saw-tooths
  // between μk N and μs N.
  double x = 0.0;
  double low = 1e9;
  for (int i = 0; i < 20000; ++i) {
    x += 1e-3 * kPeriod;
    const double force = -f.update({x}, {1e-3}, normal)[0];
    if (i > 5000) low = std::min(low, force);
  }
  EXPECT_GE(f.break_aways(), 3U);
  EXPECT_NEAR(low, 0.2 * normal, 0.05);
}

TEST(StickSlipFriction, SlidingIsKineticPlusViscousOpposingTheVelocity) {
  auto p = oir_friction();
  p.viscous_ns_per_m = 10.0;
  StickSlipFriction<1> f(p);
  const double normal = 29.43;
  f.reset({0.0});
  // A fast move breaks away at once; then F = −(μk N + c_v v) sign(v).
  double x = 0.0;
  double force = 0.0;
  for (int i = 0; i < 100; ++i) {
    x += 0.1 * kPeriod;
    force = f.update({x}, {0.1}, normal)[0];
  }
  EXPECT_FALSE(f.stuck());
  EXPECT_NEAR(force, -(0.2 * normal + 10.0 * 0.1), 1e-9);
  for (int i = 0; i < 100; ++i) {
    x -= 0.2 * kPeriod;
    force = f.update({x}, {-0.2}, normal)[0];
  }
  EXPECT_NEAR(force, 0.2 * normal + 10.0 * 0.2, 1e-9);
}

TEST(StickSlipFriction, SticksAgainWhenSlowWithAContinuousForce) {
  StickSlipFriction<1> f(oir_friction());
  const double normal = 29.43;
  f.reset({0.0});
  double x = 0.0;
  double sliding = 0.0;
  for (int i = 0; i < 200; ++i) {
    x += 0.05 * kPeriod;
    sliding = f.update({x}, {0.05}, normal)[0];
  }
  ASSERT_FALSE(f.stuck());
  // Slower than stick_velocity: stuck, and the force has not jumped.
  const double stuck = f.update({x}, {0.001}, normal)[0];
  EXPECT_TRUE(f.stuck());
  EXPECT_NEAR(stuck, sliding, 1e-9);
  // Standing still now holds: pushing back within the static band moves nothing.
  const double held = f.update({x - 0.001}, {0.0}, normal)[0];
  EXPECT_TRUE(f.stuck());
  EXPECT_LT(std::abs(held), 0.5 * normal);
}

TEST(StickSlipFriction, StickSlipCyclesUnderASpringPull) {
  // The classic stick-slip set-up: a spring dragged at constant speed pulls a body with
  // μs > μk; integrate the body and count break-aways (each a slip after a stick).
  StickSlipFriction<1> f(oir_friction());
  const double m = 3.0;
  const double normal = m * 9.81;
  const double k = 200.0;
  double x = 0.0;
  double v = 0.0;
  f.reset({0.0});
  for (int i = 0; i < 20000; ++i) {
    const double pull_point = 0.02 * i * kPeriod;  // 2 cm/s
    const double spring = k * (pull_point - x);
    const double friction = f.update({x}, {v}, normal)[0];
    // While stuck the body is pinned at the anchor (the stick spring is the contact).
    v += (spring + friction) / m * kPeriod;
    x += v * kPeriod;
  }
  EXPECT_GE(f.break_aways(), 3U);
}

TEST(StickSlipFriction, NoNormalForceNoFriction) {
  StickSlipFriction<2> f(oir_friction());
  const auto force = f.update({0.1, 0.2}, {0.5, 0.0}, 0.0);
  EXPECT_EQ(force[0], 0.0);
  EXPECT_EQ(force[1], 0.0);
  EXPECT_TRUE(f.stuck());
  EXPECT_EQ(f.anchor()[1], 0.2);
}

TEST(StickSlipFriction, TheScaleMultipliesBothCoefficients) {
  StickSlipFriction<1> f(oir_friction());
  f.reset({0.0});
  double force = 0.0;
  double x = 0.0;
  for (int i = 0; i < 100; ++i) {
    x += 0.1 * kPeriod;
    force = f.update({x}, {0.1}, 10.0, 3.0)[0];
  }
  EXPECT_NEAR(force, -0.2 * 3.0 * 10.0, 1e-9);
}

TEST(WallContact, SpringDamperOnlyInContactAndNeverPulling) {
  EXPECT_EQ(wall_force(0.0, 1.0, 1e4, 100.0), 0.0);
  EXPECT_EQ(wall_force(-0.01, 1.0, 1e4, 100.0), 0.0);
  EXPECT_DOUBLE_EQ(wall_force(0.002, 0.0, 1e4, 100.0), 20.0);
  EXPECT_DOUBLE_EQ(wall_force(0.002, 0.05, 1e4, 100.0), 25.0);
  // Leaving fast: the damper would pull; the wall does not.
  EXPECT_EQ(wall_force(0.001, -1.0, 1e4, 100.0), 0.0);
}

TEST(WallContact, ClearanceWallsRestoreOnlyBeyondThePlay) {
  const double c = 0.001;
  EXPECT_EQ(clearance_wall_force(0.0009, 0.0, c, 1e4, 100.0), 0.0);
  EXPECT_EQ(clearance_wall_force(-0.0009, 0.0, c, 1e4, 100.0), 0.0);
  EXPECT_NEAR(clearance_wall_force(0.003, 0.0, c, 1e4, 100.0), -20.0, 1e-9);
  EXPECT_NEAR(clearance_wall_force(-0.003, 0.0, c, 1e4, 100.0), 20.0, 1e-9);
  // Damping against the penetration velocity.
  EXPECT_NEAR(clearance_wall_force(0.003, 0.1, c, 1e4, 100.0), -30.0, 1e-9);
  EXPECT_NEAR(clearance_wall_force(-0.003, -0.1, c, 1e4, 100.0), 30.0, 1e-9);
}

TEST(MinimumJerk, EndpointsRestAndTheProfileIsSymmetric) {
  MinimumJerk m{Vector3d(0, 0, 0), Vector3d(0.2, -0.1, 0.0), 1.0, 2.0};
  Vector3d p;
  Vector3d v;
  m.evaluate(0.5, p, v);
  EXPECT_EQ(p, m.from);
  EXPECT_EQ(v, Vector3d::Zero());
  m.evaluate(2.0, p, v);  // midpoint
  EXPECT_NEAR((p - Vector3d(0.1, -0.05, 0)).norm(), 0.0, 1e-12);
  // Peak speed of a minimum-jerk move: 1.875 Δ/T.
  EXPECT_NEAR(v.norm(), 1.875 * (m.to - m.from).norm() / 2.0, 1e-12);
  m.evaluate(3.0, p, v);
  EXPECT_EQ(p, m.to);
  EXPECT_EQ(v, Vector3d::Zero());
  m.evaluate(2.9999, p, v);
  EXPECT_LT(v.norm(), 1e-6);
}

double power_at(const std::vector<double>& x, double hz) {
  std::complex<double> s = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    s += x[i] * std::polar(1.0, -2.0 * std::numbers::pi * hz * static_cast<double>(i) * kPeriod);
  }
  return std::norm(s) / static_cast<double>(x.size());
}

TEST(TremorFilter, HasTheRequestedSigmaInThePhysiologicalBand) {
  TremorFilter t(10.0, 0.5, kPeriod, 7);
  std::vector<double> x(20000);
  double sum2 = 0.0;
  for (double& v : x) {
    v = t.step();
    sum2 += v * v;
  }
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(x.size())), 0.5, 0.05);
  // Averaged over neighbouring bins: the band around 10 Hz dominates 1 Hz and 40 Hz.
  const auto band = [&](double hz) {
    double p = 0.0;
    for (int k = -5; k <= 5; ++k) p += power_at(x, hz + 0.05 * k);
    return p;
  };
  EXPECT_GT(band(10.0), 10.0 * band(1.0));
  EXPECT_GT(band(10.0), 10.0 * band(40.0));
}

config::OperatorProfile quiet_profile() {
  config::OperatorProfile p;
  p.name = "quiet";
  p.force_noise_n = 0.0;
  p.tremor_n = 0.0;
  p.drift_n = 0.0;
  p.persistence_time_s = 0.0;
  return p;
}

TEST(OperatorModel, FollowingTheReferencePerfectlyLeavesOnlyTheNoise) {
  auto p = config::OperatorProfile{};  // nominal: noise on
  p.reaction_delay_s = 0.0;
  OperatorModel op(p, kPeriod, 3);
  MinimumJerk ref{Vector3d(0.3, 0, 0.6), Vector3d(0.2, 0.1, 0.65), 0.0, 2.0};
  Vector3d r;
  Vector3d rd;
  ref.evaluate(0.0, r, rd);
  op.reset(r, rd);
  double max_deviation = 0.0;
  double noise2 = 0.0;
  const int n = 3000;
  for (int i = 0; i < n; ++i) {
    ref.evaluate(i * kPeriod, r, rd);
    const Vector3d f = op.step(r, rd, r, rd, Vector3d::Zero());
    max_deviation = std::max(max_deviation, (f - op.noise()).norm());
    noise2 += op.noise().squaredNorm();
  }
  EXPECT_LT(max_deviation, 1e-9);
  // f_h is the noise: tremor + drift + white, a few tenths of a newton.
  const double rms = std::sqrt(noise2 / n);
  EXPECT_GT(rms, 0.1);
  EXPECT_LT(rms, 3.0);
}

TEST(OperatorModel, WithADelayAStillReferenceStillGivesOnlyTheNoise) {
  OperatorModel op(config::OperatorProfile{}, kPeriod, 4);
  const Vector3d x(0.3, 0.0, 0.6);
  op.reset(x, Vector3d::Zero());
  for (int i = 0; i < 500; ++i) {
    const Vector3d f = op.step(x, Vector3d::Zero(), x, Vector3d::Zero(), Vector3d::Zero());
    // Persistence integrates K·e = 0: nothing builds up.
    EXPECT_LT((f - op.noise()).norm(), 1e-9);
  }
}

TEST(OperatorModel, ALaggingMasterIsPulledTowardsTheReference) {
  OperatorModel op(quiet_profile(), kPeriod, 5);
  const Vector3d start(0.3, 0.0, 0.6);
  op.reset(start, Vector3d::Zero());
  MinimumJerk ref{start, start + Vector3d(0.1, -0.05, 0.02), 0.0, 1.0};
  Vector3d r;
  Vector3d rd;
  for (int i = 1; i <= 1500; ++i) {
    ref.evaluate(i * kPeriod, r, rd);
    // The master lags half-way behind the reference.
    const Vector3d master = start + 0.5 * (r - start);
    const Vector3d f = op.step(r, rd, master, 0.5 * rd, Vector3d::Zero());
    if (i > 300) {
      const Vector3d towards = (r - master).normalized();
      EXPECT_GT(f.dot(towards), 0.9 * f.norm()) << "at sample " << i;
      EXPECT_GT(f.norm(), 0.5);
    }
  }
}

TEST(OperatorModel, StiffeningGrowsTheForceFasterThanTheErrorAndIsBounded) {
  auto p = quiet_profile();
  p.damping_ns_per_m = 0.0;
  p.reaction_delay_s = 0.0;
  p.max_force_n = 1000.0;  // out of the way of the stiffness law
  const auto force_at = [&](double error) {
    OperatorModel op(p, kPeriod, 6);
    op.reset(Vector3d::Zero(), Vector3d::Zero());
    const Vector3d f = op.step(Vector3d(error, 0, 0), Vector3d::Zero(), Vector3d::Zero(),
                               Vector3d::Zero(), Vector3d::Zero());
    return std::pair{f.x(), op.stiffness()};
  };
  const auto [f1, k1] = force_at(0.01);
  const auto [f5, k5] = force_at(0.05);
  const auto [f50, k50] = force_at(0.5);
  EXPECT_NEAR(k1, p.stiffness_n_per_m * (1.0 + p.stiffening_per_m * 0.01), 1e-9);
  EXPECT_GT(f5, 5.0 * f1 * 1.2);                                         // superlinear
  EXPECT_NEAR(k5, 2.0 * p.stiffness_n_per_m, 1e-9);                      // 1 + 20·0.05
  EXPECT_NEAR(k50, p.max_stiffness_factor * p.stiffness_n_per_m, 1e-9);  // bounded
  EXPECT_NEAR(f50, k50 * 0.5, 1e-9);
}

TEST(OperatorModel, TheReactionDelayShiftsTheResponse) {
  auto p = quiet_profile();
  p.reaction_delay_s = 0.08;
  OperatorModel op(p, kPeriod, 8);
  EXPECT_EQ(op.delay_samples(), 80U);
  op.reset(Vector3d::Zero(), Vector3d::Zero());
  // The master jumps 1 cm away from a still reference at sample 0: the operator reacts 80
  // samples later.
  int first = -1;
  for (int i = 0; i < 200; ++i) {
    const Vector3d f = op.step(Vector3d::Zero(), Vector3d::Zero(), Vector3d(0.01, 0, 0),
                               Vector3d::Zero(), Vector3d::Zero());
    if (first < 0 && std::abs(f.x()) > 1e-9) first = i;
  }
  EXPECT_EQ(first, 80);
}

TEST(OperatorModel, TheIntrinsicShareActsWithoutTheReflexDelay) {
  // Muscle impedance acts on the hand at once, the reflex share only after τ (docs/simulation.md).
  auto p = quiet_profile();
  p.reaction_delay_s = 0.08;
  p.intrinsic_share = 0.6;
  OperatorModel op(p, kPeriod, 8);
  op.reset(Vector3d::Zero(), Vector3d::Zero());
  // The master jumps 1 cm away from a still reference at sample 0.
  const auto step = [&] {
    return op.step(Vector3d::Zero(), Vector3d::Zero(), Vector3d(0.01, 0, 0), Vector3d::Zero(),
                   Vector3d::Zero());
  };
  // At once: the intrinsic share of the spring (the stiffening is neural: delayed too).
  EXPECT_NEAR(step().x(), -0.6 * p.stiffness_n_per_m * 0.01, 1e-9);
  for (int i = 1; i < 80; ++i) EXPECT_NEAR(step().x(), -0.6 * p.stiffness_n_per_m * 0.01, 1e-9);
  // After τ: the whole (stiffened) spring.
  const Vector3d late = step();
  EXPECT_NEAR(late.x(), -p.stiffness_n_per_m * (1.0 + p.stiffening_per_m * 0.01) * 0.01, 1e-9);
}

TEST(OperatorModel, PersistencePushesHarderWhileTheErrorStaysAndIsBounded) {
  auto p = quiet_profile();
  p.reaction_delay_s = 0.0;
  p.persistence_time_s = 0.5;
  p.persistence_ratio = 50.0;  // out of the way: the strength bound acts
  p.max_force_n = 60.0;
  OperatorModel op(p, kPeriod, 9);
  op.reset(Vector3d::Zero(), Vector3d::Zero());
  std::vector<double> fx;
  fx.reserve(5000);
  for (int i = 0; i < 5000; ++i) {
    fx.push_back(op.step(Vector3d(0, 0, 0.01), Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(),
                         Vector3d::Zero())
                     .z());
  }
  const double k = p.stiffness_n_per_m * (1.0 + p.stiffening_per_m * 0.01);
  EXPECT_NEAR(fx.front(), k * 0.01 + kPeriod / 0.5 * k * 0.01, 1e-9);
  EXPECT_GT(fx[999], fx[0] + 5.0);                   // + K e · 1 s / T_p
  EXPECT_NEAR(op.persistence().norm(), 30.0, 1e-9);  // bounded at max_force / 2
  EXPECT_NEAR(fx.back(), k * 0.01 + 30.0, 1e-9);
}

TEST(OperatorModel, PersistenceFadesAsTheErrorClosesAndNeverPushesAgainstIt) {
  auto p = quiet_profile();
  p.reaction_delay_s = 0.0;
  p.persistence_time_s = 0.2;
  p.persistence_ratio = 4.0;
  p.max_force_n = 200.0;  // out of the way of the ratio bound
  OperatorModel op(p, kPeriod, 12);
  op.reset(Vector3d::Zero(), Vector3d::Zero());
  const auto step = [&](double error) {
    (void)op.step(Vector3d(error, 0, 0), Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(),
                  Vector3d::Zero());
    return op.persistence().x();
  };
  for (int i = 0; i < 3000; ++i) step(0.02);  // a stuck object 2 cm short
  const double stuck = step(0.02);
  EXPECT_NEAR(stuck, 4.0 * op.stiffness() * 0.02, 1e-9);
  // It breaks away: 5 mm short now, the push is at most 4 × K_e · 5 mm.
  const double moving = step(0.005);
  EXPECT_NEAR(moving, 4.0 * op.stiffness() * 0.005, 1e-9);
  // Past the goal: no push onwards.
  const double past = step(-0.001);
  EXPECT_LE(past, 0.0);
  EXPECT_GE(past, -4.0 * op.stiffness() * 0.001);
}

TEST(OperatorModel, TheForceIsBoundedByTheOperatorsStrength) {
  auto p = quiet_profile();
  p.reaction_delay_s = 0.0;
  p.max_force_n = 40.0;
  OperatorModel op(p, kPeriod, 10);
  op.reset(Vector3d::Zero(), Vector3d::Zero());
  const Vector3d f = op.step(Vector3d(1.0, 1.0, 0), Vector3d::Zero(), Vector3d::Zero(),
                             Vector3d::Zero(), Vector3d(0, 0, 30.0));
  EXPECT_NEAR(f.norm(), 40.0, 1e-9);
}

TEST(OperatorModel, TheSeedMakesTheNoiseReproducible) {
  const auto run = [](std::uint64_t seed) {
    OperatorModel op(config::OperatorProfile{}, kPeriod, seed);
    op.reset(Vector3d::Zero(), Vector3d::Zero());
    std::vector<double> out;
    out.reserve(200);
    for (int i = 0; i < 200; ++i) {
      out.push_back(op.step(Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(),
                            Vector3d::Zero())
                        .x());
    }
    return out;
  };
  EXPECT_EQ(run(1), run(1));
  EXPECT_NE(run(1), run(2));
}

TEST(PlantModels, StepsAllocateNothing) {
  OperatorModel op(config::OperatorProfile{}, kPeriod, 11);
  op.reset(Vector3d::Zero(), Vector3d::Zero());
  StickSlipFriction<1> f1(oir_friction());
  StickSlipFriction<2> f2(oir_friction());
  MinimumJerk m{Vector3d::Zero(), Vector3d::Ones(), 0.0, 1.0};
  double sink = 0.0;
  const test::AllocationCounter counter;
  for (int i = 0; i < 2000; ++i) {
    Vector3d r;
    Vector3d rd;
    m.evaluate(i * kPeriod, r, rd);
    sink += op.step(r, rd, Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero()).x();
    sink += f1.update({r.x()}, {rd.x()}, 10.0)[0];
    sink += f2.update({r.x(), r.y()}, {rd.x(), rd.y()}, 10.0)[1];
    sink += wall_force(r.x() - 0.5, rd.x(), 1e4, 100.0);
  }
  EXPECT_EQ(counter.count(), 0U);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace teleassist::hil_mocks
