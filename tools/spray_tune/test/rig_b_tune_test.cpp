// spray-tune end to end on the simulated Rig B (config/rig-b.toml --sim): 000's reaction-curve
// experiment through the daemon's CAN path and time-proportioning shaper, compared with what
// the simulated plant implies at the same points:
//  - tightly, with the noise-free plant (the Table 2 rows with tau_scale, as RigBPlant models
//    them) put through the same experiment and identify_fopdt: only the CAN path, the pump noise
//    and the filter differ;
//  - loosely, with the rows themselves: k is the static map's slope between the rows (the plant's
//    local gain; Table 2's k column is kept only for the record), and the 63 % time is about the
//    mid-time of the valve's 2 s travel (1.1 s: ten 1 % pulses completing at 0.2 ... 2.0 s) +
//    t_r + tau_scale·τ of the row the step ends on (the plant uses the present aperture's). The tangent's split between t_r and τ is not
//    compared with the row's: a 10 % step is a 2 s ramp, not a step, and its steepest tangent
//    leaves the initial value well after the first movement.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "spray/sim/rig_b_plant.hpp"
#include "spray/sim/rig_b_valve_map.hpp"
#include "spray/tune/signal_analysis.hpp"
#include "spray/tune/tune_app.hpp"
#include "tune_test_support.hpp"

