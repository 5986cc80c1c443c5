// Stability of paper 002's sliding-mode laws on the simulated Rig A (002 §6), step scenario
// 2-4-3-5-2 bar, paper parameters (config/rig-a-paper.toml), gain E raised as the paper did.
// Metrics, from the 100 Hz telemetry (true pressure, observer estimate x̂):
//  - settled: peak-to-peak of the true pressure over the last 2 s of every 5 s step;
//  - sustained oscillation: peak-to-peak over the last 2 s of the run (set point 2 bar);
//  - bounded: x̂ stays within the valve's mechanical travel (60–90°, [sim.rig_a]) and the
//    pressure never trips the supervisor's over-pressure limits (6.5 / 6.9 bar, check valve 7).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "closed_loop_run.hpp"

namespace {

using spray::test::ClosedLoopRun;
using spray::test::peak_to_peak;
using spray::test::run_closed_loop;

constexpr const char* kPaper = "config/rig-a-paper.toml";
constexpr const char* kStep = "config/scenarios/step-rig-a.toml";
constexpr double kTravelMinDeg = 60.0, kTravelMaxDeg = 90.0;

ClosedLoopRun run_paper(const char* law, double e) {
  return run_closed_loop(kPaper, kStep, law,
                         {std::string("controller.") + law + ".E=" + std::to_string(e)});
}

double max_step_tail_p2p(const ClosedLoopRun& r) {
  double m = 0.0;
  for (int k = 0; k < 5; ++k) m = std::max(m, peak_to_peak(r.telemetry, "p_true_bar", 5.0 * k + 3.0, 5.0 * k + 5.0));
  return m;
}

bool observer_within_travel(const ClosedLoopRun& r) {
  for (double x : r.telemetry["observer_x_deg"]) {
    if (x == 0.0) continue;  // telemetry's "no estimate": the law not running ([filters] warmup_ms)
    if (!(x >= kTravelMinDeg && x <= kTravelMaxDeg)) return false;
  }
  return true;
}

int over_pressure_faults(const ClosedLoopRun& r) {
  const auto& f = r.report.at("supervisor").at("fault_counts");
  return f.at("over_pressure").get<int>() + f.at("over_pressure_hard").get<int>();
}

void print(const char* what, const ClosedLoopRun& r) {
  const auto& x = r.telemetry["observer_x_deg"];
  const auto& p = r.telemetry["p_true_bar"];
  std::printf("  %-22s step tails p2p max %.3f bar, last 2 s p2p %.3f bar, p_true %.2f..%.2f bar, "
              "x̂ %.3g..%.3g deg\n",
              what, max_step_tail_p2p(r), peak_to_peak(r.telemetry, "p_true_bar", 23.0, 25.0),
              *std::min_element(p.begin(), p.end()), *std::max_element(p.begin(), p.end()),
              *std::min_element(x.begin(), x.end()), *std::max_element(x.begin(), x.end()));
}

TEST(RigAStability, Law1PaperGainSettlesNearEverySetPoint) {
  const ClosedLoopRun r = run_paper("smc1", 7.0);
  print("smc1 E=7 h^=0.15", r);
  EXPECT_LT(max_step_tail_p2p(r), 0.1);  // at rest: no oscillation left in any step
  for (const auto& s : r.report.at("control").at("steps")) {
    // Near, not at: the paper's u_d/K_m < c0 leaves an offset band of a few per cent (rigs.md).
    EXPECT_LT(s.at("steady_state_error_pct").get<double>(), 3.0) << "step at t=" << s.at("t_s");
  }
  EXPECT_TRUE(observer_within_travel(r));
  EXPECT_EQ(over_pressure_faults(r), 0);
}

TEST(RigAStability, Law1PastTheorem1OscillatesThenRunsAway) {
  // E = 12 > π/(2·h_max) = 7.85: with ĥ = 0.15 s the observer's own delayed feedback E·ĥ = 1.8
  // exceeds π/2 — a sustained oscillation of ±0.25 bar and more around 2 bar (E = 7: none).
  const ClosedLoopRun r12 = run_paper("smc1", 12.0);
  print("smc1 E=12", r12);
  EXPECT_GT(peak_to_peak(r12.telemetry, "p_true_bar", 23.0, 25.0), 0.3);
  // A little further (the paper: "after 11, the pressure went to its maximum value") the
  // estimate runs away; the valve's stops bound the real angle, the pressure swings 1–5 bar.
  const ClosedLoopRun r14 = run_paper("smc1", 14.0);
  print("smc1 E=14", r14);
  EXPECT_FALSE(observer_within_travel(r14));
  EXPECT_GT(peak_to_peak(r14.telemetry, "p_true_bar", 23.0, 25.0), 1.0);
}

TEST(RigAStability, Law2StaysBoundedAtGain30) {
  // ĥ = 0 (002 §6): the observer has no delayed self-feedback, so E is not held to Theorem 1.
  // Bounded: x̂ within the valve's travel, no over-pressure. Not quiet: on this rig model the
  // delay switching with direction makes the measured angle jump, E·(x − x̂) then saturates
  // the motor and a limit cycle of about 2 bar peak-to-peak remains (the paper saw decaying
  // oscillations); printed, asserted only as below the over-pressure limits.
  const ClosedLoopRun r = run_paper("smc2", 30.0);
  print("smc2 E=30 h^=0", r);
  EXPECT_TRUE(observer_within_travel(r));
  EXPECT_EQ(over_pressure_faults(r), 0);
  const auto& p = r.telemetry["p_true_bar"];
  EXPECT_LT(*std::max_element(p.begin(), p.end()), 6.5);
}

TEST(RigAStability, TunedDefaultNeedsTheorem1WithDirectionDelay) {
  // The default's ĥ follows the motor direction (up to 0.2 s), so its observer is bound by
  // Theorem 1 (E < 7.85): just below it, it settles; at E = 30 it does not: the estimate swings
  // across the valve's travel and the pressure with it (0–6 bar). This is why config/rig-a.toml
  // keeps E = 3.
  const ClosedLoopRun ok = run_closed_loop("config/rig-a.toml", kStep, "smc2",
                                           {"controller.smc2.E=7.5"});
  print("default smc2 E=7.5", ok);
  EXPECT_TRUE(observer_within_travel(ok));
  EXPECT_LT(max_step_tail_p2p(ok), 0.2);
  const ClosedLoopRun bad = run_closed_loop("config/rig-a.toml", kStep, "smc2",
                                            {"controller.smc2.E=30"});
  print("default smc2 E=30", bad);
  EXPECT_GT(max_step_tail_p2p(bad), 1.0);
}

}  // namespace
