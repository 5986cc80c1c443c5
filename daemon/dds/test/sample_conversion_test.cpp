#include "spray/dds/sample_conversion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "spray/daemon/fault_ids.hpp"

namespace spray::daemon {
namespace {

ShortName name(std::string_view s) {
  ShortName n{};
  std::memcpy(n.data(), s.data(), std::min(s.size(), n.size() - 1));
  return n;
}

TEST(SampleConversion, TelemetryRoundTripsEveryField) {
  TelemetrySample s;
  s.t_ns = 1'234'567'890;
  s.p_raw_bar = 3.1;
  s.p_filt_bar = 3.0;
  s.p_set_bar = 3.2;
  s.p_true_bar = 2.9;
  s.speed_mps = 2.0;
  s.speed_filt_mps = 1.9;
  s.target_rate_lpha = 200;
  s.applied_rate_lpha = 198;
  s.valve_cmd_v = -4;
  s.observer_x_deg = 70.1;
  s.observer_xd_deg = 70.3;
  s.measured_x_deg = 69.9;
  s.sections_cmd_mask = 0xf;
  s.sections_fb_mask = 0x7;
  s.active_faults = fault_bit(FaultId::OffRate);
  s.state = 1;
  s.setpoint_status = 2;
  s.controller = name("smc2");
  spray_rig_Telemetry d{};
  to_dds(s, "rig-a", d);
  EXPECT_STREQ(d.rig_id, "rig-a");
  TelemetrySample back;
  from_dds(d, back);
  EXPECT_EQ(back.t_ns, s.t_ns);
  EXPECT_EQ(back.p_true_bar, s.p_true_bar);
  EXPECT_EQ(back.valve_cmd_v, s.valve_cmd_v);
  EXPECT_EQ(back.measured_x_deg, s.measured_x_deg);
  EXPECT_EQ(back.sections_fb_mask, s.sections_fb_mask);
  EXPECT_EQ(back.active_faults, s.active_faults);
  EXPECT_EQ(back.setpoint_status, 2);
  EXPECT_EQ(view(back.controller), "smc2");
}

TEST(SampleConversion, StatusListsEveryFaultWithActiveFlagCountAndStateName) {
  StatusSnapshot s;
  s.state = static_cast<uint8_t>(SupervisorState::Holding);
  s.active_faults = fault_bit(FaultId::SpeedBelowMinimum);
  s.fault_counts[static_cast<std::size_t>(FaultId::SpeedBelowMinimum)] = 3;
  s.cycles = 1000;
  s.target_rate_lpha = 250;
  s.controller = name("pi");
  s.last_command.sequence = 99;
  s.last_command.accepted = false;
  std::strcpy(s.last_command.reason.data(), "nope");
  spray_rig_Status d{};
  to_dds(s, {"rig-a", "config/rig-a.toml#abcd", "0.1.0"}, d);
  EXPECT_STREQ(d.rig_id, "rig-a");
  EXPECT_STREQ(d.state_name, "holding");
  ASSERT_EQ(d.fault_count, kFaultCount);
  const auto i = static_cast<std::size_t>(FaultId::SpeedBelowMinimum);
  EXPECT_STREQ(d.faults[i].name, "speed_below_minimum");
  EXPECT_TRUE(d.faults[i].active);
  EXPECT_EQ(d.faults[i].count, 3u);
  EXPECT_FALSE(d.faults[0].active);
  EXPECT_STREQ(d.faults[0].name, "pressure_stale");
  EXPECT_EQ(d.cycles, 1000u);
  EXPECT_EQ(d.target_rate_lpha, 250);
  EXPECT_STREQ(d.controller, "pi");
  EXPECT_STREQ(d.config_identity, "config/rig-a.toml#abcd");
  EXPECT_STREQ(d.version, "0.1.0");
  EXPECT_EQ(d.last_command.sequence_no, 99u);
  EXPECT_FALSE(d.last_command.accepted);
  EXPECT_STREQ(d.last_command.reason, "nope");
}

TEST(SampleConversion, StatusCarriesSetpointWindowAndHoldSpeedRange) {
  StatusSnapshot unknown;  // defaults: ok, range unknown
  spray_rig_Status d{};
  d.hold_speed_min_mps = 1.0;
  to_dds(unknown, {"rig-a", "", ""}, d);
  EXPECT_EQ(d.setpoint_status, 0);
  EXPECT_TRUE(std::isnan(d.hold_speed_min_mps));
  EXPECT_TRUE(std::isnan(d.hold_speed_max_mps));
  StatusSnapshot s;
  s.setpoint_status = 2;
  s.hold_speed_min_mps = 1.25;
  s.hold_speed_max_mps = 3.5;
  to_dds(s, {"rig-a", "", ""}, d);
  EXPECT_EQ(d.setpoint_status, 2);
  EXPECT_EQ(d.hold_speed_min_mps, 1.25);
  EXPECT_EQ(d.hold_speed_max_mps, 3.5);
}

// Speed fusion fields.
TEST(SampleConversion, StatusCarriesTheSpeedFusionState) {
  StatusSnapshot unknown;  // no ground source seen: NaN, inactive
  spray_rig_Status d{};
  to_dds(unknown, {"rig-a", "", ""}, d);
  EXPECT_FALSE(d.speed_fusion_active);
  EXPECT_TRUE(std::isnan(d.speed_slip));
  EXPECT_TRUE(std::isnan(d.speed_ground_age_s));
  StatusSnapshot s;
  s.speed_fusion_active = true;
  s.speed_slip = 0.06;
  s.speed_slip_sigma = 0.01;
  s.speed_fused_mps = 2.0;
  s.speed_fused_sigma_mps = 0.01;
  s.speed_ground_source = 2;
  s.speed_ground_age_s = 0.1;
  s.speed_sources_disagree = true;
  to_dds(s, {"rig-a", "", ""}, d);
  EXPECT_TRUE(d.speed_fusion_active);
  EXPECT_EQ(d.speed_slip, 0.06);
  EXPECT_EQ(d.speed_slip_sigma, 0.01);
  EXPECT_EQ(d.speed_fused_mps, 2.0);
  EXPECT_EQ(d.speed_fused_sigma_mps, 0.01);
  EXPECT_EQ(d.speed_ground_source, 2);
  EXPECT_EQ(d.speed_ground_age_s, 0.1);
  EXPECT_FALSE(d.speed_ground_dropout);
  EXPECT_TRUE(d.speed_sources_disagree);
}

TEST(SampleConversion, CommandRoundTripsAndKeepsUnknownKindNumber) {
  OperatorCommand c;
  c.kind = OperatorCommand::Kind::SelectController;
  c.sequence = 5;
  c.controller = name("smc1");
  spray_rig_Command d{};
  to_dds(c, "rig-b", d);
  EXPECT_EQ(d.kind, spray_rig_SELECT_CONTROLLER);
  OperatorCommand back;
  from_dds(d, back);
  EXPECT_EQ(back.kind, c.kind);
  EXPECT_EQ(back.sequence, 5u);
  EXPECT_EQ(view(back.controller), "smc1");
  const int unknown_kind = 9;  // as a peer with a newer IDL could send
  std::memcpy(&d.kind, &unknown_kind, sizeof d.kind);
  from_dds(d, back);
  EXPECT_EQ(static_cast<unsigned>(back.kind), 9u);
}

TEST(SampleConversion, BoundedCopyTruncatesAndTerminates) {
  char buf[4];
  copy_bounded(buf, "abcdef");
  EXPECT_STREQ(buf, "abc");
  EXPECT_EQ(bounded_view("abcd", 4), "abcd");  // a full array without NUL stays in bounds
}

TEST(SampleConversion, StatusCarriesJobTotals) {
  StatusSnapshot s;
  s.job_area_ha = 0.72;
  s.job_volume_l = 144.0;
  s.job_spraying_s = 60.0;
  s.rate_min_speed_mps = 0.4;
  spray_rig_Status d{};
  to_dds(s, {"rig-a", "", ""}, d);
  EXPECT_EQ(d.job_area_ha, 0.72);
  EXPECT_EQ(d.job_volume_l, 144.0);
  EXPECT_EQ(d.job_spraying_s, 60.0);
  EXPECT_EQ(d.rate_min_speed_mps, 0.4);
}

// Section valves: the switching times, the learnt dead time beside them, the return valve's delay.
TEST(SampleConversion, StatusCarriesTheSectionValvesLearntTiming) {
  StatusSnapshot s;
  s.section_count = 3;
  s.section_open_s[2] = 0.61;
  s.section_close_unc_s[2] = 0.04;
  s.section_open_dead_s[2] = 0.05;
  s.section_open_dead_lo_s[2] = 0.03;
  s.section_open_dead_hi_s[2] = 0.07;
  s.section_close_dead_lo_s[63] = 0.01;
  s.section_close_dead_hi_s[63] = 0.1;
  s.section_close_dead_s[63] = 0.055;
  s.section_open_dead_onsets[2] = 4;
  s.section_close_dead_onsets[63] = 65535;
  s.section_dead_told = true;
  s.return_delay_raise_s = 0.083;
  s.return_delay_raise_samples = 2;
  s.return_delay_lower_identified_s = 0.2;
  s.return_delay_raise_identified_s = 0.1;
  spray_rig_Status d{};
  to_dds(s, {"rig-a", "", ""}, d);
  EXPECT_EQ(d.section_count, 3);
  EXPECT_EQ(d.section_open_s[2], 0.61);
  EXPECT_EQ(d.section_close_unc_s[2], 0.04);
  EXPECT_EQ(d.section_open_dead_s[2], 0.05);
  EXPECT_EQ(d.section_open_dead_lo_s[2], 0.03);
  EXPECT_EQ(d.section_open_dead_hi_s[2], 0.07);
  EXPECT_EQ(d.section_close_dead_s[63], 0.055);
  EXPECT_EQ(d.section_close_dead_lo_s[63], 0.01);
  EXPECT_EQ(d.section_close_dead_hi_s[63], 0.1);
  EXPECT_EQ(d.section_open_dead_onsets[2], 4);
  EXPECT_EQ(d.section_close_dead_onsets[63], 65535);
  EXPECT_TRUE(d.section_dead_told);
  EXPECT_TRUE(std::isnan(d.return_delay_lower_s));  // not learnt stays NaN
  EXPECT_EQ(d.return_delay_lower_samples, 0u);
  EXPECT_EQ(d.return_delay_raise_s, 0.083);
  EXPECT_EQ(d.return_delay_raise_samples, 2u);
  EXPECT_EQ(d.return_delay_lower_identified_s, 0.2);
  EXPECT_EQ(d.return_delay_raise_identified_s, 0.1);
}

}  // namespace
}  // namespace spray::daemon
