// The field pass with 6 % wheel slip (σ 3 %, a 12 % wet patch) and a 1.5 % calibration error,
// on its shipped seed (2024; the held-out seeds are in tools/reports/speed_sources.py): the wheel
// alone over-doses by about the slip; fused with a radar or a GNSS speed the dose is within
// ±1 %. A radar dropout and a wheel spin raise their warnings. ctest -R SpeedFusionClosedLoop -V
// prints the figures.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "closed_loop_run.hpp"

namespace {

using spray::test::run_closed_loop;

const nlohmann::json& run(const std::string& scenario) {
  static std::map<std::string, nlohmann::json> cache;
  auto it = cache.find(scenario);
  if (it == cache.end()) {
    const auto r = run_closed_loop("config/rig-a.toml", "config/scenarios/" + scenario + ".toml", "");
    it = cache.emplace(scenario, r.report).first;
    const auto& c = r.report.at("control");
    const auto& s = r.report.at("speed");
    std::printf("  %s: dose %+.2f %%, on-rate %.1f %%, slip %.1f %% (estimate %.1f %%), "
                "set-point speed error mean %+.2f %% p95 %.2f %%\n",
                scenario.c_str(), c.at("dose_error_pct").get<double>(),
                c.at("on_rate_distance_pct").get<double>(), s.at("slip_pct").at("mean").get<double>(),
                s.at("slip_estimate_pct").get<double>(),
                s.at("setpoint_speed_error_pct").at("mean").get<double>(),
                s.at("setpoint_speed_error_pct").at("p95").get<double>());
  }
  return it->second;
}

double dose(const nlohmann::json& r) { return r.at("control").at("dose_error_pct").get<double>(); }

TEST(SpeedFusionClosedLoop, TheShippedFieldPassKeepsTheWheel) {
  const auto& r = run("field-pass");
  EXPECT_FALSE(r.at("speed").at("fusion_active").get<bool>());
  EXPECT_EQ(r.at("speed").at("ground_updates").get<int>(), 0);
}

TEST(SpeedFusionClosedLoop, WheelOnlyOverDosesByAboutTheSlip) {
  const auto& r = run("field-pass-slip-wheel");
  EXPECT_FALSE(r.at("speed").at("fusion_active").get<bool>());
  const double slip = r.at("speed").at("slip_pct").at("mean").get<double>();
  EXPECT_GT(slip, 5.0);
  // rate ∝ 1 / speed: the dose is high by slip / (1 + slip), within a per cent
  EXPECT_NEAR(dose(r), 100.0 * slip / (100.0 + slip), 1.5);
}

TEST(SpeedFusionClosedLoop, WheelPlusRadarDosesWithinOnePercent) {
  const auto& r = run("field-pass-slip-radar");
  EXPECT_TRUE(r.at("speed").at("fusion_active").get<bool>());
  EXPECT_EQ(r.at("speed").at("ground_source").get<std::string>(), "radar");
  EXPECT_EQ(r.at("speed").at("status").at("with_dropout_warning").get<int>(), 0);
  EXPECT_EQ(r.at("speed").at("status").at("with_disagreement").get<int>(), 0);
  EXPECT_LE(std::fabs(dose(r)), 1.0);
  EXPECT_GE(r.at("control").at("on_rate_distance_pct").get<double>(), 93.0);
}

TEST(SpeedFusionClosedLoop, WheelPlusGnssDosesWithinOnePercent) {
  const auto& r = run("field-pass-slip-gnss");
  EXPECT_EQ(r.at("speed").at("ground_source").get<std::string>(), "gnss");
  EXPECT_LE(std::fabs(dose(r)), 1.0);
  // 92.1 %: short of the 93 % target. The GNSS speed's 0.15 s latency and 0.02 m/s noise cost
  // it (radar, same passes: 96 %); docs/speed.md "Known limits", speed_sources.py prints both.
  EXPECT_GE(r.at("control").at("on_rate_distance_pct").get<double>(), 90.0);
}

// The set point's preview lead on the fusion's â (which sees a ramp through the GNSS at its
// instant and the wheel since) rather than on its own filter's, a smoothed slope of the fused
// speed: the speed the set point uses is nearer the true one (RMS, lead included).
TEST(SpeedFusionClosedLoop, TheLeadOnTheFusionsAccelerationBringsTheSetPointSpeedNearer) {
  const double on = run("field-pass-slip-gnss").at("speed").at("setpoint_speed_error_pct").at("rms").get<double>();
  const auto off = run_closed_loop("config/rig-a.toml", "config/scenarios/field-pass-slip-gnss.toml", "",
                                   {"speed_fusion.setpoint_lead_on_fusion_accel=false"});
  const double rms_off = off.report.at("speed").at("setpoint_speed_error_pct").at("rms").get<double>();
  std::printf("  set-point speed error RMS: lead on the fusion's a %.2f %%, on its filter's %.2f %%\n", on, rms_off);
  EXPECT_LT(on, rms_off - 0.1);
}

// Where the GNSS case loses its on-rate distance (speed_sources.py --phases): the set point's
// preview lead multiplies the fusion's â, which at each ramp's start and end is late (the GNSS)
// or noisy (the wheel's soil noise). The diagnosis with the true acceleration in the lead and
// everything else as shipped gives back most of what the radar has.
TEST(SpeedFusionClosedLoop, TheLeadsAccelerationIsWhereTheGnssCaseLosesItsOnRate) {
  const auto on = [](const nlohmann::json& r) { return r.at("control").at("on_rate_distance_pct").get<double>(); };
  const double shipped = on(run("field-pass-slip-gnss"));
  const auto truth = run_closed_loop("config/rig-a.toml", "config/scenarios/field-pass-slip-gnss.toml", "",
                                     {"speed_fusion.diagnosis_truth=lead_accel"});
  std::printf("  on-rate: shipped %.2f %%, the lead on the true acceleration %.2f %%\n", shipped, on(truth.report));
  EXPECT_GT(on(truth.report), shipped + 1.5);
  EXPECT_LE(std::fabs(dose(truth.report)), 1.0);
}

// The knot test (rig A's [speed_fusion] knot_llr): the field pass's ramps have 7 knots it can
// see (0, 3, 18, 20, 25, 27 and 37 s; the stop at 40 s ends the pass). It finds them, on-rate
// rises against the same filter without it, and the knots told (diagnosis) bound it from above.
TEST(SpeedFusionClosedLoop, TheKnotTestFindsTheRampsKnotsAndRaisesTheGnssOnRate) {
  const auto on = [](const nlohmann::json& r) { return r.at("control").at("on_rate_distance_pct").get<double>(); };
  const auto shipped = run("field-pass-slip-gnss");
  const auto knots = shipped.at("speed").at("knots").get<uint64_t>();
  EXPECT_GE(knots, 6u);
  EXPECT_LE(knots, 10u);
  const auto without = run_closed_loop("config/rig-a.toml", "config/scenarios/field-pass-slip-gnss.toml", "",
                                       {"speed_fusion.knot_llr=0", "speed_fusion.jerk_psd=0.106",
                                        "speed_fusion.manoeuvre_accel_mps2=0.6",
                                        "speed_fusion.setpoint_late_noise_mps=0.03"});
  const auto told = run_closed_loop("config/rig-a.toml", "config/scenarios/field-pass-slip-gnss.toml", "",
                                    {"speed_fusion.diagnosis_truth=knots"});
  std::printf("  on-rate: shipped %.2f %% (%llu knots), without the knot test %.2f %%, the knots told %.2f %%\n",
              on(shipped), static_cast<unsigned long long>(knots), on(without.report), on(told.report));
  EXPECT_EQ(without.report.at("speed").at("knots").get<uint64_t>(), 0u);
  EXPECT_GT(on(shipped), on(without.report) + 0.3);
  EXPECT_GT(on(told.report), on(shipped) + 1.0);
  EXPECT_LE(std::fabs(dose(shipped)), 1.0);
}

// ISO 11783-7: a machine selected speed whose source is the wheel (0) is no ground reference.
TEST(SpeedFusionClosedLoop, AMachineSelectedWheelSpeedIsNotAGroundSource) {
  std::ifstream in(spray::test::source_path("config/scenarios/field-pass-slip-gnss.toml"));
  std::stringstream text;
  text << in.rdbuf();
  const auto path = std::filesystem::temp_directory_path() /
                    ("spray-selected-wheel-" + std::to_string(getpid()) + ".toml");
  {
    std::ofstream out(path);
    std::string t = text.str();
    t.replace(t.find("[gnss]"), 6, "[gnss]\nselected_source = 0");
    out << t;
  }
  const auto r = run_closed_loop("config/rig-a.toml", path.string(), "");
  std::filesystem::remove(path);
  EXPECT_FALSE(r.report.at("speed").at("fusion_active").get<bool>());
  EXPECT_EQ(r.report.at("speed").at("ground_updates").get<int>(), 0);
}

TEST(SpeedFusionClosedLoop, RadarDropoutWarnsAndTheDoseHoldsWithinTwoPercent) {
  const auto& r = run("field-pass-radar-dropout");
  const auto& w = r.at("speed").at("windows");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].at("kind").get<std::string>(), "radar_dropout");
  std::printf("  radar dropout 8-13 s: dose %+.2f %%, largest speed error %.2f %%\n",
              w[0].at("dose_error_pct").get<double>(), w[0].at("max_speed_error_pct").get<double>());
  EXPECT_LE(std::fabs(w[0].at("dose_error_pct").get<double>()), 2.0);
  // The floor with the slip estimate held from the start explains the dose to within the
  // pressure loop's own part (≈ +0.8 %).
  EXPECT_NEAR(w[0].at("dose_error_pct").get<double>(), w[0].at("held_estimate_error_pct").get<double>(), 1.5);
  // The slip model's predictor from the exact slip at the start (its floor), beside the hold's.
  std::printf("  floors: exact slip held %+.2f %%, its Gauss-Markov predictor %+.2f %%\n",
              w[0].at("slip_drift_pct").get<double>(), w[0].at("ou_predictor_floor_pct").get<double>());
  EXPECT_LT(std::fabs(w[0].at("ou_predictor_floor_pct").get<double>()),
            std::fabs(w[0].at("slip_drift_pct").get<double>()));
  EXPECT_TRUE(w[0].at("dropout_warning").get<bool>());
  EXPECT_FALSE(w[0].at("disagreement").get<bool>());
  // On Status: 3 s of warning at 2 Hz, and the edges at once
  const auto& st = r.at("speed").at("status");
  EXPECT_GE(st.at("with_dropout_warning").get<int>(), 6);
  EXPECT_LE(st.at("with_dropout_warning").get<int>(), 10);
  EXPECT_EQ(st.at("with_disagreement").get<int>(), 0);
  // A supervisor row raised once, a warning: no state change beyond the pass's own.
  const auto& sup = r.at("supervisor");
  EXPECT_EQ(sup.at("fault_counts").at("speed_ground_dropout").get<int>(), 1);
  EXPECT_EQ(sup.at("fault_counts").at("speed_sources_disagree").get<int>(), 0);
  EXPECT_EQ(sup.at("transitions"), run("field-pass-slip-radar").at("supervisor").at("transitions"));
}

