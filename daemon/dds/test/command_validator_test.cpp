#include "spray/dds/command_validator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "spray/dds/sample_conversion.hpp"

namespace spray::daemon {
namespace {

using Kind = OperatorCommand::Kind;

CommandLimits limits() {
  CommandLimits l;
  l.target_rate_min_lpha = 20;
  l.target_rate_max_lpha = 600;
  l.nozzle_pressure_min_bar = 1;
  l.nozzle_pressure_max_bar = 6;
  l.pressure_hard_limit_bar = 7;
  l.section_count = 4;
  l.controllers = {"pi", "smc1", "smc2"};
  return l;
}

OperatorCommand cmd(Kind k, double v, uint32_t seq = 7) {
  OperatorCommand c;
  c.kind = k;
  c.value = v;
  c.sequence = seq;
  return c;
}

OperatorCommand controller_cmd(std::string_view name) {
  OperatorCommand c = cmd(Kind::SelectController, 0);
  for (std::size_t i = 0; i < name.size() && i < c.controller.size(); ++i) c.controller[i] = name[i];
  return c;
}

std::string reason(const CommandResult& r) { return r.reason.data(); }

TEST(CommandValidator, AcceptsInRangeCommandsWithOkAndEchoesSequence) {
  const CommandValidator v(limits());
  for (const auto& c : {cmd(Kind::TargetRate, 250, 42), cmd(Kind::TargetRate, 20, 42),
                        cmd(Kind::TargetRate, 600, 42), cmd(Kind::SprayOnOff, 1, 42),
                        cmd(Kind::SprayOnOff, 0, 42), cmd(Kind::ManualPressure, 3.5, 42),
                        cmd(Kind::AutoRate, 1, 42)}) {
    const auto r = v.validate(c);
    EXPECT_TRUE(r.accepted) << reason(r);
    EXPECT_EQ(r.sequence, 42u);
    EXPECT_EQ(reason(r), "ok");
  }
  EXPECT_TRUE(v.validate(controller_cmd("smc1")).accepted);
  OperatorCommand s = cmd(Kind::Sections, 0);
  s.sections_mask = 0xf;
  EXPECT_TRUE(v.validate(s).accepted);
}

TEST(CommandValidator, RejectsTargetRateOutsideLimits) {
  const CommandValidator v(limits());
  auto r = v.validate(cmd(Kind::TargetRate, 900));
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.sequence, 7u);
  EXPECT_EQ(reason(r), "target_rate 900 L/ha outside [20, 600]");
  r = v.validate(cmd(Kind::TargetRate, 5000));
  EXPECT_EQ(reason(r), "target_rate 5000 L/ha outside [20, 600]");
  r = v.validate(cmd(Kind::TargetRate, 19.5));
  EXPECT_EQ(reason(r), "target_rate 19.5 L/ha outside [20, 600]");
  r = v.validate(cmd(Kind::TargetRate, std::nan("")));
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(reason(r), "target_rate nan L/ha is not finite");
}

TEST(CommandValidator, RejectsManualPressureAboveHardLimitBeforeWindow) {
  const CommandValidator v(limits());
  EXPECT_EQ(reason(v.validate(cmd(Kind::ManualPressure, 8))), "manual_pressure 8 bar above hard limit 7 bar");
  EXPECT_EQ(reason(v.validate(cmd(Kind::ManualPressure, 6.5))),
            "manual_pressure 6.5 bar outside nozzle window [1, 6]");
  EXPECT_EQ(reason(v.validate(cmd(Kind::ManualPressure, 0.5))),
            "manual_pressure 0.5 bar outside nozzle window [1, 6]");
  EXPECT_FALSE(v.validate(cmd(Kind::ManualPressure, INFINITY)).accepted);
}

TEST(CommandValidator, RejectsNonBooleanSprayAndAutoRate) {
  const CommandValidator v(limits());
  EXPECT_EQ(reason(v.validate(cmd(Kind::SprayOnOff, 2))), "spray value 2 must be 0 (off) or 1 (on)");
  EXPECT_EQ(reason(v.validate(cmd(Kind::AutoRate, 0.5))),
            "auto_rate value 0.5 must be 0 (off) or 1 (on)");
}

TEST(CommandValidator, RejectsUnknownEmptyAndUnterminatedControllerNames) {
  const CommandValidator v(limits());
  EXPECT_EQ(reason(v.validate(controller_cmd("fuzzy"))),
            "controller 'fuzzy' unknown (known: pi, smc1, smc2)");
  EXPECT_EQ(reason(v.validate(controller_cmd(""))), "controller name empty");
  OperatorCommand c = controller_cmd("");
  c.controller.fill('x');
  EXPECT_EQ(reason(v.validate(c)), "controller name longer than 23 characters");
}

TEST(CommandValidator, RejectsSectionBitsBeyondSectionCount) {
  const CommandValidator v(limits());
  OperatorCommand c = cmd(Kind::Sections, 0);
  c.sections_mask = 0x1f;
  EXPECT_EQ(reason(v.validate(c)), "sections mask 0x1f has bits beyond 4 sections");
}

TEST(CommandValidator, SixtyFourSectionsTakeEveryBit) {
  CommandLimits l = limits();
  l.section_count = 64;
  const CommandValidator v64(l);
  OperatorCommand c = cmd(Kind::Sections, 0);
  c.sections_mask = ~uint64_t{0};
  EXPECT_TRUE(v64.validate(c).accepted);
  l.section_count = 63;
  const CommandValidator v63(l);
  EXPECT_EQ(reason(v63.validate(c)), "sections mask 0xffffffffffffffff has bits beyond 63 sections");
}

TEST(CommandValidator, RejectsUnknownKind) {
  const CommandValidator v(limits());
  const auto r = v.validate(cmd(static_cast<Kind>(9), 1));
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(reason(r), "command kind 9 unknown");
}

TEST(CommandValidator, LongReasonIsTruncatedAndTerminated) {
  CommandLimits l = limits();
  l.controllers.assign(10, "a_rather_long_name_1234");
  const CommandValidator v(l);
  const auto r = v.validate(controller_cmd("nope"));
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason.back(), '\0');
  EXPECT_EQ(reason(r).size(), r.reason.size() - 1);
}

