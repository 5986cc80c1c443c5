// Issue 8, "a valve that rests": the report's actuator activity (benchmarks.md, counted at the loop
// rate: reversals per second of spraying, total variation of the command, the valve's travel) for
// the shipped default on the field pass and the step scenario, and, per step, the reversals in
// its last 2 s. ctest -R RigAActuator -V prints them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "closed_loop_run.hpp"

namespace {

using spray::test::run_closed_loop;

const spray::test::ClosedLoopRun& field_pass() {
  static const auto r = run_closed_loop("config/rig-a.toml", "config/scenarios/field-pass.toml", "");
  return r;
}
const spray::test::ClosedLoopRun& step() {
  static const auto r = run_closed_loop("config/rig-a.toml", "config/scenarios/step-rig-a.toml", "");
  return r;
}

void print_actuator(const char* what, const nlohmann::json& c) {
  const auto& a = c.at("actuator");
  std::printf("  %s: reversals %.1f /s (%d in %.1f s of spraying, of %.1f s), total variation "
              "%.1f V/s, valve travel %.2f °/s\n",
              what, a.at("reversals_per_s").get<double>(), a.at("reversals").get<int>(),
              a.at("spraying_s").get<double>(), a.at("duration_s").get<double>(),
              a.at("total_variation_v_per_s").get<double>(),
              a.at("valve_travel_deg_per_s").get<double>());
}

TEST(RigAActuator, ReportCountsActivityAtTheLoopRate) {
  const auto& f = field_pass().report.at("control");
  const auto& s = step().report.at("control");
  print_actuator("field pass", f);
  print_actuator("step-rig-a", s);
  std::printf("  step-rig-a, reversals in the last 2 s of each step:");
  for (const auto& st : s.at("steps")) std::printf(" %.1f", st.at("reversals_per_s_last_2s").get<double>());
  std::printf(" /s\n  field pass: dose error %+.2f %%, on-rate distance %.1f %%; step-rig-a IAE %.3f bar·s\n",
              f.at("dose_error_pct").get<double>(), f.at("on_rate_distance_pct").get<double>(),
              s.at("iae_bar_s").get<double>());
  // Counted at the loop rate: the field pass sprays for most of its 40 s.
  const auto& a = f.at("actuator");
  EXPECT_GT(a.at("spraying_s").get<double>(), 30.0);
  EXPECT_GE(a.at("total_variation_v_per_s").get<double>(), 0.0);
  EXPECT_GT(a.at("valve_travel_deg_per_s").get<double>(), 0.0);  // the valve moved
  EXPECT_EQ(s.at("steps").size(), 5u);
}

// Issue 8 targets for the shipped default.
TEST(RigAActuator, FieldPassValveRests) {
  const auto& c = field_pass().report.at("control");
  EXPECT_LE(c.at("actuator").at("reversals_per_s").get<double>(), 5.0);
  EXPECT_LE(c.at("actuator").at("total_variation_v_per_s").get<double>(), 40.0);
  EXPECT_LE(std::fabs(c.at("dose_error_pct").get<double>()), 1.0);
}

// Measured 92.6 % (was 91.7 % before the speed estimate's output slew and ramp preview, config
// [setpoint] speed_output_slew_mps2, speed_ramp_accel_deadband_mps2). The wheel slip still
// decides most of it: tools/reports/field_pass_limits.py runs six soil seeds (88.3–92.6 %).
TEST(RigAActuator, FieldPassOnRate) {
  const auto& c = field_pass().report.at("control");
  EXPECT_GE(c.at("on_rate_distance_pct").get<double>(), 92.0);
}

TEST(RigAActuator, StepsKeepTheirFiguresAndRestAtTheEnd) {
  const auto& c = step().report.at("control");
  EXPECT_LE(c.at("iae_bar_s").get<double>(), 1.10 * 2.258);  // at most 10 % above issue 2's
  for (const auto& s : c.at("steps")) {
    ASSERT_FALSE(s.at("settling_s").is_null()) << "t=" << s.at("t_s");
    EXPECT_LE(s.at("settling_s").get<double>(), 1.0) << "t=" << s.at("t_s");
    EXPECT_LE(s.at("overshoot_pct").get<double>(), 5.0) << "t=" << s.at("t_s");
    EXPECT_LE(s.at("steady_state_error_pct").get<double>(), 1.0) << "t=" << s.at("t_s");
    EXPECT_LE(s.at("reversals_per_s_last_2s").get<double>(), 1.0) << "t=" << s.at("t_s");
  }
}

}  // namespace
