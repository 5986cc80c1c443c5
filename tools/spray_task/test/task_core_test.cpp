#include "spray/task/task_core.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

using namespace spray;

namespace {
// A 100 m x 30 m field (x east), driven east along y = 15 at 2.8 m/s, fixes at 10 Hz.
struct Rig {
  field::FieldMap map{{field::Polygon{{{0, 0}, {100, 0}, {100, 30}, {0, 30}}, {}}}, {}, 150.0};
  field::BoomFootprint boom{field::BoomGeometry{{1.5, 1.5, 1.5, 1.5}, 1.0, 0.0}};
  task::TaskConfig config() {
    task::TaskConfig c;
    c.gnss.required = gnss::FixQuality::kRtkFixed;
    c.gnss.hold_distance_m = 2.0;
    c.leads.section_open_s = c.leads.section_close_s = 0.3;
    c.leads.rate_s = 0.5;
    return c;
  }
};

gnss::GnssFix fix(bool ok) {
  gnss::GnssFix f;
  f.mode = ok ? gnss::FixMode::k3d : gnss::FixMode::kNoFix;
  f.quality = ok ? gnss::FixQuality::kRtkFixed : gnss::FixQuality::kNone;
  f.lat_deg = 52;
  f.lon_deg = 5;
  f.speed_mps = 2.8;
  f.track_deg = 90;
  f.eph_m = 0.02;
  return f;
}

// Drives from x0 for n fixes; telemetry at 100 Hz reports the commanded mask as the valves'
// state (ideal valves); returns every command sent.
struct Drive {
  explicit Drive(task::TaskCore& c) : core(c) {}
  task::TaskCore& core;
  double t = 1000.0, x = -10.0;
  uint64_t valves = 0;
  std::vector<task::TaskCommand> sent;
  void run(int n, bool ok = true) {
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < 10; ++k) {
        t += 0.01;
        x += 2.8 * 0.01;
        core.on_telemetry(t, 2.8, valves, 150.0);
        for (const auto& c : core.due(t)) {
          sent.push_back(c);
          if (c.kind == task::TaskCommand::Kind::Sections) valves = c.mask;
        }
      }
      core.on_fix(t, fix(ok), {x, 15.0}, std::numbers::pi / 2);
    }
  }
};
}  // namespace

TEST(TaskCore, OpensInsideAndClosesAtTheFarEdgeAheadByTheLead) {
  Rig r;
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, r.config());
  Drive d(core);
  d.run(20);  // x = -4.4: not in yet
  EXPECT_EQ(d.valves, 0u);
  d.run(40);  // x = 6.8: the boom (1 m behind) is in
  EXPECT_EQ(d.valves, 0b1111u);
  ASSERT_FALSE(d.sent.empty());
  // Sent the lead ahead of T: never after T.
  for (const auto& c : d.sent) EXPECT_LE(c.send_t_s, c.at_t_s + 1e-9);
  d.run(400);  // past x = 100
  EXPECT_EQ(d.valves, 0u);
  EXPECT_GT(core.snapshot().area_done_m2, 0.9 * 100 * 6);
  EXPECT_GT(core.snapshot().volume_l, 0.0);
}

TEST(TaskCore, LostFixHoldsThenClosesWithinTheHoldDistance) {
  Rig r;
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, r.config());
  Drive d(core);
  d.run(100);  // x = 18: spraying
  ASSERT_EQ(d.valves, 0b1111u);
  const double lost_at = core.snapshot().odometer_m;
  d.run(1, false);
  EXPECT_EQ(core.snapshot().gnss_state, gnss::GnssState::kHolding);
  EXPECT_EQ(d.valves, 0b1111u);  // holding: unchanged
  while (d.valves != 0 && core.snapshot().odometer_m - lost_at < 10.0) d.run(1, false);
  EXPECT_EQ(d.valves, 0u);
  // Closed a close-lead's travel before the hold distance, so the valves are shut by then.
  EXPECT_LE(core.snapshot().odometer_m - lost_at, 2.0 + 1e-9);
  d.run(10, true);  // restored (3 good fixes) and the planner reopens over uncovered ground
  EXPECT_FALSE(core.snapshot().gnss_state == gnss::GnssState::kHolding);
  EXPECT_EQ(d.valves, 0b1111u);
  EXPECT_EQ(core.snapshot().gnss_faults, 1u);
}

TEST(TaskCore, SectionSwitchedOffByHandStaysOff) {
  Rig r;
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, r.config());
  Drive d(core);
  core.on_operator_sections(0b1011);  // the operator switched section 3 off
  d.run(100);
  EXPECT_EQ(d.valves, 0b1011u);
  EXPECT_EQ(core.snapshot().operator_off, 0b0100u);
  core.on_operator_master(false);  // master off by hand: nothing opens
  d.run(30);
  EXPECT_EQ(d.valves, 0u);
  core.on_operator_master(true);
  core.on_operator_sections(0b1111);
  d.run(30);
  EXPECT_EQ(d.valves, 0b1111u);
}

TEST(TaskCore, ManualModeSendsNoSectionCommands) {
  Rig r;
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, r.config());
  core.set_mode(field::SectionMode::Manual);
  Drive d(core);
  d.run(100);
  for (const auto& c : d.sent) EXPECT_NE(c.kind, task::TaskCommand::Kind::Sections);
  EXPECT_EQ(core.snapshot().mode, field::SectionMode::Manual);
}
