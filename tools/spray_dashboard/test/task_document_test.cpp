#include "spray/dashboard/task_document.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

using spray::dashboard::task_state_json;

TEST(TaskDocument, CarriesModeFaultBoomAndTotals) {
  spray_rig_TaskState s{};
  std::strcpy(s.rig_id, "rig-a");
  std::strcpy(s.job_id, "demo-1");
  std::strcpy(s.gnss_reason, "no_fix");
  s.mode = 0;
  s.gnss_state = 2;  // holding
  s.fix_quality = 0;
  s.hold_left_m = 1.25;
  s.lat_deg = 52.0;
  s.lon_deg = 5.0;
  s.eph_m = std::nan("");
  s.sections = 3;
  s.sections_cmd_mask = 0b111;
  s.sections_fb_mask = 0b101;
  s.boom_edge_count = 4;
  for (int k = 0; k < 4; ++k) {
    s.boom_edge_lat[k] = 52.0;
    s.boom_edge_lon[k] = 5.0 + k * 1e-5;
  }
  s.area_total_ha = 4.0;
  s.area_done_ha = 1.5;
  s.volume_l = 300.0;
  const auto j = task_state_json(s, 0.2);
  EXPECT_EQ(j["mode"], "auto");
  EXPECT_EQ(j["gnss"]["state"], "holding");
  EXPECT_TRUE(j["gnss"]["fault"].get<bool>());
  EXPECT_EQ(j["gnss"]["reason"], "no_fix");
  EXPECT_TRUE(j["gnss"]["eph_m"].is_null());  // NaN is not JSON
  ASSERT_EQ(j["sections"].size(), 3u);
  EXPECT_TRUE(j["sections"][0]["open"].get<bool>());
  EXPECT_FALSE(j["sections"][1]["open"].get<bool>());
  EXPECT_TRUE(j["sections"][1]["cmd"].get<bool>());
  ASSERT_EQ(j["boom_edges"].size(), 4u);
  EXPECT_DOUBLE_EQ(j["boom_edges"][3][1].get<double>(), 5.00003);
  EXPECT_DOUBLE_EQ(j["totals"]["area_left_ha"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(j["totals"]["volume_l"].get<double>(), 300.0);
}

TEST(TaskDocument, OkStateIsNoFaultAndManualModeShows) {
  spray_rig_TaskState s{};
  s.mode = 1;
  s.gnss_state = 1;  // warning
  s.fix_quality = 3;
  s.area_total_ha = 1.0;
  s.area_done_ha = 1.2;  // painted past the sprayable sampling: never a negative area left
  const auto j = task_state_json(s, 0.0);
  EXPECT_EQ(j["mode"], "manual");
  EXPECT_FALSE(j["gnss"]["fault"].get<bool>());
  EXPECT_EQ(j["gnss"]["quality"], "rtk_float");
  EXPECT_DOUBLE_EQ(j["totals"]["area_left_ha"].get<double>(), 0.0);
}
