// The `control` section [DESIGN §3.2–3.3]: seed defaults, the shipped files, round trip, and
// every validation error (ranges, scalar-or-per-axis values, the CA reduction limits and the
// discrete stability of the potential-field spring).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "config_test_support.hpp"
#include "teleassist/config/loader.hpp"

namespace teleassist::config {
namespace {

using test::shipped_config;
using test::TempDir;
using ::testing::ElementsAre;

std::vector<std::string> inline_errors(const std::string& text) {
  try {
    (void)load_configuration_from_string(text, "inline.yaml");
  } catch (const ConfigErrors& e) {
    std::vector<std::string> out;
    for (const auto& err : e.errors()) out.emplace_back(err.what());
    return out;
  }
  return {};
}

TEST(ConfigControl, DefaultsAreTheSeedValues) {
  const ControlParameters c;
  EXPECT_EQ(c.admittance.mass_kg, (AxisValues{12.0, 12.0, 12.0}));  // AGR §3.1
  EXPECT_EQ(c.admittance.damping_ns_per_m, (AxisValues{70.0, 70.0, 70.0}));
  EXPECT_EQ(c.admittance.rotation.mass_kgm2, 0.02);  // THMS §V-B
  EXPECT_EQ(c.admittance.rotation.damping_nms_per_rad, 4.0);
  EXPECT_EQ(c.admittance.rotation.stiffness_nm_per_rad, 40.0);
  EXPECT_EQ(c.assistance.blend_time_s, 0.02);
  EXPECT_EQ(c.assistance.transportation.damping_ns_per_m, (AxisValues{30.0, 30.0, 30.0}));
  EXPECT_EQ(c.assistance.transportation.human_force_scale, (AxisValues{1.0, 1.0, 0.1}));
  EXPECT_EQ(c.assistance.positioning.human_force_scale, (AxisValues{2.0, 2.0, 0.1}));
  EXPECT_EQ(c.assistance.carrying.field.diameter_m, 0.12);
  EXPECT_EQ(c.assistance.carrying.field.stiffness_n_per_m, 200.0);
  EXPECT_EQ(c.assistance.carrying.field.damping_ns_per_m, 25.0);
  EXPECT_EQ(c.assistance.carrying.velocity_scale, 1.5);
  EXPECT_EQ(c.assistance.carrying.mass_reduction_mode, MassReductionMode::by);
  EXPECT_EQ(c.assistance.carrying.mass_kg, (AxisValues{2.0, 2.0, 2.0}));
  EXPECT_EQ(c.assistance.carrying.damping_ns_per_m, (AxisValues{50.0, 50.0, 50.0}));
}

TEST(ConfigControl, ShippedFiles) {
  const Configuration hard = load_configuration(shipped_config("hard_drive.yaml"));
  EXPECT_EQ(hard.control, ControlParameters{});  // every value written out = the seed default
  const Configuration slide = load_configuration(shipped_config("sliding_object_1dof.yaml"));
  EXPECT_EQ(slide.control.assistance.task_assistance.positioning, AssistanceLaw::static_friction);
  EXPECT_EQ(slide.control.assistance.task_assistance.transportation, AssistanceLaw::none);
  EXPECT_EQ(slide.control.assistance.task_assistance.carrying, AssistanceLaw::none);
  EXPECT_EQ(slide.control.assistance.static_friction.gain, 1.0);
  // OIR §3: the admittance renders the 3 kg object without viscous friction.
  EXPECT_EQ(slide.control.admittance.mass_kg, (AxisValues{3.0, 3.0, 3.0}));
  EXPECT_EQ(slide.control.admittance.damping_ns_per_m, (AxisValues{0.0, 0.0, 0.0}));
}

TEST(ConfigControl, CarryingIsCheckedOnlyWhenATaskSelectsIt) {
  const std::string nominal = "  admittance: {mass_kg: 3, damping_ns_per_m: 0}\n";
  EXPECT_TRUE(inline_errors("scenario: {name: hard_drive}\ncontrol:\n" + nominal +
                            "  assistance: {task_assistance: {carrying: none}}\n")
                  .empty());
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\ncontrol:\n" + nominal +
                            "  assistance: {task_assistance: {carrying: none, positioning: "
                            "carrying}}\n"),
              ElementsAre("inline.yaml:4:15: control.assistance.carrying.damping_ns_per_m: "
                          "expected d_a <= control.admittance.damping_ns_per_m on every axis (D_n "
                          "− d_a >= 0; x axis: D_n = 0 Ns/m), got 50 Ns/m"));
}

