// spray-rigd --sim --job on the fixture field (100 m × 100 m with a hole, zones of 150 and 220
// L/ha and a 5 m 0-rate strip, two passes at 2.0 and 2.8 m/s, a 12 m boom of 4 sections):
// the planner's time-tagged commands drive the simulated rig, and the report's field figures,
// from the simulator's true pose and valve states, come out. Asserted: the figures exist and are
// sane against their floors; the loop still allocates nothing; a job without --sim is refused.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>

#include "spray/daemon/daemon_app.hpp"

using namespace spray::daemon;

namespace {
DaemonOptions fixture_job() {
  DaemonOptions o;
  o.config = std::string(SPRAY_TEST_SOURCE_DIR) + "/config/rig-a.toml";
  o.job = std::string(SPRAY_TEST_SOURCE_DIR) + "/field/io/test/fixtures/job.toml";
  o.sim = true;
  o.quiet = true;
  o.print_summary = false;
  // The fixture boom: 4 sections of 6 ISO 04 nozzles, the pump grown with them (40 L/min per 12).
  o.sets = {"nozzles.per_section=[6,6,6,6]", "nozzles.iso_size=\"04\"", "sim.rig_a.pump_flow_lpm=80",
            "sim.rig_a.nominal_nozzles=24", "controller.smc2.pump_flow_lpm=80",
            "controller.smc2.nominal_nozzles=24"};
  return o;
}
}  // namespace

TEST(FieldJobSim, FixtureFieldGivesItsFiguresFromTheTrueState) {
  std::atomic<bool> stop{false};
  DaemonOptions o = fixture_job();
  o.stop = &stop;
  const DaemonOutcome out = run_daemon(o);
  ASSERT_EQ(out.exit_code, 0);
  const auto& r = out.report;
  ASSERT_TRUE(r.contains("field")) << r.dump(1);
  const auto& f = r["field"];
  ASSERT_TRUE(f["switch_error_m"].contains("2.0")) << f.dump(1);
  ASSERT_TRUE(f["switch_error_m"].contains("2.8")) << f.dump(1);
  // Each pass switches its 4 sections on at the south edge, off at the 0-rate strip (and the
  // hole for the first pass): at least 8 matched switches at each speed, landing near the line.
  for (const char* v : {"2.0", "2.8"}) {
    EXPECT_GE(f["switch_error_m"][v]["n"].get<int>(), 8) << v;
    EXPECT_LT(f["switch_error_m"][v]["p50"].get<double>(), 0.5) << v;
  }
  // Two 12 m passes leave most of the field unsprayed; the run may skip little beyond the floor.
  EXPECT_GT(f["floor"]["skip_pct"].get<double>(), 60.0);
  EXPECT_LT(f["skip_pct"].get<double>() - f["floor"]["skip_pct"].get<double>(), 1.0);
  EXPECT_LT(f["outside_pct"].get<double>(), 0.3);
  EXPECT_GT(f["volume_l"].get<double>(), 0.0);
  // 150 L/ha at 2.0 m/s needs 0.83 bar on ISO 04, below the 1 bar window: the set point is
  // clamped up there (the loader warns), so more than prescribed, by less than 15 %.
  EXPECT_GT(f["volume_l"].get<double>(), f["prescribed_volume_l"].get<double>());
  EXPECT_LT(f["volume_l"].get<double>(), 1.15 * f["prescribed_volume_l"].get<double>());
  // Each pass end: the 4 sections change within a few ms, closer than a compensation hold-back;
  // each switches at its own T (the switch-error target at 2.8 m/s).
  EXPECT_LE(f["switch_error_m"]["2.8"]["p95"].get<double>(), 0.25);
  EXPECT_LE(f["switch_error_m"]["2.8"]["max"].get<double>(), 0.5);
  EXPECT_EQ(f["timed_late"].get<int>(), 0);
  EXPECT_EQ(r["loop"]["heap_allocations"].get<uint64_t>(), 0u);  // the planner is not the loop
  EXPECT_GT(f["commands"].get<int>(), 4);
}

TEST(FieldJobSim, JobNeedsTheSimulatorAndAMatchingBoom) {
  DaemonOptions o = fixture_job();
  o.sim = false;
  EXPECT_THROW(run_daemon(o), std::invalid_argument);
  o = fixture_job();
  o.sets = {};  // rig-a's 4 × 3 nozzles against the job's 4 × 6
  EXPECT_THROW(run_daemon(o), std::invalid_argument);
}
