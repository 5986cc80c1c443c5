#include "spray/dashboard/status_document.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>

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

// The section valves panel: learnt times per section, the job's first, warnings, leads.
TEST(StatusDocument, CarriesTheSectionValvesLearntTiming) {
  spray_rig_Status s{};
  s.section_count = 2;
  s.section_close_s[1] = 0.71;
  s.section_close_first_s[1] = 0.42;
  s.section_slowed_mask = 0b10;
  s.section_lead_open_s = 0.55;
  const auto j = status_document(s, FaultHistory{}, DashboardInfo{});
  const auto& v = j["section_valves"];
  ASSERT_EQ(v["sections"].size(), 2u);
  EXPECT_EQ(v["sections"][1]["section"], 2);
  EXPECT_EQ(v["sections"][1]["close_s"], 0.71);
  EXPECT_EQ(v["sections"][1]["close_first_s"], 0.42);
  EXPECT_EQ(v["sections"][1]["slowed"], true);
  EXPECT_EQ(v["sections"][0]["slowed"], false);
  EXPECT_EQ(v["lead_open_s"], 0.55);
}

// The learnt dead time beside the switching times, the return valve's delay; NaN shows as null.
TEST(StatusDocument, CarriesTheLearntDeadTimeAndReturnValveDelay) {
  spray_rig_Status s{};
  s.section_count = 2;
  s.section_close_dead_s[1] = 0.05;
  s.section_close_dead_lo_s[1] = 0.03;
  s.section_close_dead_hi_s[1] = 0.07;
  s.section_close_dead_onsets[1] = 3;
  s.section_open_dead_hi_s[0] = 0.1;
  s.return_delay_lower_s = std::numeric_limits<double>::quiet_NaN();
  s.return_delay_raise_s = 0.083;
  s.return_delay_raise_samples = 2;
  s.return_delay_lower_identified_s = 0.2;
  const auto j = status_document(s, FaultHistory{}, DashboardInfo{});
  const auto& v = j["section_valves"];
  ASSERT_EQ(v["sections"].size(), 2u);
  EXPECT_EQ(v["sections"][1]["close_dead_s"], 0.05);
  EXPECT_EQ(v["sections"][1]["close_dead_lo_s"], 0.03);
  EXPECT_EQ(v["sections"][1]["close_dead_hi_s"], 0.07);
  EXPECT_EQ(v["sections"][1]["close_dead_onsets"], 3);
  EXPECT_EQ(v["sections"][0]["open_dead_onsets"], 0);
  EXPECT_EQ(v["sections"][0]["open_dead_hi_s"], 0.1);
  EXPECT_EQ(v["dead_told"], false);
  EXPECT_TRUE(v["return_delay"]["lower"]["learnt_s"].is_null());
  EXPECT_EQ(v["return_delay"]["lower"]["identified_s"], 0.2);
  EXPECT_EQ(v["return_delay"]["raise"]["learnt_s"], 0.083);
  EXPECT_EQ(v["return_delay"]["raise"]["samples"], 2);
}

}  // namespace
}  // namespace spray::dashboard

namespace spray::dashboard {
namespace {

// Speed fusion: the panel's fields.
TEST(StatusDocument, CarriesTheSpeedFusionState) {
  spray_rig_Status s{};
  s.speed_fusion_active = true;
  s.speed_slip = 0.061;
  s.speed_slip_sigma = 0.008;
  s.speed_fused_mps = 2.01;
  s.speed_ground_source = 1;
  s.speed_ground_age_s = 3.5;
  s.speed_ground_dropout = true;
  FaultHistory h;
  const auto j = status_document(s, h, DashboardInfo{});
  const auto& f = j["speed_fusion"];
  EXPECT_EQ(f["active"], true);
  EXPECT_DOUBLE_EQ(f["slip"].get<double>(), 0.061);
  EXPECT_EQ(f["ground_source"], "radar");
  EXPECT_EQ(f["ground_dropout"], true);
  EXPECT_EQ(f["sources_disagree"], false);
  s.speed_ground_source = 9;  // out of range: not a crash
  EXPECT_EQ(status_document(s, h, DashboardInfo{})["speed_fusion"]["ground_source"], "?");
}

}  // namespace
}  // namespace spray::dashboard