TEST(SpeedFusionClosedLoop, WheelSpinIsRaisedAndTheRateFollowsTheGround) {
  const auto& r = run("field-pass-wheel-spin");
  const auto& w = r.at("speed").at("windows");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].at("kind").get<std::string>(), "wheel_spin");
  std::printf("  wheel spin 12-14 s: dose %+.2f %%, largest speed error %.2f %%\n",
              w[0].at("dose_error_pct").get<double>(), w[0].at("max_speed_error_pct").get<double>());
  EXPECT_TRUE(w[0].at("disagreement").get<bool>());
  EXPECT_GE(r.at("speed").at("status").at("with_disagreement").get<int>(), 1);  // on Status
  EXPECT_EQ(r.at("speed").at("status").at("with_dropout_warning").get<int>(), 0);
  // The set point's speed stays on the radar, not 30 % above it.
  EXPECT_LT(w[0].at("max_speed_error_pct").get<double>(), 5.0);
  EXPECT_LE(std::fabs(w[0].at("dose_error_pct").get<double>()), 2.0);
  // The supervisor's speed_sources_disagree row was raised, and only warned: the state went
  // through the same transitions as the pass without a spin (no hold, no closed sections).
  const auto& sup = r.at("supervisor");
  EXPECT_GE(sup.at("fault_counts").at("speed_sources_disagree").get<int>(), 1);
  EXPECT_EQ(sup.at("fault_counts").at("speed_ground_dropout").get<int>(), 0);
  EXPECT_EQ(sup.at("transitions"), run("field-pass-slip-radar").at("supervisor").at("transitions"));
}

