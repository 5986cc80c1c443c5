// Rig B (paper 000) closed loop: config/rig-b.toml on the simulated rig, in simulated time.
//  - the gain-scheduled PI with 000 Table 3's gains settles every 20-s step of step-rig-b with a
//    steady-state error ≤ 1 % (000 Fig. 9: < 1 %);
//  - the [sim.rig_b] tau_scale reproduces 000 Table 2's open-loop experiment (the calibration
//    argued in config/rig-b.toml);
//  - why benchmarks.md went from 10-s to 20-s steps: 14 → 7 bar is travel-limited in 10 s (the
//    fastest fall the valve allows leaves more than 2 % over the last 2 s), not in 20 s;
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
    // 20-s steps (benchmarks.md): even 14 → 7 bar, ≈ 7.6 s of travel, is at rest in its last 2 s
    // (see LastStepWasTravelLimitedInTenSeconds). Issue 8 / 000 Fig. 9: SSE ≤ 1 %.
    EXPECT_LE(sse, 1.0) << "step " << i << " to " << to << " bar";
  }
}

// Steady-state error of the 14 -> 7 bar step (benchmarks.md: mean |p - p_set| / p_set over the
// last 2 s of the step) for a valve that starts at rest at 14 bar on one hysteresis branch and is
// driven by `policy(aperture)` (volts). The true pressure, noise-free. Steps of 10 s (the old
// scenario) unless told.
template <typename Policy>
double last_step_sse_pct(const spray::sim::RigBParams& params, bool start_on_opening_branch, Policy policy,
                         double* crosses_7_bar_s = nullptr, double step_s = 10.0) {
  spray::sim::RigBPlant plant(params);
  plant.reset_to_pressure(14.0, start_on_opening_branch);
  constexpr double dt = 1e-3, p_set = 7.0;
  double sum = 0.0;
  int n = 0;
  if (crosses_7_bar_s != nullptr) *crosses_7_bar_s = std::nan("");
  const int steps = static_cast<int>(std::lround(step_s / dt));
  for (int k = 0; k < steps; ++k) {
    plant.step(policy(plant.aperture_pct()), dt);
    const double t = (k + 1) * dt, p = plant.true_pressure_bar();
    if (crosses_7_bar_s != nullptr && std::isnan(*crosses_7_bar_s) && p <= p_set) *crosses_7_bar_s = t;
    if (t >= step_s - 2.0) {
      sum += std::fabs(p - p_set) / p_set;
      ++n;
    }
  }
  return 100.0 * sum / n;
}

// The best of a family of time-optimal (bang-bang) policies: open at full rate up to a_turn,
// then go to a_final and hold.
double best_bang_bang_sse_pct(const spray::sim::RigBParams& params, bool start_on_opening_branch, int* turn,
                              int* final_pct) {
  double best = 1e9;
  for (int a_final = 66; a_final <= 76; ++a_final) {
    for (int a_turn = a_final; a_turn <= 90; ++a_turn) {
      bool turned = false;
      const double sse = last_step_sse_pct(params, start_on_opening_branch, [&](double a) {
        if (a >= a_turn) turned = true;
        const double target = turned ? a_final : 100.0;
        return std::fabs(target - a) < 0.5 ? 0.0 : (target > a ? params.u_max_v : -params.u_max_v);
      });
      if (sse < best) {
        best = sse;
        *turn = a_turn;
        *final_pct = a_final;
      }
    }
  }
  return best;
}

// A bound that does not rely on where the valve's dynamics change: whatever the valve does, its
// static pressure never falls below that of the valve held open from t = 0 (the play operator
// only lowers it while opening, along the opening branch, which falls with the aperture); and
// the true pressure never falls faster than that target seen through the shortest dead time
// and the shortest lag anywhere in Table 2 (a first-order lag is monotone in its input and its
// time constant while the target is below it).
double strict_bound_pct(const spray::sim::RigBParams& params, bool start_on_opening_branch,
                        double step_s = 10.0) {
  spray::sim::RigBPlant plant(params);
  plant.reset_to_pressure(14.0, start_on_opening_branch);
  double t_r = 1e9, tau = 1e9;
  for (const auto* rows : {&plant.valve_map().opening_rows(), &plant.valve_map().closing_rows()}) {
    for (const auto& r : *rows) {
      t_r = std::min(t_r, r.delay_s);
      tau = std::min(tau, r.tau_s);
    }
  }
  tau *= params.tau_scale;
  constexpr double dt = 1e-3;
  const int kSteps = static_cast<int>(std::lround(step_s / dt));
  std::vector<double> target(static_cast<std::size_t>(kSteps) + 1);
  target[0] = plant.static_pressure_bar();
  for (int k = 0; k < kSteps; ++k) {
    plant.step(params.u_max_v, dt);
    target[static_cast<std::size_t>(k) + 1] = plant.static_pressure_bar();
  }
  const int delay = static_cast<int>(std::lround(t_r / dt));
  double q = target[0], shortfall = 0.0;
  int n = 0;
  for (int k = 0; k < kSteps; ++k) {
    q += (1.0 - std::exp(-dt / tau)) * (target[static_cast<std::size_t>(std::max(0, k + 1 - delay))] - q);
    if ((k + 1) * dt >= step_s - 2.0) {
      shortfall += std::max(q - 7.0, 0.0) / 7.0;
      ++n;
    }
  }
  return 100.0 * shortfall / n;
}

