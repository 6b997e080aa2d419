// control.assistance.forced through ControlCycle::step (docs/simulation.md "Forced assistance"):
// a forced task fixes the law while an object is held, whatever the label (fresh, stale, any
// task), none while not; `none` never assists; `auto` follows the label. The classification and
// the correction still run and are reported.
#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <string>

#include "control_cycle_test_support.hpp"
#include "teleassist/rt_core/assistance.hpp"
#include "teleassist/rt_core/control_cycle.hpp"

namespace teleassist::rt_core {
namespace {

using classifier::Task;
using config::AssistanceLaw;
using config::ForcedAssistance;
using test_support::TrivialPlant;

struct Forced {
  explicit Forced(ForcedAssistance forced, const char* file = nullptr)
      : c(file ? test_support::load_config(file) : test_support::hard_drive_config()) {
    c.control.assistance.forced = forced;
    cycle = std::make_unique<ControlCycle>(c);
    plant = std::make_unique<TrivialPlant>(c);
    plant->run(*cycle, 10);
  }
  // Runs `cycles` with the given label and grasp, noting every active law seen.
  void run(Task first, Task second, LabelStatus status, bool grasp, int cycles) {
    plant->in.label = {first, second, status};
    plant->in.operator_input.grasp = grasp;
    for (int k = 0; k < cycles; ++k) {
      (void)plant->cycle(*cycle);
      laws_seen[static_cast<std::size_t>(plant->out.assistance)] = true;
    }
  }
  void clear() { laws_seen = {}; }
  [[nodiscard]] int distinct_laws() const {
    int n = 0;
    for (bool b : laws_seen) n += b ? 1 : 0;
    return n;
  }
  config::Configuration c;
  std::unique_ptr<ControlCycle> cycle;
  std::unique_ptr<TrivialPlant> plant;
  std::array<bool, config::kAssistanceLawCount> laws_seen{};
};

TEST(ControlCycleForcedAssistance, ForcedTaskIsConstantWhileGraspedWhateverTheLabel) {
  const struct {
    ForcedAssistance forced;
    AssistanceLaw law;
  } cases[] = {{ForcedAssistance::transportation, AssistanceLaw::transportation},
               {ForcedAssistance::positioning, AssistanceLaw::positioning},
               {ForcedAssistance::carrying, AssistanceLaw::carrying}};
  for (const auto& k : cases) {
    SCOPED_TRACE(std::string(config::to_string(k.forced)));
    Forced f(k.forced);
    f.run(Task::idle, Task::idle, LabelStatus::fresh, true, 30);  // the blend to the forced law
    ASSERT_EQ(f.plant->out.assistance, k.law);
    ASSERT_DOUBLE_EQ(f.plant->out.blend_weight, 1.0);
    f.clear();
    for (Task t : {Task::transportation, Task::positioning, Task::carrying, Task::idle}) {
      f.run(t, Task::idle, LabelStatus::fresh, true, 40);
      EXPECT_EQ(f.plant->out.raw_task, t);  // the classification is still reported
      EXPECT_DOUBLE_EQ(f.plant->out.blend_weight, 1.0);
    }
    f.run(Task::carrying, Task::idle, LabelStatus::stale, true, 40);
    f.run(Task::carrying, Task::idle, LabelStatus::invalid, true, 40);
    EXPECT_EQ(f.distinct_laws(), 1);
    EXPECT_TRUE(f.laws_seen[static_cast<std::size_t>(k.law)]);
    EXPECT_EQ(f.plant->out.safety_state, SafetyState::running);
    // Released: none (after the blend), grasped again: the forced law.
    f.run(Task::transportation, Task::idle, LabelStatus::fresh, false, 30);
    EXPECT_EQ(f.plant->out.assistance, AssistanceLaw::none);
    f.run(Task::idle, Task::idle, LabelStatus::fresh, true, 30);
    EXPECT_EQ(f.plant->out.assistance, k.law);
  }
}

TEST(ControlCycleForcedAssistance, ForcedNoneNeverAssists) {
  Forced f(ForcedAssistance::none);
  for (Task t : {Task::transportation, Task::positioning, Task::carrying}) {
    f.run(t, Task::idle, LabelStatus::fresh, true, 40);
    EXPECT_EQ(f.plant->out.raw_task, t);
  }
  EXPECT_EQ(f.distinct_laws(), 1);
  EXPECT_TRUE(f.laws_seen[static_cast<std::size_t>(AssistanceLaw::none)]);
}

TEST(ControlCycleForcedAssistance, AutoFollowsTheLabel) {
  Forced f(ForcedAssistance::automatic);
  f.run(Task::positioning, Task::idle, LabelStatus::fresh, true, 30);
  EXPECT_EQ(f.plant->out.assistance, AssistanceLaw::positioning);
  f.run(Task::carrying, Task::idle, LabelStatus::fresh, true, 30);
  EXPECT_EQ(f.plant->out.assistance, AssistanceLaw::carrying);
}

// 1-DOF (OIR): the forced task goes through task_assistance, so forcing positioning is the
// static friction compensation and forcing transportation is no assistance.
TEST(ControlCycleForcedAssistance, ForcedTaskUsesTheTaskAssistanceMap) {
  Forced pos(ForcedAssistance::positioning, "sliding_object_1dof.yaml");
  pos.run(Task::transportation, Task::positioning, LabelStatus::fresh, true, 30);
  EXPECT_EQ(pos.plant->out.assistance, AssistanceLaw::static_friction);
  Forced tr(ForcedAssistance::transportation, "sliding_object_1dof.yaml");
  tr.run(Task::positioning, Task::transportation, LabelStatus::fresh, true, 30);
  EXPECT_EQ(tr.plant->out.assistance, AssistanceLaw::none);
}

TEST(ControlCycleForcedAssistance, SelectedLawTable) {
  const config::TaskAssistanceParameters map;
  EXPECT_EQ(selected_law(Task::carrying, true, ForcedAssistance::automatic, map),
            AssistanceLaw::carrying);
  EXPECT_EQ(selected_law(Task::idle, true, ForcedAssistance::transportation, map),
            AssistanceLaw::transportation);
  EXPECT_EQ(selected_law(Task::carrying, false, ForcedAssistance::transportation, map),
            AssistanceLaw::none);
  EXPECT_EQ(selected_law(Task::carrying, true, ForcedAssistance::none, map), AssistanceLaw::none);
}

}  // namespace
}  // namespace teleassist::rt_core
