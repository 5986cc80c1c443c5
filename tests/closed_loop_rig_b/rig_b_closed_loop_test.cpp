// Rig B (paper 000) closed loop: config/rig-b.toml on the simulated rig, in simulated time.
//  - the gain-scheduled PI with 000 Table 3's gains settles every step of step-rig-b;
//  - the [sim.rig_b] tau_scale reproduces 000 Table 2's open-loop experiment (the calibration
//    argued in config/rig-b.toml);
//  - the last step (14 → 7 bar) is travel-limited: the fastest fall the valve allows leaves more
//    than 2 % over the last 2 s, and Table 3's PI lands near that floor;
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
    EXPECT_LE(sse, travel_limited ? 4.0 : 2.0) << "step " << i << " to " << to << " bar";
  }
}

// Steady-state error of the 14 -> 7 bar step (benchmarks.md: mean |p - p_set| / p_set over the
// last 2 s of its 10 s) for a valve that starts at rest at 14 bar on one hysteresis branch and is
// driven by `policy(aperture)` (volts). The true pressure, noise-free.
template <typename Policy>
double last_step_sse_pct(const spray::sim::RigBParams& params, bool start_on_opening_branch, Policy policy,
                         double* crosses_7_bar_s = nullptr) {
  spray::sim::RigBPlant plant(params);
  plant.reset_to_pressure(14.0, start_on_opening_branch);
  constexpr double dt = 1e-3, p_set = 7.0;
  double sum = 0.0;
  int n = 0;
  if (crosses_7_bar_s != nullptr) *crosses_7_bar_s = std::nan("");
  for (int k = 0; k < 10000; ++k) {
    plant.step(policy(plant.aperture_pct()), dt);
    const double t = (k + 1) * dt, p = plant.true_pressure_bar();
    if (crosses_7_bar_s != nullptr && std::isnan(*crosses_7_bar_s) && p <= p_set) *crosses_7_bar_s = t;
    if (t >= 8.0) {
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
double strict_bound_pct(const spray::sim::RigBParams& params, bool start_on_opening_branch) {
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
  constexpr int kSteps = 10000;
  std::vector<double> target(kSteps + 1);
  target[0] = plant.static_pressure_bar();
  for (int k = 0; k < kSteps; ++k) {
    plant.step(params.u_max_v, dt);
    target[k + 1] = plant.static_pressure_bar();
  }
  const int delay = static_cast<int>(std::lround(t_r / dt));
  double q = target[0], shortfall = 0.0;
  int n = 0;
  for (int k = 0; k < kSteps; ++k) {
    q += (1.0 - std::exp(-dt / tau)) * (target[std::max(0, k + 1 - delay)] - q);
    if ((k + 1) * dt >= 8.0) {
      shortfall += std::max(q - 7.0, 0.0) / 7.0;
      ++n;
    }
  }
  return 100.0 * shortfall / n;
}

TEST(RigBClosedLoop, LastStepIsTravelLimited) {
  // 14 -> 7 bar needs 32 -> 70 % of aperture: 7.5 s of the step's 10 s at 5 %/s, and then the
  // plant's 0.5 s dead time and ~0.9 s lag. The step before (9 -> 14 bar) closes the valve, so a
  // controller that does not overshoot it leaves the valve on the CLOSING branch at 14 bar, and
  // reopening first crosses the hysteresis band (1.6 % of travel, 0.3 s) before the pressure moves.
  // The fastest the pressure can fall is the valve held open from t = 0 (aperture is the most
  // open reachable at every instant, and along the opening branch the static pressure only falls
  // with it); its shortfall over the last 2 s bounds the steady-state error. 000 Table 3's PI
  // must land near that floor, and the floor is above the 2 % target.
  const auto cfg = load_config();
  const auto& params = cfg.sim.rig_b;
  const auto full_open = [&](double) { return params.u_max_v; };
  struct Start {
    const char* name;
    bool opening_branch;
  };
  double floor_closing = 0.0;
  std::printf("  14 -> 7 bar in 10 s, from the valve at rest at 14 bar:\n");
  for (const Start st : {Start{"closing branch (the scenario)", false}, Start{"opening branch", true}}) {
    double crosses = 0.0;
    // Lower bound: only the shortfall above 7 bar counts while the fastest fall is still above it.
    spray::sim::RigBPlant plant(params);
    plant.reset_to_pressure(14.0, st.opening_branch);
    double shortfall = 0.0;
    int n = 0;
    for (int k = 0; k < 10000; ++k) {
      plant.step(params.u_max_v, 1e-3);
      if ((k + 1) * 1e-3 >= 8.0) {
        shortfall += std::max(plant.true_pressure_bar() - 7.0, 0.0) / 7.0;
        ++n;
      }
    }
    const double bound = 100.0 * shortfall / n;
    const double strict = strict_bound_pct(params, st.opening_branch);
    (void)last_step_sse_pct(params, st.opening_branch, full_open, &crosses);
    int turn = 0, fin = 0;
    const double bang = best_bang_bang_sse_pct(params, st.opening_branch, &turn, &fin);
    std::printf("    %-30s fastest fall reaches 7 bar at %.2f s: SSE >= %.2f %%; best bang-bang "
                "(open to %d %%, back to %d %%) %.2f %%;\n"
                "    %-30s strict bound with Table 2's most favourable t_r and tau anywhere: %.2f %%\n",
                st.name, crosses, bound, turn, fin, bang, "", strict);
    EXPECT_LE(bound, bang + 1e-9);
    EXPECT_LE(strict, bound + 1e-9);
    if (!st.opening_branch) {
      floor_closing = bound;
      EXPECT_GT(bound, 2.0) << "the 2 % target would be within the plant's reach";
      EXPECT_GT(crosses, 9.0);
    }
  }
  // Table 3's gain-scheduled PI on the scenario: within 0.6 % of the floor of its entry state.
  const auto out = run("gain-scheduled");
  const double sse = out.report["control"]["steps"][4]["steady_state_error_pct"];
  std::printf("  gain-scheduled PI (000 Table 3) on step-rig-b: %.2f %%\n", sse);
  EXPECT_GE(sse, floor_closing);
  EXPECT_LE(sse, floor_closing + 0.6);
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