TEST(ConfigControl, ScalarOrPerAxisValuesAndRoundTrip) {
  Configuration c = load_configuration_from_string(
      "scenario: {name: hard_drive}\n"
      "control:\n"
      "  admittance: {mass_kg: [12, 11.5, 8], damping_ns_per_m: 60,\n"
      "               rotation: {mass_kgm2: 0.05, damping_nms_per_rad: 0, "
      "stiffness_nm_per_rad: 10}}\n"
      "  assistance:\n"
      "    blend_time_s: 0.05\n"
      "    task_assistance: {transportation: none, positioning: static_friction}\n"
      "    transportation: {damping_ns_per_m: [10, 20, 30], human_force_scale: 0.5}\n"
      "    carrying:\n"
      "      field: {diameter_m: 0.2, stiffness_n_per_m: 100, damping_ns_per_m: 0, "
      "capture_band_m: 0}\n"
      "      velocity_scale: 2\n"
      "      mass_reduction_mode: to\n"
      "      mass_reduction_sites: slave\n"
      "      mass_kg: [2, 2, 3]\n"
      "      damping_ns_per_m: 40\n"
      "    static_friction: {gain: 0.5, velocity_threshold_m_per_s: 0.01}\n",
      "inline.yaml");
  const ControlParameters& p = c.control;
  EXPECT_EQ(p.admittance.mass_kg, (AxisValues{12.0, 11.5, 8.0}));
  EXPECT_EQ(p.admittance.damping_ns_per_m, (AxisValues{60.0, 60.0, 60.0}));
  EXPECT_EQ(p.admittance.rotation.damping_nms_per_rad, 0.0);
  EXPECT_EQ(p.assistance.transportation.human_force_scale, (AxisValues{0.5, 0.5, 0.5}));
  EXPECT_EQ(p.assistance.positioning, (ConstrainedAssistanceParameters{{30, 30, 30}, {2, 2, 0.1}}));
  EXPECT_EQ(p.assistance.carrying.mass_reduction_mode, MassReductionMode::to);
  EXPECT_EQ(p.assistance.carrying.mass_reduction_sites, ReductionSites::slave);
  EXPECT_EQ(p.assistance.carrying.mass_kg, (AxisValues{2.0, 2.0, 3.0}));
  EXPECT_EQ(p.assistance.static_friction.velocity_threshold_m_per_s, 0.01);

  TempDir dir;
  const auto file = dir.write("resolved.yaml", to_yaml(c));
  EXPECT_EQ(load_configuration(file), c);
}

TEST(ConfigControl, AdmittanceRanges) {
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control: {admittance: {mass_kg: 0}}\n"),
              ElementsAre("inline.yaml:2:33: control.admittance.mass_kg: expected a number > 0, "
                          "got 0"));
  EXPECT_THAT(
      inline_errors("scenario: {name: hard_drive}\n"
                    "control: {admittance: {mass_kg: [12, -1, 12], rotation: {mass_kgm2: 0, "
                    "damping_nms_per_rad: -1, stiffness_nm_per_rad: 0}}}\n"),
      ElementsAre(
          "inline.yaml:2:38: control.admittance.mass_kg[1]: expected a number > 0, got -1",
          "inline.yaml:2:69: control.admittance.rotation.mass_kgm2: expected a number > 0, got 0",
          "inline.yaml:2:93: control.admittance.rotation.damping_nms_per_rad: expected a number "
          ">= 0, got -1",
          "inline.yaml:2:119: control.admittance.rotation.stiffness_nm_per_rad: expected a "
          "number > 0, got 0"));
}

TEST(ConfigControl, PerAxisValuesNeedThreeNumbers) {
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control: {admittance: {damping_ns_per_m: [70, 70]}}\n"),
              ElementsAre("inline.yaml:2:42: control.admittance.damping_ns_per_m: expected a "
                          "sequence of 3 numbers each >= 0, got a sequence of 2 elements"));
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control: {admittance: {damping_ns_per_m: {x: 1}}}\n"),
              ElementsAre("inline.yaml:2:42: control.admittance.damping_ns_per_m: expected a "
                          "number >= 0 or a sequence of 3 such numbers (x, y, z), got a map"));
}