TEST(CommandValidator, InconsistentLimitsThrowNamingTheField) {
  auto expect_throw = [](CommandLimits l, const std::string& field) {
    try {
      CommandValidator v(std::move(l));
      ADD_FAILURE() << "no throw for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  CommandLimits l = limits();
  l.target_rate_max_lpha = 10;
  expect_throw(l, "limits.target_rate_max_lpha");
  l = limits();
  l.pressure_hard_limit_bar = 5;
  expect_throw(l, "limits.pressure_hard_limit_bar");
  l = limits();
  l.nozzle_pressure_max_bar = 0.5;
  expect_throw(l, "limits.nozzle_pressure_max_bar");
  l = limits();
  l.controllers.clear();
  expect_throw(l, "limits.controllers");
  l = limits();
  l.section_count = 65;
  expect_throw(l, "limits.section_count");
}

// field job: time-tagged commands are checked as their plain kinds.
TEST(CommandValidator, TimedSectionsAndRateAreRangeChecked) {
  const CommandValidator v(limits());
  OperatorCommand s = cmd(Kind::SectionsAt, 0);
  s.at_ns = 1'000'000'000;
  s.sections_mask = 0xF;
  EXPECT_TRUE(v.validate(s).accepted);
  s.sections_mask = 0x1F;  // a fifth section on a 4-section boom
  EXPECT_FALSE(v.validate(s).accepted);
  EXPECT_TRUE(v.validate(cmd(Kind::TargetRateAt, 180)).accepted);
  const CommandResult r = v.validate(cmd(Kind::TargetRateAt, 700));
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(reason(r).find("target_rate_at 700 L/ha outside"), std::string::npos) << reason(r);
}

}  // namespace
}  // namespace spray::daemon

