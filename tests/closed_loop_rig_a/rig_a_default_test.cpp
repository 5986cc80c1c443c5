// The shipped default (config/rig-a.toml, smc2 tuned) against the benchmark targets of issue 2
// on the simulated Rig A: every step of the step scenario settles within 1.0 s (±2 %), overshoots
// at most 5 % and keeps a steady-state error of at most 1 %; the field pass keeps the dose error
// within ±2 %. Figures are the report's (benchmarks.md definitions, true pressure).
#include <gtest/gtest.h>

#include <cstdio>

#include "closed_loop_run.hpp"

namespace {

using spray::test::run_closed_loop;

TEST(RigADefault, EveryStepMeetsTheTargets) {
  const auto r = run_closed_loop("config/rig-a.toml", "config/scenarios/step-rig-a.toml", "");
  ASSERT_EQ(r.report.at("controller"), "smc2");
  const auto& c = r.report.at("control");
  std::printf("  step scenario, default smc2: IAE %.3f bar·s, L2 %.4f bar\n",
              c.at("iae_bar_s").get<double>(), c.at("l2_bar").get<double>());
  const auto& steps = c.at("steps");
  ASSERT_EQ(steps.size(), 5u);
  for (const auto& s : steps) {
    const bool settled = !s.at("settling_s").is_null();
    std::printf("  t=%4.1f s %.1f -> %.1f bar: settling %s s, overshoot %.2f %%, SSE %.3f %%\n",
                s.at("t_s").get<double>(), s.at("from_bar").get<double>(),
                s.at("to_bar").get<double>(),
                settled ? std::to_string(s.at("settling_s").get<double>()).c_str() : "never",
                s.at("overshoot_pct").get<double>(), s.at("steady_state_error_pct").get<double>());
    ASSERT_TRUE(settled) << "step at t=" << s.at("t_s");
    EXPECT_LE(s.at("settling_s").get<double>(), 1.0) << "step at t=" << s.at("t_s");
    EXPECT_LE(s.at("overshoot_pct").get<double>(), 5.0) << "step at t=" << s.at("t_s");
    EXPECT_LE(s.at("steady_state_error_pct").get<double>(), 1.0) << "step at t=" << s.at("t_s");
  }
}

// The step scenario starts at its 2 bar set point. A law started from the first pressure sample
// reads the pump's ripple in it as an error and drives the valve (a 12 % dip); after the filter
// warm-up ([filters] warmup_ms) there is nothing to correct and the valve stays.
TEST(RigADefault, StartUpDoesNotChaseTheFirstSample) {
  const auto dip_pct = [](const spray::test::ClosedLoopRun& r) {
    return 100.0 * spray::test::peak_to_peak(r.telemetry, "p_true_bar", 0.0, 5.0) / 2.0;
  };
  const auto shipped = run_closed_loop("config/rig-a.toml", "config/scenarios/step-rig-a.toml", "");
  const auto at_once = run_closed_loop("config/rig-a.toml", "config/scenarios/step-rig-a.toml", "",
                                       {"filters.warmup_ms=0"});
  std::printf("  first 5 s at 2 bar, true pressure peak-to-peak: %.1f %% with the 100 ms warm-up, "
              "%.1f %% without\n", dip_pct(shipped), dip_pct(at_once));
  EXPECT_LT(dip_pct(shipped), 2.0);
  EXPECT_GT(dip_pct(at_once), 5.0);  // what the warm-up is for: the test can fail
}

TEST(RigADefault, FieldPassDose) {
  const auto r = run_closed_loop("config/rig-a.toml", "config/scenarios/field-pass.toml", "");
  const auto& c = r.report.at("control");
  const double dose = c.at("dose_error_pct").get<double>();
  const double on_rate = c.at("on_rate_distance_pct").get<double>();
  std::printf("  field pass, default: dose error %+.2f %%, on-rate distance %.1f %%, IAE %.3f bar·s\n",
              dose, on_rate, c.at("iae_bar_s").get<double>());
  EXPECT_GE(dose, -2.0);
  EXPECT_LE(dose, 2.0);
  // Issue target: >= 90 % (reached: 90.1 %). The constant-acceleration Kalman speed estimate with
  // its direction-aware lead (86.4 → 89.4 %) and the section-aware valve map (→ 90.1 %) carry it;
  // ≈ 1.3 m of the 78 m are physically lost (below ≈ 1.1 m/s the 1 bar nozzle floor over-doses).
  EXPECT_GE(on_rate, 90.0);
}

// The section-aware map is what removes the pressure jump of the headland switch (20 s: half the
// sections off): without it the law and the section-change feed-forward aim at the nominal-map
// angle. Judged on that change's peak (control.sections[]), not on the on-rate distance: since
// the two speed models and the field pass's wheel slip, the on-rate figure moves by a few tenths
// either way with the map and is decided by the slip (tools/reports/field_pass_limits.py).
TEST(RigADefault, FieldPassSectionAwareMapHelps) {
  const auto with = run_closed_loop("config/rig-a.toml", "config/scenarios/field-pass.toml", "");
  const auto without = run_closed_loop("config/rig-a.toml", "config/scenarios/field-pass.toml", "",
                                       {"controller.smc2.pump_flow_lpm=0"});
  const auto headland_peak = [](const nlohmann::json& report) {
    for (const auto& s : report.at("control").at("sections"))
      if (s.at("from_mask").get<int>() == 15 && s.at("to_mask").get<int>() == 3)
        return s.at("peak_deviation_pct").get<double>();
    ADD_FAILURE() << "no 15 -> 3 section change in the field pass report";
    return 0.0;
  };
  const double peak_with = headland_peak(with.report);
  const double peak_without = headland_peak(without.report);
  std::printf("  field pass headland switch (4 -> 2 sections): peak %.1f %% with the section-aware "
              "map, %.1f %% with the nominal map; on-rate distance %.1f %% / %.1f %%\n",
              peak_with, peak_without,
              with.report.at("control").at("on_rate_distance_pct").get<double>(),
              without.report.at("control").at("on_rate_distance_pct").get<double>());
  EXPECT_LT(peak_with, 0.6 * peak_without);
}

}  // namespace
