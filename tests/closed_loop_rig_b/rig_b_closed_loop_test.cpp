// Rig B (paper 000) closed loop: config/rig-b.toml on the simulated rig, in simulated time.
//  - the gain-scheduled PI with 000 Table 3's gains settles every step of step-rig-b;
//  - the [sim.rig_b] tau_scale reproduces 000 Table 2's open-loop experiment (the calibration
//    argued in config/rig-b.toml);
//  - the last step (14 → 7 bar) is travel-limited: no controller gets far below 2 %;
//  - the other laws that output an aperture configure and run; the volt laws are refused.
#include <gtest/gtest.h>

#include "closed_loop_run.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "spray/control/gain_schedule.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/daemon_app.hpp"
#include "spray/daemon/rig_config.hpp"
#include "spray/sim/rig_b_plant.hpp"

namespace {

using spray::daemon::SupervisorEvent;
using spray::test::source_path;

const std::string kConfig = "config/rig-b.toml";
const std::string kScenario = "config/scenarios/step-rig-b.toml";


spray::daemon::RigConfig load_config(const std::vector<std::string>& sets = {}) {
  auto doc = spray::daemon::ConfigDocument::load_file(source_path(kConfig));
  for (const auto& s : sets) doc.apply_override(s);
  return spray::daemon::load_rig_config(doc);
}

spray::test::ClosedLoopRun run(const std::string& controller,
                               const std::vector<std::string>& sets = {}) {
  return spray::test::run_closed_loop(kConfig, kScenario, controller, sets);
}

int faults_raised(const std::vector<SupervisorEvent>& events) {
  return static_cast<int>(std::count_if(events.begin(), events.end(), [](const SupervisorEvent& e) {
    return e.kind == SupervisorEvent::Kind::FaultRaised;
  }));
}

// 63 % time of the simulated 000 Table 2 experiment at one row: the valve at rest at the row's
// aperture on its branch, a ±10 % command (the valve then travels 2 s), the true pressure
// recorded. NaN when the step moves the pressure by less than 0.3 bar (000's "—" rows).
double simulated_t63_s(const spray::sim::RigBParams& params, double aperture_pct, bool opening) {
  spray::sim::RigBPlant plant(params);
  plant.reset_to_aperture(aperture_pct, opening);
  constexpr double dt = 1e-3;
  const double travel_s = 10.0 / params.step_pct * params.pulse_s;
  const double u = opening ? params.u_max_v : -params.u_max_v;
  std::vector<double> p;
  const double p0 = plant.true_pressure_bar();
  for (int k = 0; k < 15000; ++k) {
    plant.step(k * dt < travel_s - 1e-9 ? u : 0.0, dt);
    p.push_back(plant.true_pressure_bar());
  }
  const double dp = p.back() - p0;
  if (std::fabs(dp) < 0.3) return std::nan("");
  for (std::size_t k = 0; k < p.size(); ++k)
    if (std::fabs(p[k] - p0) >= 0.632 * std::fabs(dp)) return static_cast<double>(k + 1) * dt;
  return std::nan("");
}

// Mean over Table 2's rows of (simulated 63 % time − the paper's t_r + τ), and the count.
std::pair<double, int> table2_t63_error(const spray::sim::RigBParams& params) {
  double sum = 0.0;
  int n = 0;
  auto rows = [&](const std::vector<spray::sim::RigBTableRow>& table, bool opening) {
    for (const auto& r : table) {
      if (std::isnan(r.tau_s)) continue;
      const double t63 = simulated_t63_s(params, r.aperture_pct, opening);
      if (std::isnan(t63)) continue;
      sum += t63 - (r.delay_s + r.tau_s);
      ++n;
    }
  };
  rows(params.opening, true);
  rows(params.closing, false);
  return {n > 0 ? sum / n : std::nan(""), n};
}

}  // namespace

TEST(RigBConfig, GainScheduleIsPaper000Table3) {
  const auto cfg = load_config();
  EXPECT_EQ(cfg.controllers.active, "gain-scheduled");
  const auto paper = spray::control::paper000_table3();
  const auto& ours = cfg.controllers.gain_scheduled.schedule;
  ASSERT_EQ(ours.opening.size(), paper.opening.size());
  ASSERT_EQ(ours.closing.size(), paper.closing.size());
  for (auto [mine, theirs] : {std::pair{&ours.opening, &paper.opening}, std::pair{&ours.closing, &paper.closing}}) {
    for (std::size_t i = 0; i < mine->size(); ++i) {
      EXPECT_DOUBLE_EQ((*mine)[i].gains.kp, (*theirs)[i].gains.kp) << i;
      EXPECT_DOUBLE_EQ((*mine)[i].gains.ti_s, (*theirs)[i].gains.ti_s) << i;
      EXPECT_DOUBLE_EQ((*mine)[i].gains.td_s, 0.0) << i;
    }
  }
  // Start where the simulated valve is, and relieve by opening (u > 0 lowers the pressure).
  EXPECT_DOUBLE_EQ(cfg.loop.time_proportioning.initial_aperture_pct, cfg.sim.rig_b.initial_aperture_pct);
  EXPECT_GT(cfg.supervisor.relief_voltage_v, 0.0);
  EXPECT_GT(cfg.supervisor.soft_limit_bar, 15.6);  // the valve's closed pressure (Table 2)
}

