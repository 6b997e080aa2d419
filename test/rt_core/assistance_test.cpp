// Assistance laws against the seed values [AGR §2.2, THMS §V-C, OIR §3], the CA potential field
// inside/outside the cylinder, and blending without steps [DESIGN §3.3].
#define EIGEN_RUNTIME_NO_MALLOC
#include "teleassist/rt_core/assistance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "alloc_counter.hpp"

namespace teleassist::rt_core {
namespace {

using config::AssistanceLaw;
constexpr double kH = 0.001;

AssistanceInputs inputs(const Eigen::Vector3d& fh,
                        const Eigen::Vector3d& v = Eigen::Vector3d::Zero(),
                        const Eigen::Vector3d& p = Eigen::Vector3d::Zero()) {
  AssistanceInputs in;
  in.human_force_n = fh;
  in.master_velocity_m_per_s = v;
  in.teleoperator_position_m = p;
  return in;
}

AssistanceTerms terms_of(const AssistanceLaws& laws, AssistanceLaw law,
                         const AssistanceInputs& in) {
  AssistanceTerms t;
  laws.compute(law, in, t);
  return t;
}

void expect_vec(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected) {
  EXPECT_NEAR((actual - expected).norm(), 0.0, 1e-12)
      << actual.transpose() << " vs " << expected.transpose();
}

TEST(AssistanceLaws, NoneIsAllZero) {
  AssistanceLaws laws(config::AssistanceParameters{}, config::AdmittanceParameters{});
  const auto t = terms_of(laws, AssistanceLaw::none, inputs({3, 4, 5}));
  expect_vec(t.force_n, Eigen::Vector3d::Zero());
  expect_vec(t.master_added_damping_ns_per_m, Eigen::Vector3d::Zero());
  expect_vec(t.slave_added_mass_kg, Eigen::Vector3d::Zero());
  expect_vec(t.slave_velocity_scale, Eigen::Vector3d::Ones());
}

TEST(AssistanceLaws, TransportationAddsDampingAndScalesVerticalForceToTenPercent) {
  AssistanceLaws laws(config::AssistanceParameters{}, config::AdmittanceParameters{});
  const auto t = terms_of(laws, AssistanceLaw::transportation, inputs({10, -5, 20}));
  expect_vec(t.force_n, {0.0, 0.0, -18.0});  // f_az = −0.9 f_hz
  expect_vec(t.master_added_damping_ns_per_m, Eigen::Vector3d::Constant(30.0));
  expect_vec(t.slave_added_damping_ns_per_m, Eigen::Vector3d::Constant(30.0));
  expect_vec(t.master_added_mass_kg, Eigen::Vector3d::Zero());
  expect_vec(t.slave_velocity_scale, Eigen::Vector3d::Ones());
}

TEST(AssistanceLaws, PositioningIsTransportationPlusDoubledHorizontalForce) {
  AssistanceLaws laws(config::AssistanceParameters{}, config::AdmittanceParameters{});
  const auto t = terms_of(laws, AssistanceLaw::positioning, inputs({10, -5, 20}));
  expect_vec(t.force_n, {10.0, -5.0, -18.0});  // f_axy = f_hxy
  expect_vec(t.slave_added_damping_ns_per_m, Eigen::Vector3d::Constant(30.0));
}

TEST(AssistanceLaws, CarryingReducesByOnBothDevicesAndScalesVelocity) {
  AssistanceLaws laws(config::AssistanceParameters{}, config::AdmittanceParameters{});
  const auto t = terms_of(laws, AssistanceLaw::carrying, inputs({1, 2, 3}));
  expect_vec(t.force_n, Eigen::Vector3d::Zero());                       // field not registered yet
  expect_vec(t.master_added_mass_kg, Eigen::Vector3d::Constant(-2.0));  // 12 → 10 kg
  expect_vec(t.slave_added_mass_kg, Eigen::Vector3d::Constant(-2.0));
  expect_vec(t.master_added_damping_ns_per_m, Eigen::Vector3d::Constant(-50.0));  // 70 → 20
  expect_vec(t.slave_added_damping_ns_per_m, Eigen::Vector3d::Constant(-50.0));
  expect_vec(t.slave_velocity_scale, Eigen::Vector3d::Constant(1.5));
}

TEST(AssistanceLaws, CarryingReducedToOnTheSlaveSite) {
  config::AssistanceParameters p;
  p.carrying.mass_reduction_mode = config::MassReductionMode::to;
  p.carrying.mass_reduction_sites = config::ReductionSites::slave;
  AssistanceLaws laws(p, config::AdmittanceParameters{});
  const auto t = terms_of(laws, AssistanceLaw::carrying, inputs({1, 2, 3}));
  expect_vec(t.slave_added_mass_kg, Eigen::Vector3d::Constant(2.0 - 12.0));  // M = 2 kg
  expect_vec(t.slave_added_damping_ns_per_m, Eigen::Vector3d::Constant(50.0 - 70.0));
  expect_vec(t.master_added_mass_kg, Eigen::Vector3d::Zero());
  expect_vec(t.master_added_damping_ns_per_m, Eigen::Vector3d::Zero());
}

TEST(AssistanceLaws, StaticFrictionCompensationOnlyWhileStuck) {
  AssistanceLaws laws(config::AssistanceParameters{}, config::AdmittanceParameters{});
  // ε = 0.005 m/s, k = 1: per axis, |ẋ| ≤ ε (inclusive) amplifies, faster axes get nothing.
  const auto t = terms_of(laws, AssistanceLaw::static_friction,
                          inputs({8.0, -3.0, 2.0}, {0.005, -0.0051, 0.0}));
  expect_vec(t.force_n, {8.0, 0.0, 2.0});
  expect_vec(t.master_added_damping_ns_per_m, Eigen::Vector3d::Zero());
}

TEST(AssistanceLaws, TaskToLawMapping) {
  config::TaskAssistanceParameters map;
  EXPECT_EQ(law_for_task(classifier::Task::idle, map), AssistanceLaw::none);
  EXPECT_EQ(law_for_task(classifier::Task::transportation, map), AssistanceLaw::transportation);
  EXPECT_EQ(law_for_task(classifier::Task::positioning, map), AssistanceLaw::positioning);
  EXPECT_EQ(law_for_task(classifier::Task::carrying, map), AssistanceLaw::carrying);
  map.positioning = AssistanceLaw::static_friction;  // OIR, sliding_object_1dof.yaml
  map.transportation = AssistanceLaw::none;
  EXPECT_EQ(law_for_task(classifier::Task::positioning, map), AssistanceLaw::static_friction);
  EXPECT_EQ(law_for_task(classifier::Task::transportation, map), AssistanceLaw::none);
}

// --- potential field -------------------------------------------------------------------------

TEST(AssistanceField, RegisteredOnceAtTheFirstGrasp) {
  CylindricalPotentialField field(config::PotentialFieldParameters{});
  EXPECT_FALSE(field.registered());
  expect_vec(field.spring_force_n({0.5, 0.2, 0.3}), Eigen::Vector3d::Zero());
  EXPECT_TRUE(field.register_field({0.5, 0.2, 0.3}));
  EXPECT_FALSE(field.register_field({0.9, 0.9, 0.9}));  // the second grasp does not move it
  EXPECT_EQ(field.centre_m(), Eigen::Vector2d(0.5, 0.2));
  field.clear();
  EXPECT_FALSE(field.register_field({NAN, 0.0, 0.0}));
  EXPECT_TRUE(field.register_field({0.9, 0.9, 0.9}));
}

TEST(AssistanceField, SpringInsideFadesOverTheBandAndIsOffOutside) {
  CylindricalPotentialField field(config::PotentialFieldParameters{});  // R = 0.06, band 0.06
  ASSERT_TRUE(field.register_field({0.5, 0.2, 0.3}));
  // Inside: −k (p − c) in x, y, whatever the height (vertical axis); z untouched.
  expect_vec(field.spring_force_n({0.53, 0.2, -1.0}), {-200.0 * 0.03, 0.0, 0.0});
  expect_vec(field.spring_force_n({0.5, 0.2 - 0.04, 2.0}), {0.0, 200.0 * 0.04, 0.0});
  expect_vec(field.damping_ns_per_m({0.53, 0.2, 0.0}), {25.0, 25.0, 0.0});
  expect_vec(field.spring_force_n({0.5, 0.2, 7.0}), Eigen::Vector3d::Zero());  // on the line
  // Rim: k R = 12 N; band: w = 1 − (r − R)/b; beyond R + b nothing.
  EXPECT_NEAR(field.spring_force_n({0.56, 0.2, 0.0}).x(), -12.0, 1e-9);
  EXPECT_NEAR(field.spring_force_n({0.59, 0.2, 0.0}).x(), -200.0 * 0.5 * 0.09, 1e-9);
  EXPECT_NEAR(field.damping_ns_per_m({0.59, 0.2, 0.0}).x(), 12.5, 1e-9);
  expect_vec(field.spring_force_n({0.5, 0.2 + 0.1201, 0.0}), Eigen::Vector3d::Zero());
  expect_vec(field.damping_ns_per_m({1.5, 0.2, 0.0}), Eigen::Vector3d::Zero());
  // The force is continuous across the rim and the outer edge of the band.
  for (const double r : {0.06, 0.12}) {
    const double inner = field.spring_force_n({0.5 + r - 1e-9, 0.2, 0.0}).x();
    const double outer = field.spring_force_n({0.5 + r + 1e-9, 0.2, 0.0}).x();
    EXPECT_NEAR(inner, outer, 1e-6) << r;
  }
}

TEST(AssistanceField, HardEdgeWithoutCaptureBand) {
  config::PotentialFieldParameters p;
  p.capture_band_m = 0.0;
  CylindricalPotentialField field(p);
  ASSERT_TRUE(field.register_field(Eigen::Vector3d::Zero()));
  EXPECT_NEAR(field.spring_force_n({0.059, 0.0, 0.0}).x(), -11.8, 1e-9);
  expect_vec(field.spring_force_n({0.061, 0.0, 0.0}), Eigen::Vector3d::Zero());
}

TEST(AssistanceField, CarryingLawUsesTheFieldAtTheTeleoperatorPosition) {
  AssistanceLaws laws(config::AssistanceParameters{}, config::AdmittanceParameters{});
  ASSERT_TRUE(laws.field().register_field({0.0, 0.0, 0.0}));
  const auto t = terms_of(laws, AssistanceLaw::carrying,
                          inputs({1, 2, 3}, Eigen::Vector3d::Zero(), {0.0, 0.02, 0.4}));
  expect_vec(t.force_n, {0.0, -4.0, 0.0});
  expect_vec(t.slave_added_damping_ns_per_m, {-50.0 + 25.0, -50.0 + 25.0, -50.0});
  expect_vec(t.master_added_damping_ns_per_m, {-25.0, -25.0, -50.0});
}

// --- blending --------------------------------------------------------------------------------

double max_abs_diff(const AssistanceTerms& a, const AssistanceTerms& b) {
  double d = (a.force_n - b.force_n).cwiseAbs().maxCoeff();
  d = std::max(
      d, (a.master_added_damping_ns_per_m - b.master_added_damping_ns_per_m).cwiseAbs().maxCoeff());
  d = std::max(d, (a.slave_added_mass_kg - b.slave_added_mass_kg).cwiseAbs().maxCoeff());
  d = std::max(d, (a.slave_velocity_scale - b.slave_velocity_scale).cwiseAbs().maxCoeff());
  return d;
}

TEST(AssistanceBlending, SwitchIsARaisedCosineWithoutSteps) {
  config::AssistanceParameters p;  // 20 ms
  AssistanceBlender blender(p, config::AdmittanceParameters{}, kH);
  const auto in = inputs({10.0, -4.0, 30.0});
  AssistanceTerms previous = blender.step(in);
  EXPECT_EQ(blender.active(), AssistanceLaw::none);
  blender.select(AssistanceLaw::transportation);
  EXPECT_EQ(blender.active(), AssistanceLaw::transportation);  // thresholds switch now
  // Largest jump: the full difference none → CT is 30 Ns/m and 27 N; the raised cosine moves
  // at most (π/2)·h/T_b of it per cycle.
  const double full = 30.0;
  const double bound = std::numbers::pi / 2.0 * kH / p.blend_time_s * full;
  double largest = 0.0;
  int cycles = 0;
  while (blender.blending()) {
    const AssistanceTerms now = blender.step(in);
    ++cycles;
    largest = std::max(largest, max_abs_diff(now, previous));
    EXPECT_NEAR(blender.weight(AssistanceLaw::none) + blender.weight(AssistanceLaw::transportation),
                1.0, 1e-15);
    previous = now;
    ASSERT_LE(cycles, 1000);
  }
  EXPECT_EQ(cycles, 20);
  EXPECT_LE(largest, bound + 1e-9);
  EXPECT_GT(largest, 0.9 * bound);  // the bound is tight: it is the slope at mid-blend
  EXPECT_EQ(blender.weight(AssistanceLaw::transportation), 1.0);
  expect_vec(blender.terms().force_n, {0.0, 0.0, -27.0});
  // Selecting the active law again starts nothing.
  blender.select(AssistanceLaw::transportation);
  EXPECT_FALSE(blender.blending());
}

TEST(AssistanceBlending, SwitchInTheMiddleOfABlendStaysContinuous) {
  config::AssistanceParameters p;
  AssistanceBlender blender(p, config::AdmittanceParameters{}, kH);
  ASSERT_TRUE(blender.laws().field().register_field(Eigen::Vector3d::Zero()));
  const auto in = inputs({10.0, -4.0, 30.0}, Eigen::Vector3d::Zero(), {0.03, 0.0, 0.0});
  blender.reset(AssistanceLaw::transportation);
  AssistanceTerms previous = blender.step(in);
  blender.select(AssistanceLaw::carrying);
  // Largest term difference between any two laws here: damping 30 vs −50 (80 Ns/m).
  const double bound = std::numbers::pi / 2.0 * kH / p.blend_time_s * 80.0;
  double largest = 0.0;
  for (int k = 0; k < 60; ++k) {
    if (k == 7) blender.select(AssistanceLaw::positioning);  // CT→CA interrupted by CP
    if (k == 15) blender.select(AssistanceLaw::carrying);
    const AssistanceTerms now = blender.step(in);
    largest = std::max(largest, max_abs_diff(now, previous));
    double sum = 0.0;
    for (int i = 0; i < config::kAssistanceLawCount; ++i) {
      sum += blender.weight(static_cast<AssistanceLaw>(i));
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    previous = now;
  }
  EXPECT_LE(largest, bound + 1e-9);
  EXPECT_EQ(blender.weight(AssistanceLaw::carrying), 1.0);
  expect_vec(blender.terms().slave_velocity_scale, Eigen::Vector3d::Constant(1.5));
  expect_vec(blender.terms().force_n, {-6.0, 0.0, 0.0});
}

TEST(AssistanceRealTime, LawsAndBlenderAreAllocationFree) {
  AssistanceBlender blender(config::AssistanceParameters{}, config::AdmittanceParameters{}, kH);
  const auto in = inputs({1.0, 2.0, 3.0}, {0.001, 0.0, 0.0}, {0.01, 0.0, 0.0});
  Eigen::internal::set_is_malloc_allowed(false);
  std::size_t count = 0;
  {
    test::AllocationCounter counter;
    (void)blender.laws().field().register_field(Eigen::Vector3d::Zero());
    for (int k = 0; k < 200; ++k) {
      blender.select(static_cast<AssistanceLaw>((k / 15) % config::kAssistanceLawCount));
      (void)blender.step(in);
      (void)law_for_task(classifier::Task::carrying, config::TaskAssistanceParameters{});
      (void)blender.laws().field().weight(in.teleoperator_position_m);
    }
    blender.reset(AssistanceLaw::carrying);
    blender.laws().field().clear();
    count = counter.count();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(count, 0u);
}

}  // namespace
}  // namespace teleassist::rt_core
