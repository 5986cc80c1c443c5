#include "spray/field/field_truth.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace spray::field;

namespace {
Polygon rect(double x0, double y0, double x1, double y1) { return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, {}}; }
}  // namespace

TEST(FieldTruth, LateValvesGiveSwitchErrorOutsideAndSkip) {
  FieldMap map({rect(0, 0, 100, 100)}, {{rect(0, 0, 100, 50), 150.0, "south"}, {rect(0, 50, 100, 100), 250.0, "north"}}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 0.0, 0.0});
  FieldTruth truth(map, boom, {6, 6, 6, 6}, {});
  const double v = 2.0, delay = 0.1;  // valves 0.1 s late: 0.2 m
  std::vector<double> f(4, 0.0);
  for (int k = 0; k * 0.005 <= 65.0; ++k) {
    const double t = k * 0.005;
    const double y = -10 + v * t;
    const double y_late = y - v * delay;
    const bool on = y_late >= 0 && y_late <= 100;
    for (auto& x : f) x = on ? 1.0 : 0.0;
    // 150 L/ha needs 0.9 L/min a nozzle at 2 m/s on 0.5 m; 250 L/ha 1.5. The change lands 1 m late.
    const double q = (y < 51 ? 150.0 : 250.0) * v * 0.5 * 60 / 1e4;
    truth.step({t, {50, y}, 0.0, v, v, f, q});
  }
  const FieldFigures r = truth.figures([](double, double, double) { return 0.25; });
  ASSERT_EQ(r.switch_error.size(), 1u);
  EXPECT_EQ(r.switch_error[0].abs_m.n, 8);  // 4 sections on, 4 off
  EXPECT_NEAR(r.switch_error[0].abs_m.p50, 0.2, 0.02);
  EXPECT_NEAR(r.switch_error[0].mean_signed_m, 0.2, 0.02);
  // Outside: 12 m × 0.2 m past the north edge; inside, 0.2 m not sprayed at the south edge, and
  // the 88 m either side of the boom's strip.
  EXPECT_NEAR(r.outside_pct, 100.0 * 12 * 0.2 / 1e4, 0.005);
  EXPECT_NEAR(r.skip_pct, 100.0 * (1e4 - 12 * 99.8) / 1e4, 0.02);
  EXPECT_NEAR(r.floor_skip_pct, 100.0 * (1e4 - 12 * 100) / 1e4, 0.02);
  EXPECT_DOUBLE_EQ(r.overlap_pct, 0.0);
  ASSERT_EQ(r.zones.size(), 2u);
  EXPECT_EQ(r.zones[1].transitions, 4);
  EXPECT_NEAR(r.zones[1].transition_m, 1.0, 0.1);  // applied rate off band from y = 50 to 51
  EXPECT_NEAR(r.zones[1].transition_floor_m, 0.5, 1e-9);
  // The whole boom crosses at once with no section switch near: the law's own step.
  EXPECT_LE(r.zones[1].single_pressure_floor_m, 0.1);
  EXPECT_EQ(r.zones[1].step_only_transitions, 4);
  EXPECT_NEAR(r.zones[1].step_only_transition_m, r.zones[1].transition_m, 1e-9);
  EXPECT_NEAR(r.zones[0].rate_error_pct, 0.0, 0.5);
  // Volume: Σ flow over the time the valves are open ≈ prescribed.
  EXPECT_NEAR(r.volume_l, r.prescribed_volume_l, 0.02 * r.prescribed_volume_l);
}