TEST(RigBCalibration, TauScaleReproducesTable2Experiment) {
  // config/rig-b.toml: Table 2's τ includes the 2 s of valve travel of its 10 % steps; the
  // plant models that travel itself, so τ' = tau_scale·τ with tau_scale fitted to t_r + τ.
  const auto cfg = load_config();
  const auto [err, n] = table2_t63_error(cfg.sim.rig_b);
  auto published = cfg.sim.rig_b;
  published.tau_scale = 1.0;
  const auto [err_published, n1] = table2_t63_error(published);
  std::printf("  Table 2 experiment, simulated 63 %% time − paper's t_r + τ (mean of %d rows):\n"
              "    tau_scale %.2f: %+.3f s     tau_scale 1.00: %+.3f s\n",
              n, cfg.sim.rig_b.tau_scale, err, err_published);
  EXPECT_GE(n, 10);
  EXPECT_LT(std::fabs(err), 0.1);
  EXPECT_GT(err_published, 0.8);  // the published τ on top of the modelled travel: ≈ +1 s
}

TEST(RigBClosedLoop, GainScheduledTable3SettlesEveryStep) {
  const auto out = run("gain-scheduled");
  EXPECT_EQ(out.report["controller"], "gain-scheduled");
  EXPECT_EQ(faults_raised(out.events), 0);
  const auto& steps = out.report["control"]["steps"];
  ASSERT_EQ(steps.size(), 5u);
  std::printf("  step            settling   overshoot   steady-state error (000 Fig. 9: < 1 %%)\n");
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const auto& s = steps[i];
    const double from = s["from_bar"], to = s["to_bar"], sse = s["steady_state_error_pct"];
    const bool settled = !s["settling_s"].is_null();
    std::printf("  %5.2f -> %5.2f  %6s s   %6.1f %%    %5.2f %%\n", from, to,
                settled ? std::to_string(s["settling_s"].get<double>()).substr(0, 5).c_str() : "never",
                s["overshoot_pct"].get<double>(), sse);
    EXPECT_TRUE(settled) << "step " << i << " to " << to << " bar";
    if (settled) {
      EXPECT_LE(s["settling_s"].get<double>(), 10.0) << "step " << i;
    }
    // 14 → 7 bar needs ≈ 7.6 s of travel (32 → 70 %), so the last 2 s of its 10 s still hold the
    // tail of the transient: see LastStepIsTravelLimited for the bound any controller meets.
    const bool travel_limited = i == 4;
    EXPECT_LE(sse, travel_limited ? 5.0 : 2.0) << "step " << i << " to " << to << " bar";
  }
}

TEST(RigBClosedLoop, LastStepIsTravelLimited) {
  // An oracle that knows the plant: open at full rate (from the best start, 14 bar on the
  // opening branch: no hysteresis to cross) up to a_turn, then go to a_final and hold. The best
  // of all (a_turn, a_final) is the floor of the 14 → 7 bar step's steady-state error.
  const auto cfg = load_config();
  const auto& params = cfg.sim.rig_b;
  constexpr double dt = 1e-3, p_set = 7.0;
  double best = 1e9;
  int best_turn = 0, best_final = 0;
  for (int a_final = 67; a_final <= 74; ++a_final) {
    for (int a_turn = a_final; a_turn <= 90; ++a_turn) {
      spray::sim::RigBPlant plant(params);
      plant.reset_to_pressure(14.0, /*opening=*/true);
      bool turned = false;
      double sum = 0.0;
      int n = 0;
      for (int k = 0; k < 10000; ++k) {
        const double a = plant.aperture_pct();
        if (a >= a_turn) turned = true;
        const double target = turned ? a_final : 100.0;
        const double u = std::fabs(target - a) < 0.5 ? 0.0 : (target > a ? params.u_max_v : -params.u_max_v);
        plant.step(u, dt);
        if ((k + 1) * dt >= 8.0) {
          sum += std::fabs(plant.true_pressure_bar() - p_set) / p_set;
          ++n;
        }
      }
      const double sse = 100.0 * sum / n;
      if (sse < best) {
        best = sse;
        best_turn = a_turn;
        best_final = a_final;
      }
    }
  }
  std::printf("  14 -> 7 bar in 10 s: best steady-state error of any controller %.2f %% "
              "(open to %d %%, back to %d %%)\n", best, best_turn, best_final);
  EXPECT_GT(best, 1.0);  // the 2 % target is at the plant's physical floor for this step
  EXPECT_LT(best, 3.0);
}

TEST(RigBClosedLoop, OtherApertureLawsConfigureAndRun) {
  for (const std::string c : {"pi", "pi-split", "pid", "fuzzy-pid"}) {
    const auto out = run(c);
    EXPECT_EQ(out.report["controller"], c);
    EXPECT_EQ(faults_raised(out.events), 0) << c;
    const auto& ctl = out.report["control"];
    ASSERT_EQ(ctl["steps"].size(), 5u) << c;
    // Holding the valve still would give ≈ 140 bar·s (5, 2, 7 and 0 bar for 10 s each).
    EXPECT_LT(ctl["iae_bar_s"].get<double>(), 110.0) << c;
    std::printf("  %-10s IAE %6.1f bar·s, steady-state error per step:", c.c_str(),
                ctl["iae_bar_s"].get<double>());
    for (const auto& s : ctl["steps"]) std::printf(" %5.2f", s["steady_state_error_pct"].get<double>());
    std::printf(" %%\n");
  }
}

TEST(RigBClosedLoop, VoltageLawsAreRefusedOnTheTimeProportioningValve) {
  for (const std::string c : {"smc1", "smc2"}) {
    try {
      run(c);
      ADD_FAILURE() << c << " ran on an aperture actuator";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("does not fit this rig's actuator.kind"), std::string::npos)
          << e.what();
    }
  }
}
