// Assistance laws closed through the admittance [DESIGN §3.2–3.3]: the CA field pulls the
// teleoperator to the centre line, the loader's stability check of the sampled field spring
// agrees with what the RT code does, and a blended switch keeps the commanded slave velocity free
// of steps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "teleassist/config/loader.hpp"
#include "teleassist/rt_core/admittance.hpp"
#include "teleassist/rt_core/assistance.hpp"

namespace teleassist::rt_core {
namespace {

using config::AssistanceLaw;

struct Loop {
  explicit Loop(const config::Configuration& c)
      : period(c.scenario.sample_period_s()),
        blender(c.control.assistance, c.control.admittance, period),
        admittance(c.control.admittance, period) {}

  // One cycle: laws on the current state, then the admittance.
  void step(const Eigen::Vector3d& human_force) {
    AssistanceInputs in;
    in.human_force_n = human_force;
    in.master_velocity_m_per_s = admittance.master().velocity();
    in.teleoperator_position_m = admittance.slave_command_position();
    ASSERT_TRUE(admittance.step(human_force, Eigen::Vector3d::Zero(), blender.step(in)));
  }

  double period;
  AssistanceBlender blender;
  BilateralAdmittance admittance;
};

config::Configuration load(const std::string& text) {
  return config::load_configuration_from_string(text, "inline.yaml");
}

TEST(AssistanceClosedLoop, FieldPullsTheTeleoperatorToTheCentreLine) {
  Loop loop(load("scenario: {name: hard_drive}\n"));
  loop.admittance.reset(Eigen::Vector3d(0.05, -0.02, 0.3), Eigen::Vector3d(0.05, -0.02, 0.3));
  loop.blender.reset(AssistanceLaw::carrying);
  ASSERT_TRUE(loop.blender.laws().field().register_field({0.0, 0.0, 0.0}));
  double peak_late = 0.0;
  for (int k = 0; k < 20000; ++k) {
    loop.step(Eigen::Vector3d::Zero());
    if (k >= 15000) {
      peak_late = std::max(peak_late, loop.admittance.slave_command_position().head<2>().norm());
    }
  }
  EXPECT_LT(peak_late, 1e-6);
  EXPECT_NEAR(loop.admittance.slave_command_position().z(), 0.3, 1e-12);  // vertical axis free
}

// Runs the CA field loop (one axis, x) at the file's sample rate; returns |x| at the end.
double field_loop_residual(const config::Configuration& c, int cycles) {
  Loop loop(c);
  loop.admittance.reset(Eigen::Vector3d(0.03, 0.0, 0.0), Eigen::Vector3d(0.03, 0.0, 0.0));
  loop.blender.reset(AssistanceLaw::carrying);
  (void)loop.blender.laws().field().register_field(Eigen::Vector3d::Zero());
  for (int k = 0; k < cycles; ++k) loop.step(Eigen::Vector3d::Zero());
  return std::abs(loop.admittance.slave_command_position().x());
}

TEST(AssistanceClosedLoop, LoaderStabilityCheckMatchesTheRtDiscretisation) {
  // Spring on the hard edge only (no field damper, no band), so the check's worst case is the
  // actual loop: M = 10 kg, D = 20 Ns/m, loop stiffness 1.5 k.
  const std::string head = "scenario: {name: hard_drive, sample_rate_hz: 100}\n";
  const auto carrying = [](double k) {
    return "control: {assistance: {blend_time_s: 0.05, carrying: {field: {capture_band_m: 0, "
           "damping_ns_per_m: 0, diameter_m: 10, stiffness_n_per_m: " +
           std::to_string(k) + "}}}}\n";
  };
  // Accepted (ρ < 1): the loop decays.
  EXPECT_LT(field_loop_residual(load(head + carrying(1000.0)), 3000), 1e-6);
  // Rejected by the loader (ρ ≈ 1.027): the very same law and admittance diverge.
  EXPECT_THROW((void)load(head + carrying(1e4)), config::ConfigErrors);
  config::Configuration rejected = load(head + carrying(1000.0));
  rejected.control.assistance.carrying.field.stiffness_n_per_m = 1e4;
  EXPECT_GT(field_loop_residual(rejected, 3000), 1.0);
}

double largest_velocity_change_across_switch(double blend_time_s) {
  config::Configuration c = load("scenario: {name: hard_drive}\n");
  c.control.assistance.blend_time_s = blend_time_s;
  Loop loop(c);
  loop.blender.reset(AssistanceLaw::transportation);
  const Eigen::Vector3d push(20.0, 0.0, 5.0);
  for (int k = 0; k < 3000; ++k) loop.step(push);  // steady under CT
  double largest = 0.0;
  Eigen::Vector3d previous = loop.admittance.slave_command_velocity();
  loop.blender.select(AssistanceLaw::carrying);
  for (int k = 0; k < 100; ++k) {
    loop.step(push);
    const Eigen::Vector3d now = loop.admittance.slave_command_velocity();
    largest = std::max(largest, (now - previous).cwiseAbs().maxCoeff());
    previous = now;
  }
  return largest;
}

TEST(AssistanceClosedLoop, BlendedSwitchHasNoVelocityStep) {
  // CT → CA changes the velocity scale from 1 to 1.5 at 0.2 m/s: switched in one cycle the
  // commanded slave velocity jumps by 0.1 m/s; blended over 20 ms it moves by less than a tenth
  // of that per cycle.
  const double hard = largest_velocity_change_across_switch(0.001);
  const double blended = largest_velocity_change_across_switch(0.02);
  EXPECT_GT(hard, 0.09);
  EXPECT_LT(blended, 0.1 * hard);
}

TEST(AssistanceClosedLoop, NonFiniteInputsNeverReachTheAdmittanceState) {
  // A NaN position switches the field off; a NaN human force makes the terms non-finite and the
  // admittance refuses the step and holds its state (the safety supervisor reacts to the
  // non-finite value itself).
  Loop loop(load("scenario: {name: hard_drive}\n"));
  loop.blender.reset(AssistanceLaw::carrying);
  ASSERT_TRUE(loop.blender.laws().field().register_field(Eigen::Vector3d::Zero()));
  for (int k = 0; k < 10; ++k) loop.step(Eigen::Vector3d(1.0, 0.0, 0.0));
  const Eigen::Vector3d position = loop.admittance.slave_command_position();
  AssistanceInputs in;
  in.teleoperator_position_m = Eigen::Vector3d(NAN, 0.0, 0.0);
  const AssistanceTerms& off = loop.blender.step(in);
  EXPECT_EQ(off.force_n, Eigen::Vector3d::Zero());
  EXPECT_EQ(off.slave_added_damping_ns_per_m, Eigen::Vector3d::Constant(-50.0));
  in.human_force_n = Eigen::Vector3d(NAN, 0.0, 0.0);
  EXPECT_FALSE(loop.admittance.step(in.human_force_n, Eigen::Vector3d::Zero(), off));
  for (const auto law : {AssistanceLaw::transportation, AssistanceLaw::static_friction}) {
    loop.blender.reset(law);
    in.human_force_n = Eigen::Vector3d(0.0, 0.0, NAN);
    in.teleoperator_position_m.setZero();
    EXPECT_FALSE(
        loop.admittance.step(in.human_force_n, Eigen::Vector3d::Zero(), loop.blender.step(in)));
  }
  EXPECT_EQ(loop.admittance.slave_command_position(), position);
  EXPECT_TRUE(loop.admittance.master().velocity().allFinite());
}

}  // namespace
}  // namespace teleassist::rt_core
