#include "spray/telemetry_tool/command_parse.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace spray::daemon {
namespace {

using Kind = OperatorCommand::Kind;

std::string error_of(std::string_view k, std::string_view v) {
  try {
    parse_command(k, v);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(CommandParse, EveryKind) {
  auto c = parse_command("target-rate", "250");
  EXPECT_EQ(c.kind, Kind::TargetRate);
  EXPECT_EQ(c.value, 250);
  c = parse_command("spray", "off");
  EXPECT_EQ(c.kind, Kind::SprayOnOff);
  EXPECT_EQ(c.value, 0);
  EXPECT_EQ(parse_command("spray", "on").value, 1);
  c = parse_command("controller", "smc1");
  EXPECT_EQ(c.kind, Kind::SelectController);
  EXPECT_STREQ(c.controller.data(), "smc1");
  c = parse_command("manual-pressure", "3.5");
  EXPECT_EQ(c.kind, Kind::ManualPressure);
  EXPECT_EQ(c.value, 3.5);
  EXPECT_EQ(parse_command("auto-rate", "on").kind, Kind::AutoRate);
  EXPECT_EQ(parse_command("sections", "0x0f").sections_mask, 15u);
  EXPECT_EQ(parse_command("sections", "0b101").sections_mask, 5u);
  EXPECT_EQ(parse_command("sections", "7").sections_mask, 7u);
  EXPECT_EQ(parse_command("sections", "7").sequence, 0u);
}

TEST(CommandParse, BadInputNamesKindAndValue) {
  EXPECT_EQ(error_of("target-rate", "fast"), "--send target-rate: 'fast' is not a number");
  EXPECT_EQ(error_of("spray", "maybe"), "--send spray: 'maybe' must be on or off");
  EXPECT_EQ(error_of("sections", "0xzz"), "--send sections: '0xzz' is not a mask (decimal, 0x.. or 0b..)");
  EXPECT_EQ(error_of("controller", std::string(30, 'c')), "--send controller: name must be 1-23 characters");
  EXPECT_NE(error_of("warp", "9").find("unknown kind 'warp'"), std::string::npos);
  EXPECT_EQ(error_of("manual-pressure", "nan"), "--send manual-pressure: 'nan' is not a number");
}

}  // namespace
}  // namespace spray::daemon
