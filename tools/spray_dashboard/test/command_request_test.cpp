#include "spray/dashboard/command_request.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace spray::dashboard {
namespace {

using Kind = daemon::OperatorCommand::Kind;

TEST(CommandRequest, MapsEachFieldToItsCommand) {
  auto c = parse_command_request(R"({"target_rate_lpha": 250})");
  EXPECT_EQ(c.kind, Kind::TargetRate);
  EXPECT_EQ(c.value, 250.0);
  EXPECT_EQ(c.sequence, 0u);
  c = parse_command_request(R"({"spray_on": false})");
  EXPECT_EQ(c.kind, Kind::SprayOnOff);
  EXPECT_EQ(c.value, 0.0);
  c = parse_command_request(R"({"sections_mask": 11})");
  EXPECT_EQ(c.kind, Kind::Sections);
  EXPECT_EQ(c.sections_mask, 11u);
  c = parse_command_request(R"({"manual_pressure_bar": 3.5})");
  EXPECT_EQ(c.kind, Kind::ManualPressure);
  EXPECT_EQ(c.value, 3.5);
  c = parse_command_request(R"({"auto_rate": true})");
  EXPECT_EQ(c.kind, Kind::AutoRate);
  EXPECT_EQ(c.value, 1.0);
  c = parse_command_request(R"({"controller": "fuzzy-pid"})");
  EXPECT_EQ(c.kind, Kind::SelectController);
  EXPECT_STREQ(c.controller.data(), "fuzzy-pid");
}

// Out-of-range values pass: the daemon's validator decides, and its reason is what is shown.
TEST(CommandRequest, LeavesRangesToTheDaemon) {
  EXPECT_EQ(parse_command_request(R"({"target_rate_lpha": 90000})").value, 90000.0);
  EXPECT_EQ(parse_command_request(R"({"sections_mask": 4294967296})").sections_mask, 0x1'0000'0000u);
  EXPECT_EQ(parse_command_request(R"({"sections_mask": 18446744073709551615})").sections_mask, ~uint64_t{0});
  // The page sends hex strings: 64 sections do not fit a JavaScript number.
  EXPECT_EQ(parse_command_request(R"({"sections_mask": "0x8000000000000001"})").sections_mask,
            0x8000'0000'0000'0001u);
  EXPECT_EQ(parse_command_request(R"({"sections_mask": "0XaB"})").sections_mask, 0xABu);
}

std::string error_of(const std::string& body) {
  try {
    parse_command_request(body);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(CommandRequest, RefusesBadShapesWithAMessageNamingTheField) {
  EXPECT_EQ(error_of("not json"), "body: not valid JSON");
  EXPECT_EQ(error_of("[1]"), "body: must be a JSON object");
  EXPECT_NE(error_of("{}").find("exactly one of"), std::string::npos);
  EXPECT_NE(error_of(R"({"spray_on":true,"target_rate_lpha":1})").find("exactly one"), std::string::npos);
  EXPECT_NE(error_of(R"({"valve_v": 12})").find("unknown field 'valve_v'"), std::string::npos);
  EXPECT_EQ(error_of(R"({"target_rate_lpha": "250"})"), "target_rate_lpha: must be a number");
  EXPECT_EQ(error_of(R"({"spray_on": 1})"), "spray_on: must be true or false");
  const std::string mask_error =
      R"(sections_mask: must be an integer in [0, 18446744073709551615] or a "0x" hex string)";
  for (const char* bad : {R"({"sections_mask": -1})", R"({"sections_mask": 1.5})",
                          R"({"sections_mask": 18446744073709551616})", R"({"sections_mask": "7"})",
                          R"({"sections_mask": "0x"})", R"({"sections_mask": "0x1g"})",
                          R"({"sections_mask": "0x10000000000000000"})", R"({"sections_mask": true})"})
    EXPECT_EQ(error_of(bad), mask_error) << bad;
  EXPECT_EQ(error_of(R"({"controller": ""})"), "controller: name must be 1-23 characters");
  EXPECT_EQ(error_of(R"({"controller": "abcdefghijklmnopqrstuvwxyz"})"), "controller: name must be 1-23 characters");
}

}  // namespace
}  // namespace spray::dashboard
