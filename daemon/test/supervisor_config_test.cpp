#include "spray/daemon/supervisor_config.hpp"

#include <gtest/gtest.h>

namespace spray::daemon {
namespace {

TEST(SupervisorConfigLoadTest, AbsentKeysKeepTheDefaults) {
  const auto doc = ConfigDocument::parse("[supervisor]\n", "m.toml");
  const SupervisorConfig c = load_supervisor_config(doc.view("supervisor"));
  const SupervisorConfig d;
  EXPECT_EQ(c.pressure_stale_ns, d.pressure_stale_ns);
  EXPECT_DOUBLE_EQ(c.hard_limit_bar, d.hard_limit_bar);
  EXPECT_EQ(c.overrun_streak_limit, d.overrun_streak_limit);
  EXPECT_NO_THROW(doc.check_no_unknown_keys());
}

TEST(SupervisorConfigLoadTest, ReadsMillisecondsAndLimits) {
  const auto doc = ConfigDocument::parse(
      "[supervisor]\npressure_stale_ms = 7\nspeed_hold_ms = 1500.5\nsoft_limit_bar = 12\n"
      "hard_limit_bar = 14.5\nrelief_voltage_v = 5\nrelief_release_bar = 11\n"
      "overrun_streak_limit = 20\nsection_monitor_mask = 0x3F\n",
      "m.toml");
  const SupervisorConfig c = load_supervisor_config(doc.view("supervisor"));
  EXPECT_EQ(c.pressure_stale_ns, 7 * kNsPerMs);
  EXPECT_EQ(c.speed_hold_ns, 1'500'500'000);
  EXPECT_DOUBLE_EQ(c.soft_limit_bar, 12.0);
  EXPECT_DOUBLE_EQ(c.hard_limit_bar, 14.5);
  EXPECT_DOUBLE_EQ(c.relief_voltage_v, 5.0);
  EXPECT_EQ(c.overrun_streak_limit, 20u);
  EXPECT_EQ(c.section_monitor_mask, 0x3Fu);
  EXPECT_NO_THROW(doc.check_no_unknown_keys());
}

TEST(SupervisorConfigLoadTest, SectionMonitorMaskMinusOneIsEverySection) {
  const auto all = ConfigDocument::parse("[supervisor]\nsection_monitor_mask = -1\n", "m.toml");
  EXPECT_EQ(load_supervisor_config(all.view("supervisor")).section_monitor_mask, ~uint64_t{0});
  const auto wide = ConfigDocument::parse("[supervisor]\nsection_monitor_mask = 0x7FFFFFFFFFFFFFFF\n", "m.toml");
  EXPECT_EQ(load_supervisor_config(wide.view("supervisor")).section_monitor_mask, 0x7FFF'FFFF'FFFF'FFFFu);
  const auto bad = ConfigDocument::parse("[supervisor]\nsection_monitor_mask = -2\n", "m.toml");
  EXPECT_THROW(load_supervisor_config(bad.view("supervisor")), ConfigError);
}

TEST(SupervisorConfigLoadTest, InconsistentLimitsFailAtTheKey) {
  const auto doc =
      ConfigDocument::parse("[supervisor]\nsoft_limit_bar = 6.5\nhard_limit_bar = 6.0\n", "m.toml");
  try {
    load_supervisor_config(doc.view("supervisor"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "m.toml:3:18: supervisor.hard_limit_bar: must be above soft_limit_bar");
  }
}

TEST(SupervisorConfigLoadTest, ZeroStaleAgeIsOutOfRange) {
  const auto doc = ConfigDocument::parse("[supervisor]\nspeed_stale_ms = 0\n", "m.toml");
  try {
    load_supervisor_config(doc.view("supervisor"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "m.toml:2:18: supervisor.speed_stale_ms: must be in (0, 3600000], got 0");
  }
}

TEST(SupervisorConfigLoadTest, MisspelledKeyIsUnknownWithSuggestion) {
  const auto doc = ConfigDocument::parse("[supervisor]\npresure_stale_ms = 7\n", "m.toml");
  load_supervisor_config(doc.view("supervisor"));
  try {
    doc.check_no_unknown_keys();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "m.toml:2:1: supervisor.presure_stale_ms: unknown key (did you mean "
                 "'pressure_stale_ms'?)");
  }
}

}  // namespace
}  // namespace spray::daemon