// Lower bound on the 14 -> 7 bar step's SSE: only the shortfall above 7 bar counts while the
// valve held open from t = 0 (the fastest fall) is still above it.
double fastest_fall_bound_pct(const spray::sim::RigBParams& params, bool opening_branch, double step_s) {
  spray::sim::RigBPlant plant(params);
  plant.reset_to_pressure(14.0, opening_branch);
  double shortfall = 0.0;
  int n = 0;
  const int steps = static_cast<int>(std::lround(step_s / 1e-3));
  for (int k = 0; k < steps; ++k) {
    plant.step(params.u_max_v, 1e-3);
    if ((k + 1) * 1e-3 >= step_s - 2.0) {
      shortfall += std::max(plant.true_pressure_bar() - 7.0, 0.0) / 7.0;
      ++n;
    }
  }
  return 100.0 * shortfall / n;
}

TEST(RigBClosedLoop, LastStepWasTravelLimitedInTenSeconds) {
  // Why benchmarks.md gives Rig B 20-s steps. 14 -> 7 bar needs 32 -> 70 % of aperture: 7.5 s at
  // 5 %/s, and then the plant's 0.5 s dead time and ~0.9 s lag. The step before (9 -> 14 bar)
  // closes the valve, so a controller that does not overshoot it leaves the valve on the CLOSING
  // branch at 14 bar, and reopening first crosses the hysteresis band (1.6 % of travel, 0.3 s)
  // before the pressure moves. The fastest the pressure can fall is the valve held open from
  // t = 0 (aperture is the most open reachable at every instant, and along the opening branch the
  // static pressure only falls with it); its shortfall over the last 2 s bounds the steady-state
  // error. In a 10-s step that floor is above the 2 % of issue 2; in a 20-s step it is 0, and
  // 000 Table 3's PI must then meet the paper's < 1 %.
  const auto cfg = load_config();
  const auto& params = cfg.sim.rig_b;
  const auto full_open = [&](double) { return params.u_max_v; };
  struct Start {
    const char* name;
    bool opening_branch;
  };
  std::printf("  14 -> 7 bar, from the valve at rest at 14 bar:\n");
  for (const Start st : {Start{"closing branch (the scenario)", false}, Start{"opening branch", true}}) {
    double crosses = 0.0;
    const double bound10 = fastest_fall_bound_pct(params, st.opening_branch, 10.0);
    const double bound20 = fastest_fall_bound_pct(params, st.opening_branch, 20.0);
    const double strict10 = strict_bound_pct(params, st.opening_branch, 10.0);
    const double strict20 = strict_bound_pct(params, st.opening_branch, 20.0);
    (void)last_step_sse_pct(params, st.opening_branch, full_open, &crosses);
    int turn = 0, fin = 0;
    const double bang = best_bang_bang_sse_pct(params, st.opening_branch, &turn, &fin);
    std::printf("    %-30s fastest fall reaches 7 bar at %.2f s.\n"
                "    %-30s 10-s step: SSE >= %.2f %%; best bang-bang (open to %d %%, back to %d %%) "
                "%.2f %%; strict bound (Table 2's most favourable t_r and tau anywhere) %.2f %%\n"
                "    %-30s 20-s step: SSE >= %.2f %%, strict bound %.2f %%\n",
                st.name, crosses, "", bound10, turn, fin, bang, strict10, "", bound20, strict20);
    EXPECT_LE(bound10, bang + 1e-9);
    EXPECT_LE(strict10, bound10 + 1e-9);
    EXPECT_LE(strict20, bound20 + 1e-9);
    EXPECT_LT(bound20, 1e-9) << "a 20-s step leaves the valve time to reach 7 bar";
    if (!st.opening_branch) {
      EXPECT_GT(bound10, 2.0) << "in 10 s the 2 % target was beyond the plant's reach";
      EXPECT_GT(crosses, 9.0);
      EXPECT_LT(crosses, 18.0);  // before the 20-s step's steady window
    }
  }
  // Table 3's gain-scheduled PI on the 20-s scenario's last step: within the paper's < 1 %.
  const auto out = run("gain-scheduled");
  const double sse = out.report["control"]["steps"][4]["steady_state_error_pct"];
  std::printf("  gain-scheduled PI (000 Table 3) on step-rig-b (20-s steps), 14 -> 7 bar: SSE %.2f %%\n", sse);
  EXPECT_LE(sse, 1.0);
}

TEST(RigBClosedLoop, OtherApertureLawsConfigureAndRun) {
  for (const std::string c : {"pi", "pi-split", "pid", "fuzzy-pid"}) {
    const auto out = run(c);
    EXPECT_EQ(out.report["controller"], c);
    EXPECT_EQ(faults_raised(out.events), 0) << c;
    const auto& ctl = out.report["control"];
    ASSERT_EQ(ctl["steps"].size(), 5u) << c;
    // Holding the valve still would give ≈ 280 bar·s (5, 2, 7 and 0 bar for 20 s each).
    EXPECT_LT(ctl["iae_bar_s"].get<double>(), 140.0) << c;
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
