// Issue 8, robustness: the shipped default (config/rig-a.toml) on a rig that differs from its
// model within plausible tolerances. Every corner of delays ±25 % (delay_up_s and delay_down_s
// together), dead zone ±15 % (c0 and c1 together) and K_m ±15 %, each with the pump pulsation and
// the sensor noise ×1.5, through --set sim.rig_a.* overrides, on step-rig-a and field-pass.
// The table (ctest -R RigARobustness -V) has one row per corner: settling / overshoot / SSE per
// step and the field-pass dose error. The targets (every step settles ≤ 1.5 s, overshoot ≤ 10 %,
// SSE ≤ 1 %, dose within ±2 %) are EveryCornerKeepsTheStepFigures.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "closed_loop_run.hpp"
#include "robustness_corners.hpp"

namespace {

using spray::test::Corner;
using spray::test::num;
using spray::test::run_closed_loop;

std::vector<Corner> corners() { return spray::test::robustness_corners(); }

struct CornerResult {
  Corner corner;
  nlohmann::json steps;
  double dose_pct = NAN;
};

const std::vector<CornerResult>& results() {
  static const std::vector<CornerResult> r = [] {
    std::vector<CornerResult> out;
    for (const auto& c : corners()) {
      CornerResult cr{c, {}, NAN};
      cr.steps = run_closed_loop("config/rig-a.toml", "config/scenarios/step-rig-a.toml", "", c.sets)
                     .report.at("control").at("steps");
      cr.dose_pct = run_closed_loop("config/rig-a.toml", "config/scenarios/field-pass.toml", "", c.sets)
                        .report.at("control").at("dose_error_pct").get<double>();
      out.push_back(std::move(cr));
    }
    return out;
  }();
  return r;
}

TEST(RigARobustness, TableOfCorners) {
  const auto& rs = results();
  ASSERT_EQ(rs.size(), 9u);
  std::printf("  shipped default, pulsation and sensor noise x1.5 at every corner (nominal: x1)\n"
              "  per step: settling s / overshoot %% / SSE %%; field-pass dose error\n");
  std::printf("  | corner | 2->4 bar | 4->3 bar | 3->5 bar | 5->2 bar | dose %% |\n"
              "  |---|---|---|---|---|---|\n");
  for (const auto& r : rs) {
    ASSERT_EQ(r.steps.size(), 5u) << r.corner.name;
    std::printf("  | %s |", r.corner.name.c_str());
    for (std::size_t i = 1; i < r.steps.size(); ++i) {  // step 0 is the start at 2 bar
      const auto& s = r.steps[i];
      const std::string settle =
          s.at("settling_s").is_null() ? "never" : num(std::round(s.at("settling_s").get<double>() * 1000) / 1000);
      std::printf(" %s / %.1f / %.2f |", settle.c_str(), s.at("overshoot_pct").get<double>(),
                  s.at("steady_state_error_pct").get<double>());
    }
    std::printf(" %+.2f |\n", r.dose_pct);
    EXPECT_TRUE(std::isfinite(r.dose_pct)) << r.corner.name;
  }
}

// What the shipped default holds at every corner: every step settles and the field pass keeps
// its dose within ±2 %.
TEST(RigARobustness, EveryCornerSettlesAndKeepsTheDose) {
  for (const auto& r : results()) {
    for (std::size_t i = 0; i < r.steps.size(); ++i)
      EXPECT_FALSE(r.steps[i].at("settling_s").is_null()) << r.corner.name << " step " << i;
    EXPECT_LE(std::fabs(r.dose_pct), 2.0) << r.corner.name;
  }
}

// The full target. With 002's fixed K_m the K_m +15 % corners overshot up to 35 %: the
// observer integrated the identified K_m, so a valve 15–20 % faster than its model had gone that
// much further than x̂ said. The default measures the gain online (valve_gain_estimator.hpp).
TEST(RigARobustness, EveryCornerKeepsTheStepFigures) {
  for (const auto& r : results()) {
    if (r.corner.sets.empty()) continue;  // the nominal row is the reference, not a corner
    for (std::size_t i = 0; i < r.steps.size(); ++i) {
      const auto& s = r.steps[i];
      ASSERT_FALSE(s.at("settling_s").is_null()) << r.corner.name << " step " << i;
      EXPECT_LE(s.at("settling_s").get<double>(), 1.5) << r.corner.name << " step " << i;
      EXPECT_LE(s.at("overshoot_pct").get<double>(), 10.0) << r.corner.name << " step " << i;
      EXPECT_LE(s.at("steady_state_error_pct").get<double>(), 1.0) << r.corner.name << " step " << i;
    }
    EXPECT_LE(std::fabs(r.dose_pct), 2.0) << r.corner.name;
  }
}

}  // namespace
