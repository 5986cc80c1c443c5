// spray-tune end to end on the simulated Rig A (config/rig-a.toml --sim): the experiments over
// the daemon's CAN path find the simulated valve's dead zone, delays and gain; E is below
// Theorem 1's bound; the written TOML loads with the daemon's loader. The second case tunes a
// different valve (other c0, c1, delays, K_m through [sim.rig_a]): the figures follow the rig,
// not the shipped config.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "spray/control/stability.hpp"
#include "spray/tune/tune_app.hpp"
#include "tune_test_support.hpp"

namespace {

using namespace spray::tune;

struct Truth {
  double c0, c1, h_up, h_down, k_m;
};

void check_rig(const std::vector<std::string>& sets, const Truth& truth, const std::string& name) {
  const std::string dir = test::scratch_dir(name);
  TuneOptions o;
  o.config = test::source_path("config/rig-a.toml");
  o.sets = sets;
  o.sim = true;
  o.out = dir + "/tuned.toml";
  o.report = dir + "/tune.json";
  const TuneOutcome out = run_tune(o);
  ASSERT_EQ(out.exit_code, 0) << out.message;
  ASSERT_TRUE(out.rig_a);
  std::printf("%s", out.summary.c_str());
  const RigAResults& r = *out.rig_a;

  // Dead zone: every direction's breakaway, and both identified figures, within 0.3 V of c0..c1.
  ASSERT_EQ(r.breakaway.size(), 2u);
  for (const auto& b : r.breakaway) {
    EXPECT_GE(b.u_breakaway_v, truth.c0 - 0.3) << b.direction;
    EXPECT_LE(b.u_breakaway_v, truth.c1 + 0.3) << b.direction;
  }
  for (double v : {r.id.c0_v.value, r.id.c1_v.value}) {
    EXPECT_GE(v, truth.c0 - 0.3);
    EXPECT_LE(v, truth.c1 + 0.3);
  }
  // Delays within 30 ms, per direction.
  EXPECT_NEAR(r.id.h_up_s.value, truth.h_up, 0.030);
  EXPECT_NEAR(r.id.h_down_s.value, truth.h_down, 0.030);
  for (const auto& q : r.delay) EXPECT_NEAR(q.delay_s, q.direction > 0 ? truth.h_up : truth.h_down, 0.030);
  // K_m in the map's angle: the simulated map is the config's, so it is the plant's K_m.
  EXPECT_NEAR(r.id.k_m_deg_per_vs.value, truth.k_m, 0.05 * truth.k_m);
  // E below Theorem 1's bound, for the design's h_max and for the plant's true longest delay.
  EXPECT_LT(r.smc2.e, std::numbers::pi / (2.0 * r.smc2.h_max));
  EXPECT_LT(r.smc2.e, spray::control::max_stable_observer_gain(std::max(truth.h_up, truth.h_down)));
  EXPECT_FALSE(r.smc2.check.theorem1.has_value());
  EXPECT_GT(r.smc2.u_d, r.smc2.k_m * r.smc2.c1);  // 002 §4 with the identified figures
  EXPECT_GT(r.smc2.u_d, truth.k_m * truth.c1);    // ... and with the true ones

  // The written TOML, read by toml++ and applied as overrides, loads with the daemon's loader.
  const auto sets_from_file = test::overrides_from_toml_file(o.out);
  auto all = sets;
  all.insert(all.end(), sets_from_file.begin(), sets_from_file.end());
  const auto cfg = test::load_with(o.config, all);
  EXPECT_DOUBLE_EQ(cfg.controllers.smc2.observer.e_per_s, r.smc2.e);
  EXPECT_DOUBLE_EQ(cfg.controllers.smc2.u_d_v, r.smc2.u_d);
  EXPECT_DOUBLE_EQ(cfg.controllers.smc2.observer.h_hat_close_s, r.smc2.h_down);
  EXPECT_TRUE(std::filesystem::exists(o.report));
  EXPECT_EQ(out.report.at("check_config"), "OK");
  std::filesystem::remove_all(dir);
}

TEST(SprayTuneRigA, IdentifiesTheShippedSimulatedValve) {
  // rigs.md / [sim.rig_a] defaults: c0 2.72 V, c1 3.0 V, h 0.1 s opening / 0.2 s closing, K_m 1.71.
  check_rig({}, {2.72, 3.0, 0.1, 0.2, 1.71}, "rig_a_default");
}

TEST(SprayTuneRigA, IdentifiesADifferentValve) {
  check_rig({"sim.rig_a.c0_v=2.2", "sim.rig_a.c1_v=2.6", "sim.rig_a.delay_up_s=0.15", "sim.rig_a.delay_down_s=0.25",
             "sim.rig_a.k_m_deg_per_vs=2.2", "sim.seed=5"},
            {2.2, 2.6, 0.15, 0.25, 2.2}, "rig_a_other");
}

}  // namespace
