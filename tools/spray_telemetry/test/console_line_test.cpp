#include "spray/telemetry_tool/console_line.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace spray::daemon {
namespace {

TEST(ConsoleLine, ShowsTelemetryAndStatusParts) {
  spray_rig_Telemetry t{};
  std::strcpy(t.rig_id, "rig-a");
  std::strcpy(t.controller, "smc2");
  t.state = 1;
  t.p_filt_bar = 3.014;
  t.p_set_bar = 3.0;
  t.speed_filt_mps = 2;
  t.target_rate_lpha = 200;
  t.applied_rate_lpha = 199.6;
  t.active_faults = 1u << 12;
  spray_rig_Status s{};
  std::strcpy(s.state_name, "spraying");
  s.cycles = 8000;
  s.latency_p99_us = 41.2;
  EXPECT_EQ(format_console_line(t, s, 100.0),
            "rig-a spraying p=3.01/3.00 bar v=2.00 m/s rate=200/200 L/ha ctl=smc2 faults=off_rate"
            " | spraying loop cyc=8000 ovr=0 p99=41us max=0us alloc=0 | rx=100 Hz");
}

TEST(ConsoleLine, SaysWhatIsMissing) {
  EXPECT_EQ(format_console_line(std::nullopt, std::nullopt, 0), "no telemetry | no status | rx=0 Hz");
}

}  // namespace
}  // namespace spray::daemon
