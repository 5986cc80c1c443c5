// Paper 001's comparison on the simulated Rig A (issue 2): the fuzzy gain-scheduled PID and the
// PID of config/rig-a.toml on the rate-change scenario (001 Fig. 7 / Table 3), in-process through
// run_daemon in simulated time. Asserted: both run stably (bounded pressure, no over-pressure,
// no limit cycle at the end, IAE and L2 below sane bounds), the fuzzy tuner really retunes the
// PID (Stage 4 updates, seen in the report's controller_gains) within the Stage 3 bounds
// (001 eqs. 10–12), and the Kcr the PID tuning rests on is still the ultimate gain.
// The IAE/L2 comparison is printed, not asserted (tools/reports/fuzzy_vs_pid.py: seed means).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "closed_loop_run.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/rig_config.hpp"

namespace {

using spray::test::peak_to_peak;
using spray::test::run_closed_loop;
using spray::test::source_path;

constexpr const char* kConfig = "config/rig-a.toml";
constexpr const char* kRateChange = "config/scenarios/rate-change.toml";
constexpr const char* kZn = "tests/closed_loop_fuzzy/zn-p-only.toml";
// Documented in [controller.pid] (closed-loop Z–N experiment).
constexpr double kKcr = 11.9, kTcr = 0.40;

// The untuned PID (kp 4, ti 4 s) scored 21.9 bar·s and the Z–N PID 34.4: 10 is "tuned".
constexpr double kIaeBound = 10.0, kL2Bound = 0.5;

double column_extreme(const spray::test::Telemetry& t, const std::string& name, bool max) {
  const auto& v = t[name];
  return max ? *std::max_element(v.begin(), v.end()) : *std::min_element(v.begin(), v.end());
}

void expect_stable(const spray::test::ClosedLoopRun& r, const char* label) {
  const auto& c = r.report.at("control");
  const double iae = c.at("iae_bar_s").get<double>(), l2 = c.at("l2_bar").get<double>();
  EXPECT_LT(iae, kIaeBound) << label;
  EXPECT_LT(l2, kL2Bound) << label;
  // Bounded: inside the nozzle window's neighbourhood, below the soft over-pressure limit.
  EXPECT_LT(column_extreme(r.telemetry, "p_true_bar", true), 6.5) << label;
  EXPECT_GT(column_extreme(r.telemetry, "p_true_bar", false), 0.5) << label;
  const auto& faults = r.report.at("supervisor").at("fault_counts");
  for (const auto& [name, count] : faults.items()) {
    if (name.find("pressure") != std::string::npos) {
      EXPECT_EQ(count.get<int>(), 0) << label << ": fault " << name;
    }
  }
  // No limit cycle: the last 4 s hold one set point (2.32 bar at 1.6 m/s).
  EXPECT_LT(peak_to_peak(r.telemetry, "p_true_bar", 50.0, 54.0), 0.2) << label;
}

const nlohmann::json& gains(const spray::test::ClosedLoopRun& r) {
  return r.report.at("controller_gains");
}

TEST(FuzzyVsPid, RateChangeSideBySide) {
  const auto pid = run_closed_loop(kConfig, kRateChange, "pid");
  const auto fuzzy = run_closed_loop(kConfig, kRateChange, "fuzzy-pid");
  ASSERT_EQ(pid.report.at("controller"), "pid");
  ASSERT_EQ(fuzzy.report.at("controller"), "fuzzy-pid");
  expect_stable(pid, "pid");
  expect_stable(fuzzy, "fuzzy-pid");

  const auto fig = [](const spray::test::ClosedLoopRun& r, const char* k) {
    return r.report.at("control").at(k).get<double>();
  };
  const double pi = fig(pid, "iae_bar_s"), pl = fig(pid, "l2_bar");
  const double fi = fig(fuzzy, "iae_bar_s"), fl = fig(fuzzy, "l2_bar");
  // 001 Table 3's "Melhora" is (PID − fuzzy)/fuzzy (9.06/7.28 → 24.5 %, printed 25).
  std::printf("  rate-change, Rig A, seed 1 (001 Table 3: PID 9.060 / 2.990, fuzzy 7.280 / 2.880, "
              "improvement 25 %% / 4 %%)\n");
  std::printf("  %-10s %12s %10s\n", "controller", "IAE [bar·s]", "L2 [bar]");
  std::printf("  %-10s %12.3f %10.4f\n", "PID", pi, pl);
  std::printf("  %-10s %12.3f %10.4f\n", "PID-Fuzzy", fi, fl);
  std::printf("  %-10s %11.1f%% %9.1f%%\n", "impr.", 100 * (pi - fi) / fi, 100 * (pl - fl) / fl);
  const auto& g = gains(fuzzy);
  std::printf("  fuzzy gains: Kc %.2f..%.2f V/bar, Ti %.3f..%.3f s, Td %.4f..%.4f s, %d updates\n",
              g.at("kp_min").get<double>(), g.at("kp_max").get<double>(),
              g.at("ti_min_s").get<double>(), g.at("ti_max_s").get<double>(),
              g.at("td_min_s").get<double>(), g.at("td_max_s").get<double>(),
              g.at("changes").get<int>());
}

TEST(FuzzyVsPid, FuzzyTunerRetunesWithinStage3Bounds) {
  const auto cfg = spray::daemon::load_rig_config(
      spray::daemon::ConfigDocument::load_file(source_path(kConfig)));
  const auto& q = cfg.controllers.fuzzy_pid;
  ASSERT_GT(q.g_kc, 0.0);
  const auto fuzzy = run_closed_loop(kConfig, kRateChange, "fuzzy-pid");
  const auto& g = gains(fuzzy);
  // Stage 4 fired: the gains changed, many times (every set-point change moves E through NB…PB).
  EXPECT_GE(g.at("changes").get<int>(), 10);
  EXPECT_GT(g.at("kp_max").get<double>() - g.at("kp_min").get<double>(), q.g_kc * 0.5);
  // Stage 3: dKc, dTi, dTd ∈ (−1, 1), so Kc ∈ Kc0 ± G_KC (eq. 10), Ti ∈ Ti0 ± G_TI (eq. 11)…
  const double eps = 1e-9;
  EXPECT_GE(g.at("kp_min").get<double>(), q.kc0 - q.g_kc - eps);
  EXPECT_LE(g.at("kp_max").get<double>(), q.kc0 + q.g_kc + eps);
  EXPECT_GE(g.at("ti_min_s").get<double>(), std::max(q.ti0_s - q.g_ti_s, q.ti_min_s) - eps);
  EXPECT_LE(g.at("ti_max_s").get<double>(), q.ti0_s + q.g_ti_s + eps);
  EXPECT_GE(g.at("td_min_s").get<double>(), std::max(q.td0_s - q.g_td_s, q.td_min_s) - eps);
  EXPECT_LE(g.at("td_max_s").get<double>(), q.td0_s + q.g_td_s + eps);
}

// The trace tells fixed gains from scheduled ones: the PID, and the fuzzy PID with its stage
// gains at 0, never change theirs.
TEST(FuzzyVsPid, FixedGainsShowNoUpdates) {
  const auto pid = run_closed_loop(kConfig, kRateChange, "pid");
  EXPECT_EQ(gains(pid).at("changes").get<int>(), 0);
  EXPECT_DOUBLE_EQ(gains(pid).at("kp_min").get<double>(), gains(pid).at("kp_max").get<double>());
  const auto core = run_closed_loop(kConfig, kRateChange, "fuzzy-pid",
                                    {"controller.fuzzy_pid.g_kc=0", "controller.fuzzy_pid.g_ti_s=0",
                                     "controller.fuzzy_pid.g_td_s=0"});
  EXPECT_EQ(gains(core).at("changes").get<int>(), 0);
  std::printf("  fuzzy PID core alone (stage gains 0): IAE %.3f bar·s, L2 %.4f bar\n",
              core.report.at("control").at("iae_bar_s").get<double>(),
              core.report.at("control").at("l2_bar").get<double>());
}

// The PID tuning rests on Kcr/Tcr: P-only well below Kcr settles (in the dead zone), above it
// the pressure keeps oscillating with a period near Tcr.
TEST(FuzzyVsPid, ZieglerNicholsUltimateGainStillHolds) {
  const auto p_only = [](double kp) {
    return run_closed_loop(kConfig, kZn, "pid",
                           {"controller.pid.kp=" + std::to_string(kp), "controller.pid.ti_s=0",
                            "controller.pid.td_s=0"});
  };
  const auto below = p_only(0.8 * kKcr);
  const auto above = p_only(1.1 * kKcr);
  const double pp_below = peak_to_peak(below.telemetry, "p_true_bar", 20.0, 30.0);
  const double pp_above = peak_to_peak(above.telemetry, "p_true_bar", 20.0, 30.0);
  // Period from crossings of the window's mean.
  const auto& t = above.telemetry["t_s"];
  const auto& p = above.telemetry["p_true_bar"];
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= 20.0 && t[i] < 30.0) {
      sum += p[i];
      ++n;
    }
  ASSERT_GT(n, 0);
  const double mean = sum / n;
  std::vector<double> cross;
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i] >= 20.0 && t[i] < 30.0 && (p[i] - mean) * (p[i - 1] - mean) < 0) cross.push_back(t[i]);
  ASSERT_GE(cross.size(), 3u);
  const double period = 2.0 * (cross.back() - cross.front()) / static_cast<double>(cross.size() - 1);
  std::printf("  P-only: Kp %.2f -> p-p %.3f bar; Kp %.2f -> p-p %.3f bar, period %.3f s "
              "(documented Kcr %.1f V/bar, Tcr %.2f s)\n",
              0.8 * kKcr, pp_below, 1.1 * kKcr, pp_above, period, kKcr, kTcr);
  EXPECT_LT(pp_below, 0.05);
  EXPECT_GT(pp_above, 0.5);
  EXPECT_NEAR(period, kTcr, 0.15 * kTcr);
}

}  // namespace
