#include "spray/daemon/controller_bank.hpp"

#include <gtest/gtest.h>

namespace spray::daemon {
namespace {

ControllersConfig rig_a_laws() {
  ControllersConfig c{};
  c.active = "smc2";
  c.pi_split.output_kind = control::OutputKind::MotorVoltage;
  c.gain_scheduled.output_kind = control::OutputKind::MotorVoltage;
  c.pi_split.split.opening.u_min = c.pi_split.split.closing.u_min = -12;
  c.pi_split.split.opening.u_max = c.pi_split.split.closing.u_max = 12;
  c.pi_split.split.opening.kp = c.pi_split.split.closing.kp = 4;
  c.gain_scheduled.u_min = -12;
  c.gain_scheduled.u_max = 12;
  return c;
}

TEST(ControllerBank, BuildsEveryLawThatFitsTheActuator) {
  ControllerBank bank(rig_a_laws(), control::OutputKind::MotorVoltage, /*build_fuzzy=*/false);
  EXPECT_EQ(bank.active().name(), "smc2");
  EXPECT_TRUE(bank.available("pi"));
  EXPECT_TRUE(bank.available("smc1"));
  EXPECT_FALSE(bank.available("fuzzy-pid"));  // not preloaded
  EXPECT_EQ(bank.select("smc1"), "");
  EXPECT_EQ(bank.active().name(), "smc1");
}

TEST(ControllerBank, SelectingAnUnavailableLawKeepsTheActiveOne) {
  ControllerBank bank(rig_a_laws(), control::OutputKind::MotorVoltage, false);
  EXPECT_NE(bank.select("fuzzy-pid").find("preload"), std::string_view::npos);
  EXPECT_EQ(bank.select("no-such-law"), "unknown controller");
  EXPECT_EQ(bank.active().name(), "smc2");
}

TEST(ControllerBank, ApertureRigHasNoSlidingModeLaws) {
  ControllersConfig c{};
  c.active = "gain-scheduled";
  c.pi.output_kind = control::OutputKind::AperturePercent;
  c.pi.u_min = 0;
  c.pi.u_max = 100;
  c.pid.output_kind = control::OutputKind::AperturePercent;
  c.pid.u_min = 0;
  c.pid.u_max = 100;
  ControllerBank bank(c, control::OutputKind::AperturePercent, false);
  EXPECT_FALSE(bank.available("smc2"));
  EXPECT_NE(bank.select("smc2"), "");
  c.active = "smc2";
  EXPECT_THROW(ControllerBank(c, control::OutputKind::AperturePercent, false),
               std::invalid_argument);
}

}  // namespace
}  // namespace spray::daemon
