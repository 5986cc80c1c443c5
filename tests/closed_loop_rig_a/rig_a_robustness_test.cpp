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
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/rig_config.hpp"

namespace {

using spray::test::run_closed_loop;

struct Corner {
  std::string name;
  std::vector<std::string> sets;
};

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// The 8 corners, scaled from the shipped [sim.rig_a] values; the nominal rig first (row 0).
std::vector<Corner> corners() {
  auto doc = spray::daemon::ConfigDocument::load_file(spray::test::source_path("config/rig-a.toml"));
  const auto cfg = spray::daemon::load_rig_config(doc);
  const auto& p = cfg.sim.rig_a;
  std::string amps = "[", sigma = num(1.5 * p.noise.sensor_sigma_bar);
  for (std::size_t i = 0; i < p.noise.harmonics.size(); ++i)
    amps += (i ? ", " : "") + num(1.5 * p.noise.harmonics[i].amplitude_bar);
  amps += "]";
  std::vector<Corner> out{{"nominal", {}}};
  for (double d : {0.75, 1.25})
    for (double z : {0.85, 1.15})
      for (double k : {0.85, 1.15}) {
        char name[64];
        std::snprintf(name, sizeof name, "h %+3.0f%% dz %+3.0f%% Km %+3.0f%%", (d - 1) * 100,
                      (z - 1) * 100, (k - 1) * 100);
        out.push_back({name,
                       {"sim.rig_a.delay_up_s=" + num(d * p.delay_up_s),
                        "sim.rig_a.delay_down_s=" + num(d * p.delay_down_s),
                        "sim.rig_a.c0_v=" + num(z * p.c0_v), "sim.rig_a.c1_v=" + num(z * p.c1_v),
                        "sim.rig_a.k_m_deg_per_vs=" + num(k * p.k_m_deg_per_v_s),
                        "sim.rig_a.pulsation_amplitude_bar=" + amps,
                        "sim.rig_a.sensor_noise_sigma_bar=" + sigma}});
      }
  return out;
}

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