TEST(ConfigControl, BlendTimeIsAtLeastOnePeriod) {
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control: {assistance: {blend_time_s: 0.0005}}\n"),
              ElementsAre("inline.yaml:2:38: control.assistance.blend_time_s: expected a number "
                          "in [0.001, 10], got 0.0005"));
}

TEST(ConfigControl, CarryingReductionMustLeaveAPositiveMassAndNonNegativeDamping) {
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control:\n"
                            "  assistance:\n"
                            "    carrying: {mass_kg: 12}\n"),
              ElementsAre("inline.yaml:4:25: control.assistance.carrying.mass_kg: expected m_a < "
                          "control.admittance.mass_kg on every axis (M_n − m_a > 0; x axis: M_n = "
                          "12 kg), got 12 kg"));
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control:\n"
                            "  assistance:\n"
                            "    carrying: {damping_ns_per_m: [50, 80, 50]}\n"),
              ElementsAre("inline.yaml:4:34: control.assistance.carrying.damping_ns_per_m: "
                          "expected d_a <= control.admittance.damping_ns_per_m on every axis (D_n "
                          "− d_a >= 0; y axis: D_n = 70 Ns/m), got 80 Ns/m"));
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control:\n"
                            "  assistance:\n"
                            "    carrying: {mass_reduction_mode: to, mass_kg: 0}\n"),
              ElementsAre("inline.yaml:4:50: control.assistance.carrying.mass_kg: expected m_a > "
                          "0 on every axis (mass_reduction_mode: to sets M = m_a; x axis), got 0 "
                          "kg"));
}

TEST(ConfigControl, DefaultReductionIsCheckedAgainstANonDefaultNominalMass) {
  // No carrying map in the file: the default m_a = 2 kg no longer fits M_n = 1.5 kg.
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control:\n"
                            "  admittance: {mass_kg: 1.5}\n"),
              ElementsAre("inline.yaml:3:3: control.assistance.carrying.mass_kg: expected m_a < "
                          "control.admittance.mass_kg on every axis (M_n − m_a > 0; x axis: M_n = "
                          "1.5 kg), got 2 kg"));
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control:\n"
                            "  admittance: {mass_kg: 1.5}\n"
                            "  assistance: {blend_time_s: 0.05}\n"),
              ElementsAre("inline.yaml:4:15: control.assistance.carrying.mass_kg: expected m_a < "
                          "control.admittance.mass_kg on every axis (M_n − m_a > 0; x axis: M_n = "
                          "1.5 kg), got 2 kg"));
}

TEST(ConfigControl, PotentialFieldSpringMustBeStableAtTheSampleRate) {
  EXPECT_THAT(
      inline_errors("scenario: {name: hard_drive}\n"
                    "control:\n"
                    "  assistance:\n"
                    "    carrying: {field: {stiffness_n_per_m: 1.0e7}}\n"),
      ElementsAre("inline.yaml:4:15: control.assistance.carrying.field.stiffness_n_per_m: "
                  "expected a stiffness the 1000 Hz discretisation keeps stable: spectral radius "
                  "< 1 for velocity_scale·k_pf = 15000000 N/m on the x axis with the CA mass 10 "
                  "kg and damping 20 Ns/m (more damping or less stiffness), got 10000000 "
                  "(spectral radius 1.321742)"));
  // Without damping the sampled spring is never stable (|z| = 1 + h²k/2M > 1), however soft.
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control:\n"
                            "  assistance:\n"
                            "    carrying: {mass_reduction_mode: to, damping_ns_per_m: 0, field: "
                            "{stiffness_n_per_m: 1000}}\n"),
              ElementsAre(::testing::HasSubstr(
                  "control.assistance.carrying.field.stiffness_n_per_m: expected a stiffness the "
                  "1000 Hz discretisation keeps stable")));
  // The same spring with a little damping is accepted; a lower sample rate tightens the limit.
  EXPECT_TRUE(inline_errors("scenario: {name: hard_drive}\n"
                            "control:\n"
                            "  assistance:\n"
                            "    carrying: {mass_reduction_mode: to, damping_ns_per_m: 2, field: "
                            "{stiffness_n_per_m: 1000}}\n")
                  .empty());
  // k_pf = 10⁴ N/m is stable at 1 kHz (ρ = 0.99938) but not at 100 Hz (ρ = 1.0267).
  const std::string stiff =
      "control: {assistance: {blend_time_s: 0.05, carrying: {field: {stiffness_n_per_m: 1e4}}}}\n";
  EXPECT_TRUE(inline_errors("scenario: {name: hard_drive}\n" + stiff).empty());
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive, sample_rate_hz: 100}\n" + stiff),
              ElementsAre(::testing::HasSubstr("(spectral radius 1.026745)")));
}