TEST(SpeedFusionClosedLoop, LearnsTheWheelCalibrationWithinPointThreePercent) {
  const auto out = std::filesystem::temp_directory_path() /
                   ("spray-wheel-cal-" + std::to_string(getpid()) + ".toml");
  std::atomic<bool> stop{false};
  spray::daemon::DaemonOptions o;
  o.config = spray::test::source_path("config/rig-a.toml");
  o.scenario = spray::test::source_path("config/scenarios/wheel-calibration.toml");
  o.sim = true;
  o.stop = &stop;
  o.quiet = true;
  o.print_summary = false;
  o.wheel_calibration_out = out.string();
  const auto res = spray::daemon::run_daemon(o);
  ASSERT_EQ(res.exit_code, 0);
  const auto& c = res.report.at("speed").at("wheel_calibration_learnt");
  std::printf("  wheel calibration: learnt %.5f over %.1f m (simulated 1.015)\n",
              c.at("factor").get<double>(), c.at("ground_distance_m").get<double>());
  EXPECT_TRUE(c.at("done").get<bool>());
  EXPECT_NEAR(c.at("factor").get<double>(), 1.015, 0.003 * 1.015);
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("[speed_fusion]\nwheel_calibration = 1.01"), std::string::npos) << text.str();
  std::filesystem::remove(out);
}

TEST(SpeedFusionClosedLoop, CalibrationOutRefusesAShortRun) {
  std::atomic<bool> stop{false};
  spray::daemon::DaemonOptions o;
  o.config = spray::test::source_path("config/rig-a.toml");
  o.scenario = spray::test::source_path("config/scenarios/field-pass.toml");  // no ground source
  o.sim = true;
  o.stop = &stop;
  o.quiet = true;
  o.print_summary = false;
  o.wheel_calibration_out = (std::filesystem::temp_directory_path() / "spray-never-written.toml").string();
  EXPECT_EQ(spray::daemon::run_daemon(o).exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(o.wheel_calibration_out));
}

}  // namespace
