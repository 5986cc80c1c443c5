// The safety watch on the simulated Rig A, faults injected through the simulated nodes'
// faults(): an over-pressure (a transducer reading 5 bar high while the motor drives) and a
// silent transducer. The experiment must stop within the configured deadlines, release the
// valve (0 V, output disabled at the node) and leave the valve where it was.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "spray/can/dbc_parser.hpp"
#include "spray/sim/sim_world.hpp"
#include "spray/tune/experiments.hpp"
#include "spray/tune/tune_app.hpp"
#include "tune_test_support.hpp"

namespace {

using namespace spray::tune;

struct Injected {
  std::optional<double> t_s;
  double motor_v = 0.0;
};

// Arms the fault the first time after 2 s that the node drives the motor at more than 4 V.
std::function<void(double, spray::sim::SimWorld&)> inject_when_driving(Injected& at, bool over_pressure) {
  return [&at, over_pressure](double t, spray::sim::SimWorld& w) {
    if (at.t_s || t < 2.0 || std::fabs(w.nodes().motor_voltage_v()) < 4.0) return;
    at.t_s = t;
    at.motor_v = w.nodes().motor_voltage_v();
    if (over_pressure) w.nodes().faults().pressure_offset_bar = 5.0;
    else w.nodes().faults().pressure_silent = true;
  };
}

void expect_abort(bool over_pressure, AbortReason want, double deadline_s) {
  const auto cfg = test::load_with(test::source_path("config/rig-a.toml"), {});
  const auto db = spray::can::load_dbc_file(cfg.dbc_path);
  auto s = RigSession::simulated(cfg, db);
  Injected at;
  s->set_script(inject_when_driving(at, over_pressure));
  try {
    run_rig_a(*s, cfg, {kRigAExperiments.begin(), kRigAExperiments.end()}, RigAExperimentParams{}, Smc2DesignParams{});
    FAIL() << "no abort";
  } catch (const ExperimentAborted& e) {
    ASSERT_TRUE(at.t_s);
    EXPECT_EQ(e.reason(), want) << e.what();
    EXPECT_GT(e.t_s(), *at.t_s);
    EXPECT_LT(e.t_s() - *at.t_s, deadline_s) << e.what();
    EXPECT_GT(std::fabs(at.motor_v), 4.0);
    // Released: the node's output is off and 0 V, the valve stays where it stopped.
    auto& nodes = s->world()->nodes();
    EXPECT_FALSE(nodes.motor_enabled());
    EXPECT_EQ(nodes.motor_voltage_v(), 0.0);
    const double x = s->world()->plant().actuator_position();
    s->release(0.5);
    EXPECT_DOUBLE_EQ(s->world()->plant().actuator_position(), x);
    std::printf("  %s: injected at %.3f s while driving %+.1f V, aborted at %.3f s (+%.0f ms)\n", to_string(want),
                *at.t_s, at.motor_v, e.t_s(), 1e3 * (e.t_s() - *at.t_s));
  }
}

TEST(SprayTuneSafety, OverPressureAbortsAndReleasesTheValve) {
  // The causal filter needs ~20 ms to pass 6.5 bar, then supervisor.soft_limit_ms = 20 ms.
  expect_abort(true, AbortReason::OverPressure, 0.08);
}

TEST(SprayTuneSafety, StalePressureAbortsAndReleasesTheValve) {
  // can.pressure.stale_after_ms = 20 ms.
  expect_abort(false, AbortReason::PressureStale, 0.025);
}

TEST(SprayTuneSafety, RunTuneReportsTheAbortAndWritesNoConfig) {
  const std::string dir = test::scratch_dir("safety");
  TuneOptions o;
  o.config = test::source_path("config/rig-a.toml");
  o.sim = true;
  o.out = dir + "/tuned.toml";
  o.report = dir + "/tune.json";
  Injected at;
  o.sim_script = inject_when_driving(at, true);
  const TuneOutcome out = run_tune(o);
  EXPECT_EQ(out.exit_code, kExitAborted);
  EXPECT_EQ(out.abort, AbortReason::OverPressure);
  EXPECT_EQ(out.report.at("aborted").at("reason"), "over_pressure");
  EXPECT_FALSE(std::filesystem::exists(o.out));
  EXPECT_TRUE(std::filesystem::exists(o.report));
  std::filesystem::remove_all(dir);
}

TEST(TuneSafetyMonitor, JudgesEachInput) {
  SafetyLimits l;
  l.soft_limit_bar = 6.5;
  l.soft_limit_ns = 20'000'000;
  l.pressure_stale_ns = 20'000'000;
  l.startup_ns = 1'000'000'000;
  SafetyMonitor m(l);
  spray::daemon::RigInputs in{};
  in.pressure_valid = true;
  in.pressure_age_ns = 1'000'000;
  in.valve_heartbeat_age_ns = 10'000'000;
  EXPECT_EQ(m.check(0, in, false, 0.0), AbortReason::None);           // start-up grace
  EXPECT_EQ(m.check(1'100'000'000, in, false, 0.0), AbortReason::NoPressure);
  SafetyMonitor m2(l);
  EXPECT_EQ(m2.check(0, in, true, 7.0), AbortReason::None);           // over, not yet for 20 ms
  EXPECT_EQ(m2.check(10'000'000, in, true, 7.0), AbortReason::None);
  EXPECT_EQ(m2.check(15'000'000, in, true, 6.0), AbortReason::None);  // back under: restarts
  EXPECT_EQ(m2.check(30'000'000, in, true, 7.0), AbortReason::None);
  EXPECT_EQ(m2.check(50'000'000, in, true, 7.0), AbortReason::OverPressure);
  in.pressure_age_ns = 21'000'000;
  EXPECT_EQ(m2.check(60'000'000, in, true, 3.0), AbortReason::PressureStale);
  in.pressure_age_ns = 1'000'000;
  in.valve_heartbeat_age_ns = 400'000'000;
  EXPECT_EQ(m2.check(70'000'000, in, true, 3.0), AbortReason::ValveHeartbeatLost);
}

}  // namespace