TEST(ConfigControl, AssistanceRangesNamesAndKeys) {
  EXPECT_THAT(
      inline_errors("scenario: {name: hard_drive}\n"
                    "control:\n"
                    "  assistance:\n"
                    "    task_assistance: {positioning: friction}\n"
                    "    transportation: {human_force_scale: [1, 1, 11]}\n"
                    "    static_friction: {gain: -1, velocity_threshold_m_per_s: -0.1}\n"
                    "    carrying: {mass_reduction_mode: from, velocity_scale: 0, field: "
                    "{diameter_m: 0, capture_band_m: -1}}\n"),
      ElementsAre(
          "inline.yaml:4:36: control.assistance.task_assistance.positioning: expected one "
          "of none, transportation, positioning, carrying or static_friction, got "
          "'friction'",
          "inline.yaml:5:48: control.assistance.transportation.human_force_scale[2]: "
          "expected a number in [0, 10], got 11",
          "inline.yaml:7:82: control.assistance.carrying.field.diameter_m: expected a "
          "number > 0, got 0",
          "inline.yaml:7:101: control.assistance.carrying.field.capture_band_m: expected "
          "a number >= 0, got -1",
          "inline.yaml:7:59: control.assistance.carrying.velocity_scale: expected a "
          "number in (0, 10], got 0",
          "inline.yaml:7:37: control.assistance.carrying.mass_reduction_mode: expected "
          "by or to, got 'from'",
          "inline.yaml:6:29: control.assistance.static_friction.gain: expected a number "
          "in [0, 10], got -1",
          "inline.yaml:6:61: control.assistance.static_friction.velocity_threshold_m_per_s: "
          "expected a number >= 0, got -0.1"));
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control:\n"
                            "  assistance:\n"
                            "    carrying: {mass_reduction_site: slave}\n"),
              ElementsAre("inline.yaml:4:16: control.assistance.carrying.mass_reduction_site: "
                          "expected one of the keys field, velocity_scale, mass_reduction_mode, "
                          "mass_reduction_sites, mass_kg, damping_ns_per_m, got unknown key "
                          "'mass_reduction_site' (did you mean 'mass_reduction_sites'?)"));
}

// control.assistance.forced (teleassist simulate --assistance): auto by default, the four
// names read and written back, anything else named with the expected values.
TEST(ConfigControl, ForcedAssistance) {
  EXPECT_EQ(AssistanceParameters{}.forced, ForcedAssistance::automatic);
  for (const auto& [value, name] :
       {std::pair{ForcedAssistance::automatic, "auto"}, std::pair{ForcedAssistance::none, "none"},
        std::pair{ForcedAssistance::transportation, "transportation"},
        std::pair{ForcedAssistance::positioning, "positioning"},
        std::pair{ForcedAssistance::carrying, "carrying"}}) {
    const auto c = load_configuration_from_string(
        std::string("scenario: {name: hard_drive}\ncontrol: {assistance: {forced: ") + name +
            "}}\n",
        "inline.yaml");
    EXPECT_EQ(c.control.assistance.forced, value);
    EXPECT_EQ(load_configuration_from_string(to_yaml(c), "again.yaml").control, c.control);
  }
  EXPECT_THAT(inline_errors("scenario: {name: hard_drive}\n"
                            "control: {assistance: {forced: static_friction}}\n"),
              ElementsAre("inline.yaml:2:32: control.assistance.forced: expected one of auto, "
                          "none, transportation, positioning or carrying, got "
                          "'static_friction'"));
}

TEST(ConfigControl, ErrorsInAFileNameTheFile) {
  TempDir dir;
  const auto file = dir.write("bad.yaml",
                              "scenario: {name: hard_drive}\n"
                              "control: {admittance: {rotation: {stiffness_nm_per_rad: -40}}}\n");
  const ConfigErrors errors = test::load_errors(file);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors.errors()[0].file(), file.string());
  EXPECT_EQ(errors.errors()[0].key_path(), "control.admittance.rotation.stiffness_nm_per_rad");
  EXPECT_EQ(std::string(errors.errors()[0].what()),
            file.string() +
                ":2:57: control.admittance.rotation.stiffness_nm_per_rad: expected a number > 0, "
                "got -40");
}

}  // namespace
}  // namespace teleassist::config