// One boom pressure over two zones: the best it can give is the width-weighted mean of their
// rates (what the planner asks), so that error is the floor printed beside the figure.
TEST(FieldTruth, OneBoomPressureOverTwoZonesIsItsOwnFloor) {
  FieldMap map({rect(0, 0, 100, 100)}, {{rect(0, 0, 50, 100), 150.0, "west"}, {rect(50, 0, 100, 100), 250.0, "east"}}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 0.0, 0.0});
  FieldTruth truth(map, boom, {6, 6, 6, 6}, {});
  const double v = 2.0;
  const std::vector<double> f(4, 1.0);
  const double q = 200.0 * v * 0.5 * 60 / 1e4;  // the mean rate under every section
  for (int k = 0; k * 0.005 <= 40.0; ++k) {
    const double t = k * 0.005;
    truth.step({t, {50, 5 + v * t}, 0.0, v, v, f, q});
  }
  const FieldFigures r = truth.figures([](double, double, double) { return 0.25; });
  ASSERT_EQ(r.zones.size(), 2u);
  EXPECT_NEAR(r.zones[0].rate_error_pct, 100.0 * (200 - 150) / 150.0, 0.5);
  EXPECT_NEAR(r.zones[0].rate_error_floor_pct, r.zones[0].rate_error_pct, 0.1);
  EXPECT_NEAR(r.zones[1].rate_error_pct, 100.0 * (200 - 250) / 250.0, 0.5);
  EXPECT_NEAR(r.zones[1].rate_error_floor_pct, r.zones[1].rate_error_pct, 0.1);
  EXPECT_EQ(r.zones[1].transitions, 0);  // the boom runs along the line and crosses none
}

// The combined floor of a zone crossing: the one boom pressure (the width-weighted mean the
// planner asks) through a valve of finite speed. Square to the line it is the hydraulic floor;
// across the line at an angle the sections cross one after another, and a valve that takes time
// to follow the mean's steps gives a floor above the one-pressure floor alone.
TEST(FieldTruth, CombinedFloorIsTheOnePressureAskThroughTheValve) {
  FieldMap map({rect(0, 0, 100, 100)}, {{rect(0, 0, 50, 100), 150.0, "west"}, {rect(50, 0, 100, 100), 250.0, "east"}}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 0.0, 0.0});
  const double v = 2.0;
  const std::vector<double> f(4, 1.0);
  auto run = [&](double heading) {
    FieldTruth truth(map, boom, {6, 6, 6, 6}, {});
    const double q = 200.0 * v * 0.5 * 60 / 1e4;
    const Vec2 dir{std::sin(heading), std::cos(heading)};
    for (int k = 0; k * 0.005 <= 25.0; ++k) {
      const double t = k * 0.005;
      truth.step({t, Vec2{25, 40} + (v * t) * dir, heading, v, v, f, q});
    }
    return truth;
  };
  // 0.02 s of full-drive travel per L/ha (2 s for the step), 0.1 s dead time (on the hydraulic floor).
  const auto hydraulic = [](double a, double b, double) { return 0.1 + 0.02 * std::abs(b - a); };
  const auto travel = [](double a, double b, double) { return 0.02 * std::abs(b - a); };
  const auto fast = [](double a, double b, double) { return 1e-5 * std::abs(b - a); };
  for (double deg : {90.0, 60.0}) {
    const FieldTruth truth = run(deg * M_PI / 180.0);
    const FieldFigures none = truth.figures(hydraulic), quick = truth.figures(hydraulic, fast);
    const FieldFigures r = truth.figures(hydraulic, travel);
    ASSERT_EQ(r.crossings.size(), 4u) << deg;
    for (std::size_t i = 0; i < r.crossings.size(); ++i) {
      const ZoneCrossing& c = r.crossings[i];
      const double larger = std::max(c.hydraulic_floor_m, c.single_pressure_floor_m);
      EXPECT_NEAR(none.crossings[i].combined_floor_m, larger, 1e-9);  // no valve model: the larger
      EXPECT_NEAR(quick.crossings[i].combined_floor_m, larger, 0.1);  // a valve that keeps up
      if (deg == 90.0) {
        EXPECT_LT(c.single_pressure_floor_m, 0.1);
        EXPECT_NEAR(c.combined_floor_m, c.hydraulic_floor_m, 1e-9);  // square: the hydraulic floor
      } else {
        // The mean steps as each section crosses; a valve that takes 2 s for the whole step
        // cannot follow them: above both floors.
        EXPECT_GT(c.single_pressure_floor_m, 4.0);
        EXPECT_GT(c.combined_floor_m, larger + 0.1) << i;
      }
    }
    EXPECT_NEAR(r.zones[1].combined_floor_m, r.crossings[0].combined_floor_m, 1e-9);
  }
}
