// The tool's rig access: the daemon's CAN path (RigIo, DBC codecs) against the simulated rig, at
// the config's loop rate, in simulated time (no sleeping) or on wall-clock deadlines.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "spray/can/dbc_parser.hpp"
#include "spray/sim/sim_world.hpp"
#include "spray/tune/rig_session.hpp"
#include "tune_test_support.hpp"

namespace {

using namespace spray::tune;

TEST(TuneRigSession, ReadsThePlantOverTheBusAtTheLoopRate) {
  const auto cfg = test::load_with(test::source_path("config/rig-a.toml"), {});
  const auto db = spray::can::load_dbc_file(cfg.dbc_path);
  auto s = RigSession::simulated(cfg, db);
  Record rec;
  const auto wall0 = std::chrono::steady_clock::now();
  s->hold(2.0, 0.0, &rec);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  EXPECT_LT(wall, 0.5);  // simulated time: 2 s in well under that
  ASSERT_EQ(rec.size(), 2000u);
  EXPECT_NEAR(rec.t_s[1] - rec.t_s[0], 1.0 / cfg.loop_rate_hz, 1e-9);
  // The transducer frame carries the plant's measured pressure (REAL32).
  EXPECT_NEAR(rec.p_raw_bar.back(), s->world()->plant().measured_pressure_bar(), 0.35);  // one 1 ms sample older
  EXPECT_NEAR(rec.p_filt_bar.back(), cfg.sim.initial_pressure_bar, 0.05);
  // A command reaches the valve node through the bus: the motor runs, the angle moves.
  const double x0 = s->world()->plant().actuator_position();
  s->hold(0.2, 6.0);
  EXPECT_DOUBLE_EQ(s->world()->nodes().motor_voltage_v(), 6.0);
  EXPECT_NEAR(s->world()->plant().actuator_position() - x0, 1.71 * (6.0 - 2.72) * 0.2, 0.02);
  EXPECT_EQ(s->world()->nodes().section_command_mask(), 0xFu);  // the configured sections, open
  s->hold(0.1, 40.0);  // clamped to actuator.u_max_v
  EXPECT_DOUBLE_EQ(s->world()->nodes().motor_voltage_v(), 12.0);
}

TEST(TuneRigSession, WallClockKeepsAbsoluteDeadlines) {
  const auto cfg = test::load_with(test::source_path("config/rig-a.toml"), {});
  const auto db = spray::can::load_dbc_file(cfg.dbc_path);
  auto s = RigSession::simulated(cfg, db, true);
  Record rec;
  const auto wall0 = std::chrono::steady_clock::now();
  s->hold(0.3, 0.0, &rec);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  EXPECT_GT(wall, 0.29);
  EXPECT_LT(wall, 0.6);
  // The samples carry the clock's own times: ~1 ms apart, 0.3 s in all (a missed deadline is
  // skipped and counted, not made up).
  EXPECT_NEAR(rec.t_s.back() - rec.t_s.front(), 0.3, 0.05 + 1e-3 * static_cast<double>(s->stats().overruns));
  std::printf("  wall clock: %llu cycles, %llu overruns, worst lateness %.3f ms\n",
              static_cast<unsigned long long>(s->stats().cycles), static_cast<unsigned long long>(s->stats().overruns),
              s->stats().max_lateness_ms);
}

TEST(TuneRigSession, RigBApertureGoesThroughTheShaper) {
  const auto cfg = test::load_with(test::source_path("config/rig-b.toml"), {});
  const auto db = spray::can::load_dbc_file(cfg.dbc_path);
  auto s = RigSession::simulated(cfg, db);
  ASSERT_TRUE(s->aperture_actuator());
  EXPECT_DOUBLE_EQ(s->aperture_estimate(), cfg.loop.time_proportioning.initial_aperture_pct);
  s->hold(0.5, 70.0);
  EXPECT_DOUBLE_EQ(s->world()->nodes().motor_voltage_v(), 0.0);  // at the estimate: hold
  s->hold(1.0, 60.0);  // 10 % closing: -12 V pulses of 0.2 s
  EXPECT_DOUBLE_EQ(s->last().valve_v, -cfg.loop.time_proportioning.drive_voltage_v);
  s->hold(2.0, 60.0);
  EXPECT_NEAR(s->world()->plant().actuator_position(), 60.0, 1e-9);
  EXPECT_NEAR(s->aperture_estimate(), 60.0, 1e-9);
}

}  // namespace
