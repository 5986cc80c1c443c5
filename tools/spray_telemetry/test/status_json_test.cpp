#include "spray/telemetry_tool/status_json.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace spray::daemon {
namespace {

TEST(StatusJson, CarriesOperatingPointFaultsAndLastCommand) {
  spray_rig_Status s{};
  std::strcpy(s.rig_id, "rig-a");
  std::strcpy(s.state_name, "spraying");
  s.fault_count = 2;
  std::strcpy(s.faults[1].name, "pressure_invalid");
  s.faults[1].active = true;
  s.faults[1].count = 4;
  std::strcpy(s.faults[2].name, "not_listed");  // beyond fault_count
  s.target_rate_lpha = 250;
  s.cycles = 10;
  s.last_command.sequence_no = 9;
  s.last_command.accepted = true;
  std::strcpy(s.last_command.reason, "ok");
  const auto j = status_to_json(s);
  EXPECT_EQ(j["rig_id"], "rig-a");
  EXPECT_EQ(j["state"], "spraying");
  ASSERT_EQ(j["faults"].size(), 2u);
  EXPECT_EQ(j["faults"][1]["name"], "pressure_invalid");
  EXPECT_EQ(j["faults"][1]["active"], true);
  EXPECT_EQ(j["faults"][1]["count"], 4);
  EXPECT_EQ(j["operating_point"]["target_rate_lpha"], 250.0);
  EXPECT_EQ(j["loop"]["cycles"], 10);
  EXPECT_EQ(j["last_command"]["sequence"], 9);
  EXPECT_EQ(j["last_command"]["reason"], "ok");
}

TEST(StatusJson, HoldSpeedRangeIsNullWhenUnknown) {
  spray_rig_Status s{};
  s.setpoint_status = 1;
  s.hold_speed_min_mps = std::nan("");
  s.hold_speed_max_mps = 4.5;
  const auto j = status_to_json(s);
  EXPECT_EQ(j["operating_point"]["setpoint_status"], 1);
  EXPECT_TRUE(j["operating_point"]["hold_speed_min_mps"].is_null());
  EXPECT_EQ(j["operating_point"]["hold_speed_max_mps"], 4.5);
}

TEST(StatusJson, JobTotals) {
  spray_rig_Status s{};
  s.job_area_ha = 1.25;
  s.job_volume_l = 250.0;
  s.job_spraying_s = 600.0;
  s.rate_min_speed_mps = 0.4;
  const auto j = status_to_json(s);
  EXPECT_EQ(j["job"]["area_ha"], 1.25);
  EXPECT_EQ(j["job"]["volume_l"], 250.0);
  EXPECT_EQ(j["job"]["spraying_s"], 600.0);
  EXPECT_EQ(j["job"]["rate_min_speed_mps"], 0.4);
}

}  // namespace
}  // namespace spray::daemon
