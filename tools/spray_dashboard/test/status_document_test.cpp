#include "spray/dashboard/status_document.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace spray::dashboard {
namespace {

TEST(StatusDocument, AddsTheDashboardPartToTheStatus) {
  spray_rig_Status s{};
  std::strcpy(s.rig_id, "rig-a");
  std::strcpy(s.state_name, "spraying");
  s.target_rate_lpha = 200;
  s.fault_count = 1;
  std::strcpy(s.faults[0].name, "pressure_stale");
  FaultHistory h;
  h.on_status(s);
  s.faults[0].active = true;
  h.on_status(s);
  DashboardInfo info;
  info.telemetry_age_s = 0.25;
  info.commands_enabled = true;
  const auto j = status_document(s, h, info);
  EXPECT_EQ(j["rig_id"], "rig-a");
  EXPECT_EQ(j["operating_point"]["target_rate_lpha"], 200.0);
  EXPECT_EQ(j["dashboard"]["stale"], false);
  EXPECT_EQ(j["dashboard"]["commands_enabled"], true);
  ASSERT_EQ(j["dashboard"]["fault_history"].size(), 1u);
  EXPECT_EQ(j["dashboard"]["fault_history"][0]["name"], "pressure_stale");
}

TEST(StatusDocument, IsStaleWithoutTelemetryOrWhenItIsOld) {
  FaultHistory h;
  DashboardInfo info;
  EXPECT_EQ(dashboard_part(h, info)["stale"], true);
  EXPECT_TRUE(dashboard_part(h, info)["telemetry_age_s"].is_null());
  info.telemetry_age_s = 1.5;
  EXPECT_EQ(dashboard_part(h, info)["stale"], true);
  info.telemetry_age_s = 0.5;
  EXPECT_EQ(dashboard_part(h, info)["stale"], false);
}

}  // namespace
}  // namespace spray::dashboard