namespace {

using namespace spray::tune;

// The same experiment on the noise-free plant: at rest at `from` on the step's branch, ten
// 0.2 s pulses (what the shaper sends for 10 %), the true pressure through identify_fopdt.
spray::control::FopdtIdentification plant_implied(spray::sim::RigBParams params, const ReactionStep& q, double pre_s,
                                                  double post_s) {
  params.noise.harmonics.clear();
  params.noise.sensor_sigma_bar = 0.0;
  spray::sim::RigBPlant plant(params);
  plant.reset_to_aperture(q.aperture_from_pct, q.direction < 0 ? false : true);
  const double dt = 1e-3;
  const double travel = std::fabs(q.aperture_to_pct - q.aperture_from_pct) / params.step_pct * params.pulse_s;
  std::vector<double> t, u, y;
  for (int k = 0; k < static_cast<int>((pre_s + post_s) / dt); ++k) {
    const double tk = k * dt;
    const bool moving = tk >= pre_s && tk < pre_s + travel - 1e-9;
    plant.step(moving ? q.direction * params.u_max_v : 0.0, dt);
    t.push_back(tk);
    u.push_back(tk < pre_s ? q.aperture_from_pct : q.aperture_to_pct);
    y.push_back(plant.true_pressure_bar());
  }
  return spray::control::identify_fopdt(t, u, y, RigBAnalysisParams{}.fopdt);
}

TEST(SprayTuneRigB, ReactionCurveMatchesThePlant) {
  const std::string dir = test::scratch_dir("rig_b");
  TuneOptions o;
  o.config = test::source_path("config/rig-b.toml");
  o.sim = true;
  o.out = dir + "/tuned.toml";
  const TuneOutcome out = run_tune(o);
  ASSERT_EQ(out.exit_code, 0) << out.message;
  ASSERT_TRUE(out.rig_b);
  std::printf("%s", out.summary.c_str());
  const RigBResults& r = *out.rig_b;
  const auto cfg = test::load_with(o.config, {});
  const spray::sim::RigBValveMap map(cfg.sim.rig_b);
  ASSERT_EQ(r.reaction.size(), 10u);
  std::printf("  %-16s %22s %22s %22s   t63-t_step: tool / rows / paper\n", "step", "k tool / plant",
              "t_r tool / plant", "tau tool / plant");
  double paper_sum = 0.0;
  int paper_n = 0;
  for (const auto& q : r.reaction) {
    const auto p = plant_implied(cfg.sim.rig_b, q, o.rig_b.pre_s, o.rig_b.post_s);
    const bool opening = q.direction > 0;
    const double k_rows = ((opening ? map.opening_bar(q.aperture_to_pct) : map.closing_bar(q.aperture_to_pct)) -
                           (opening ? map.opening_bar(q.aperture_from_pct) : map.closing_bar(q.aperture_from_pct))) /
                          (q.aperture_to_pct - q.aperture_from_pct);
    // The plant applies the t_r and τ of the aperture the valve is at: the end row's, once the
    // 2 s of travel are over.
    const double t63_rows = 1.1 + map.delay_s(q.aperture_to_pct, opening) +
                            cfg.sim.rig_b.tau_scale * map.tau_s(q.aperture_to_pct, opening);
    const double t63_tool = q.fit.t63_s - q.fit.t_step_s;
    // 000 Table 2 as published, the row the step starts from (its t_r + τ: what tau_scale was
    // calibrated on, tests/closed_loop_rig_b); "—" rows have none.
    double paper = std::nan("");
    for (const auto& row : opening ? cfg.sim.rig_b.opening : cfg.sim.rig_b.closing)
      if (row.aperture_pct == q.aperture_from_pct && std::isfinite(row.tau_s)) paper = row.delay_s + row.tau_s;
    if (std::isfinite(paper)) {
      paper_sum += t63_tool - paper;
      ++paper_n;
    }
    std::printf("  %-7s %3.0f->%3.0f %10.4f / %8.4f %10.3f / %8.3f %10.3f / %8.3f   %5.2f / %5.2f / %5.2f\n",
                opening ? "opening" : "closing", q.aperture_from_pct, q.aperture_to_pct, q.fit.model.k, p.model.k,
                q.fit.model.delay_s, p.model.delay_s, q.fit.model.tau_s, p.model.tau_s, t63_tool, t63_rows, paper);
    EXPECT_NEAR(q.fit.model.k, p.model.k, 0.05 * std::fabs(p.model.k) + 0.002) << q.aperture_from_pct;
    EXPECT_NEAR(q.fit.model.delay_s, p.model.delay_s, 0.1) << q.aperture_from_pct;
    EXPECT_NEAR(q.fit.model.tau_s, p.model.tau_s, 0.1) << q.aperture_from_pct;
    EXPECT_NEAR(t63_tool, p.t63_s - p.t_step_s, 0.05) << q.aperture_from_pct;
    EXPECT_NEAR(q.fit.model.k, k_rows, 0.1 * std::fabs(k_rows) + 0.005) << q.aperture_from_pct;
    EXPECT_NEAR(t63_tool, t63_rows, 0.4) << q.aperture_from_pct;
  }
  ASSERT_GE(paper_n, 8);
  std::printf("  mean (t63 - t_step) - paper's t_r + tau over %d rows: %+.3f s\n", paper_n, paper_sum / paper_n);
  EXPECT_LT(std::fabs(paper_sum / paper_n), 0.2);
  // The gain schedule: the config's bands, a PI each, all reverse acting (k < 0 → Kp < 0).
  ASSERT_EQ(r.opening.size(), cfg.controllers.gain_scheduled.schedule.opening.size());
  ASSERT_EQ(r.closing.size(), cfg.controllers.gain_scheduled.schedule.closing.size());
  for (const auto* v : {&r.opening, &r.closing})
    for (const auto& b : *v) {
      EXPECT_LT(b.pi.kp, 0.0);
      EXPECT_FALSE(b.borrowed);
    }
  const auto tuned = test::load_with(o.config, test::overrides_from_toml_file(o.out));
  EXPECT_NEAR(tuned.controllers.gain_scheduled.schedule.opening[0].gains.kp, r.opening[0].pi.kp, 5e-4);  // 3 decimals
  EXPECT_NEAR(tuned.controllers.gain_scheduled.schedule.closing[1].gains.ti_s, r.closing[1].pi.ti_s, 5e-4);
  std::filesystem::remove_all(dir);
}

}  // namespace
