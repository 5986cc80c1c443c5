// Two sprayers, one field: spray-task paints the other rigs' coverage as covered, and hands out
// what its own sections painted (from their feedback) for the Coverage topic.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "spray/task/task_core.hpp"

using namespace spray;

namespace {
gnss::GnssFix rtk_fix() {
  gnss::GnssFix f;
  f.mode = gnss::FixMode::k3d;
  f.quality = gnss::FixQuality::kRtkFixed;
  f.lat_deg = 52;
  f.lon_deg = 5;
  f.speed_mps = 2.8;
  f.track_deg = 90;
  f.eph_m = 0.02;
  return f;
}
}  // namespace

TEST(TaskPeerCoverage, ClosesOverAnotherRigsCoverageAndHandsOutItsOwn) {
  // 100 m x 30 m (x east), driven east along y = 15; another rig covered x in [40, 60].
  field::FieldMap map{{field::Polygon{{{0, 0}, {100, 0}, {100, 30}, {0, 30}}, {}}}, {}, 150.0};
  field::BoomFootprint boom{field::BoomGeometry{{1.5, 1.5, 1.5, 1.5}, 1.0, 0.0}};
  task::TaskConfig cfg;
  cfg.gnss.required = gnss::FixQuality::kRtkFixed;
  cfg.leads.section_open_s = cfg.leads.section_close_s = 0.3;
  task::TaskCore core(map, boom, field::SectionControlParams{}, cfg);
  core.paint_peer({{{40, 30}, {40, 0}, {60, 30}, {60, 0}}});
  double t = 1000.0, x = -10.0, painted_m2 = 0.0;
  uint64_t valves = 0, mask_at_50 = 99, mask_at_70 = 99;
  for (int i = 0; i < 400; ++i) {
    for (int k = 0; k < 10; ++k) {
      t += 0.01;
      x += 2.8 * 0.01;
      core.on_telemetry(t, 2.8, valves, 150.0);
      for (const auto& c : core.due(t))
        if (c.kind == task::TaskCommand::Kind::Sections) valves = c.mask;
    }
    core.on_fix(t, rtk_fix(), {x, 15.0}, std::numbers::pi / 2);
    for (const auto& q : core.take_painted()) painted_m2 += std::abs(q.r0.y - q.l0.y) * std::abs(q.l1.x - q.l0.x);
    if (std::abs(x - 51.0) < 0.15) mask_at_50 = valves;  // the boom is 1 m behind: at 50
    if (std::abs(x - 71.0) < 0.15) mask_at_70 = valves;
  }
  EXPECT_EQ(mask_at_50, 0u);       // over the other rig's pass: shut
  EXPECT_EQ(mask_at_70, 0b1111u);  // past it: open again
  // What it handed out is what it sprayed: 6 m wide over about 100 − 20 m.
  EXPECT_NEAR(painted_m2, 6.0 * 80.0, 6.0 * 3.0);
}
