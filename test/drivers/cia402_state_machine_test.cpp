// CiA 402 statusword masks, controlword commands and device transitions.
#include <gtest/gtest.h>

#include "teleassist/drivers/cia402.hpp"

namespace teleassist::drivers::cia402 {
namespace {

TEST(Cia402Statusword, StandardMasks) {
  // Typical words seen on real drives (bit 9 remote, bit 10/12 set, warning bit …).
  EXPECT_EQ(decode_statusword(0x0000), State::not_ready_to_switch_on);
  EXPECT_EQ(decode_statusword(0x0020), State::not_ready_to_switch_on);  // bit 5 is "x"
  EXPECT_EQ(decode_statusword(0x0250), State::switch_on_disabled);
  EXPECT_EQ(decode_statusword(0x0270), State::switch_on_disabled);
  EXPECT_EQ(decode_statusword(0x0231), State::ready_to_switch_on);
  EXPECT_EQ(decode_statusword(0x0233), State::switched_on);
  EXPECT_EQ(decode_statusword(0x1637), State::operation_enabled);
  EXPECT_EQ(decode_statusword(0x02B7), State::operation_enabled);  // warning bit
  EXPECT_EQ(decode_statusword(0x0217), State::quick_stop_active);
  EXPECT_EQ(decode_statusword(0x021F), State::fault_reaction_active);
  EXPECT_EQ(decode_statusword(0x003F), State::fault_reaction_active);
  EXPECT_EQ(decode_statusword(0x0218), State::fault);
  EXPECT_EQ(decode_statusword(0x0238), State::fault);
  // No pattern of Table 30.
  EXPECT_EQ(decode_statusword(0x0041), State::unknown);
  EXPECT_EQ(decode_statusword(0x0001), State::unknown);
  for (const State s : {State::not_ready_to_switch_on, State::switch_on_disabled,
                        State::ready_to_switch_on, State::switched_on, State::operation_enabled,
                        State::quick_stop_active, State::fault_reaction_active, State::fault}) {
    EXPECT_EQ(decode_statusword(statusword_bits(s)), s) << to_string(s);
  }
}

TEST(Cia402Controlword, Commands) {
  EXPECT_EQ(decode_controlword(cw::kShutdown), Command::shutdown);
  EXPECT_EQ(decode_controlword(cw::kSwitchOnCmd), Command::switch_on);
  EXPECT_EQ(decode_controlword(cw::kEnableOperationCmd), Command::enable_operation);
  EXPECT_EQ(decode_controlword(cw::kQuickStopCmd), Command::quick_stop);
  EXPECT_EQ(decode_controlword(0x0000), Command::disable_voltage);
  EXPECT_EQ(decode_controlword(0x000D), Command::disable_voltage);  // bit 1 low wins
  EXPECT_EQ(decode_controlword(0x000A), Command::quick_stop);
  EXPECT_EQ(decode_controlword(0x008F), Command::enable_operation);  // bit 7 is the edge only
  EXPECT_EQ(decode_controlword(0x000E), Command::shutdown);
  EXPECT_TRUE(fault_reset_edge(0x0000, 0x0080));
  EXPECT_FALSE(fault_reset_edge(0x0080, 0x0080));
  EXPECT_FALSE(fault_reset_edge(0x0080, 0x0000));
}

TEST(Cia402Transitions, FigureTwenty) {
  EXPECT_EQ(transition(State::switch_on_disabled, Command::shutdown), State::ready_to_switch_on);
  EXPECT_EQ(transition(State::switch_on_disabled, Command::enable_operation),
            State::switch_on_disabled);  // no skipping
  EXPECT_EQ(transition(State::ready_to_switch_on, Command::switch_on), State::switched_on);
  EXPECT_EQ(transition(State::switched_on, Command::enable_operation), State::operation_enabled);
  EXPECT_EQ(transition(State::operation_enabled, Command::switch_on), State::switched_on);
  EXPECT_EQ(transition(State::operation_enabled, Command::shutdown), State::ready_to_switch_on);
  EXPECT_EQ(transition(State::operation_enabled, Command::disable_voltage),
            State::switch_on_disabled);
  EXPECT_EQ(transition(State::operation_enabled, Command::quick_stop), State::quick_stop_active);
  EXPECT_EQ(transition(State::quick_stop_active, Command::disable_voltage),
            State::switch_on_disabled);
  EXPECT_EQ(transition(State::quick_stop_active, Command::enable_operation),
            State::operation_enabled);
  EXPECT_EQ(transition(State::switched_on, Command::quick_stop), State::switch_on_disabled);
  EXPECT_EQ(transition(State::fault, Command::enable_operation), State::fault);
}

TEST(Cia402Transitions, MasterWalksUpOneStepPerCycle) {
  State s = State::switch_on_disabled;
  int steps = 0;
  while (s != State::operation_enabled && steps < 10) {
    s = transition(s, decode_controlword(controlword_towards_enabled(s)));
    ++steps;
  }
  EXPECT_EQ(s, State::operation_enabled);
  EXPECT_EQ(steps, 3);
  // From quick stop the way up goes through switch on disabled.
  EXPECT_EQ(transition(State::quick_stop_active,
                       decode_controlword(controlword_towards_enabled(State::quick_stop_active))),
            State::switch_on_disabled);
  EXPECT_EQ(controlword_towards_enabled(State::fault), cw::kDisableVoltage);
}

}  // namespace
}  // namespace teleassist::drivers::cia402
