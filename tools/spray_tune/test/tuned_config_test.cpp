// The output: the TOML fragment parses, says the same as the overrides, and the config with it
// loads through the daemon's own loader (what spray-rigd --check-config runs); a fragment that
// breaks a rule of the loader is refused.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>

#include "spray/tune/tuned_config.hpp"
#include "tune_test_support.hpp"

namespace {

using namespace spray::tune;

RigAResults rig_a_results() {
  RigAResults r;
  r.operating_bar = 3.5;
  r.id.k_m_deg_per_vs = {1.7234, "test"};
  r.id.c0_v = {2.6812, "test"};
  r.id.c1_v = {2.9533, "test"};
  r.id.h_up_s = {0.1071, "test"};
  r.id.h_down_s = {0.2142, "test"};
  IntegratingReactionCurve q;
  q.direction = -1;
  q.u_v = 4.0;
  q.r_bar_per_vs = 1.1;
  q.apparent_delay_s = 0.2;
  q.pi = {4.09, 0.666, 0.0};
  q.pid = {5.45, 0.4, 0.1};
  r.pi_source = q;
  return r;
}

TEST(TuneTomlFloat, AlwaysAFloatLiteral) {
  EXPECT_EQ(toml_float(6.0, 0), "6.0");
  EXPECT_EQ(toml_float(3.14159, 2), "3.14");
  EXPECT_EQ(toml_float(-0.0001, 2), "0.00");
  EXPECT_EQ(toml_float(-3.5, 3), "-3.500");
}

TEST(TuneRigAFragment, FileAndOverridesAgreeAndLoad) {
  const std::string config = test::source_path("config/rig-a.toml");
  const auto cfg = test::load_with(config, {});
  RigAResults r = rig_a_results();
  const Smc2DesignParams dp;
  r.smc2 = design_smc2(r.id, dp, cfg.controllers.smc2);
  const Fragment f = rig_a_fragment(r, cfg, dp);
  const std::string dir = test::scratch_dir("fragment_a");
  const std::string file = dir + "/tuned.toml";
  std::ofstream(file) << to_toml(f);

  const auto mine = to_overrides(f);
  const auto theirs = test::overrides_from_toml_file(file);  // toml++'s reading of the file
  ASSERT_EQ(mine.size(), theirs.size());
  const auto a = test::load_with(config, mine);
  const auto b = test::load_with(config, theirs);
  for (const auto* c : {&a, &b}) {
    const auto& o = c->controllers.smc2.observer;
    EXPECT_DOUBLE_EQ(o.k_m_deg_per_vs, r.smc2.k_m);
    EXPECT_DOUBLE_EQ(o.c0_v, r.smc2.c0);
    EXPECT_DOUBLE_EQ(o.c1_v, r.smc2.c1);
    EXPECT_DOUBLE_EQ(o.e_per_s, r.smc2.e);
    EXPECT_DOUBLE_EQ(o.h_hat_open_s, 0.107);
    EXPECT_DOUBLE_EQ(o.h_hat_close_s, 0.214);
    EXPECT_DOUBLE_EQ(o.h_max_s, r.smc2.h_max);
    EXPECT_TRUE(o.follow_direction);
    EXPECT_DOUBLE_EQ(c->controllers.smc2.u_d_v, r.smc2.u_d);
    EXPECT_DOUBLE_EQ(c->controllers.pid.kp, 5.45);
    EXPECT_DOUBLE_EQ(c->controllers.pi.ti_s, 0.666);
    // Untouched keys keep the config's values.
    EXPECT_DOUBLE_EQ(c->controllers.smc2.a_per_s, cfg.controllers.smc2.a_per_s);
  }
  EXPECT_NE(to_toml(f).find("# K_m: test"), std::string::npos);  // a comment per value
  std::filesystem::remove_all(dir);
}

TEST(TuneRigAFragment, TheLoaderRefusesWhatBreaksItsRules) {
  const std::string config = test::source_path("config/rig-a.toml");
  const auto cfg = test::load_with(config, {});
  RigAResults r = rig_a_results();
  r.smc2 = design_smc2(r.id, Smc2DesignParams{}, cfg.controllers.smc2);
  Fragment f = rig_a_fragment(r, cfg, Smc2DesignParams{});
  for (auto& e : f.blocks.front().rows.front())
    if (e.key == "h_max_s") e.value = "0.15";  // below h_hat_down: the loader must say no
  EXPECT_THROW(test::load_with(config, to_overrides(f)), spray::daemon::ConfigError);
}

TEST(TuneRigBFragment, GainScheduleLoads) {
  const std::string config = test::source_path("config/rig-b.toml");
  const auto cfg = test::load_with(config, {});
  RigBResults r;
  auto band = [](int dir, double from, double to, double kp, double ti) {
    BandTuning b;
    b.direction = dir;
    b.p_from_bar = from;
    b.p_to_bar = to;
    b.pi = {kp, ti, 0.0};
    b.model = {-0.2, 1.5, 1.2};
    return b;
  };
  r.opening = {band(1, 14, 7, -5.6, 4.1), band(1, 7, 6, -18.1, 4.6)};
  r.closing = {band(-1, 14, 7, -5.2, 4.6), band(-1, 7, 6, -13.1, 5.3), band(-1, 6, 5, -9.0, 5.0)};
  r.mean_all = r.mean_opening = r.mean_closing = {-0.17, 1.45, 1.35};
  r.pi_all = {-6.0, 4.5, 0};
  r.pi_opening = {-6.3, 4.2, 0};
  r.pi_closing = {-5.8, 4.8, 0};
  const Fragment f = rig_b_fragment(r, cfg);
  const std::string dir = test::scratch_dir("fragment_b");
  const std::string file = dir + "/tuned.toml";
  std::ofstream(file) << to_toml(f);
  for (const auto& sets : {to_overrides(f), test::overrides_from_toml_file(file)}) {
    const auto c = test::load_with(config, sets);
    const auto& s = c.controllers.gain_scheduled.schedule;
    ASSERT_EQ(s.opening.size(), 2u);
    ASSERT_EQ(s.closing.size(), 3u);  // the array replaces the config's, whatever its length
    EXPECT_DOUBLE_EQ(s.opening[1].gains.kp, -18.1);
    EXPECT_DOUBLE_EQ(s.closing[2].gains.ti_s, 5.0);
    EXPECT_DOUBLE_EQ(s.closing[0].model.delay_s, 1.2);
    EXPECT_DOUBLE_EQ(c.controllers.pi_split.split.closing.kp, -5.8);
    EXPECT_DOUBLE_EQ(c.controllers.pi.kp, -6.0);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace

// Each valve's own dead time per direction; where a valve showed no onset, the one figure; with
// no one figure either, no arrays (the daemon then takes the dead time within its window).
TEST(TuneRigAFragment, SectionDeadTimesFallBackToTheOneFigure) {
  const std::string config = test::source_path("config/rig-a.toml");
  const auto cfg = test::load_with(config, {});
  RigAResults r = rig_a_results();
  const Smc2DesignParams dp;
  r.smc2 = design_smc2(r.id, dp, cfg.controllers.smc2);
  SectionTimingResults st;
  st.operating_bar = 2.0;
  st.feedback_period_s = 0.02;
  for (int i = 0; i < 4; ++i) {
    SectionValveMeasurement v;
    v.section = i;
    v.close_s = 0.3;
    v.open_s = 0.4;
    v.close_dead_s = 0.04 + 0.01 * i;
    v.open_dead_s = 0.03;
    st.valves.push_back(v);
  }
  st.valves[1].close_dead_s = std::numeric_limits<double>::quiet_NaN();
  st.dead_time_s = 0.045;
  r.sections = st;
  const auto a = test::load_with(config, to_overrides(rig_a_fragment(r, cfg, dp))).loop.section_timing;
  EXPECT_DOUBLE_EQ(a.told_close_dead_s[0], 0.04);
  EXPECT_DOUBLE_EQ(a.told_close_dead_s[1], 0.045);  // no onset: the one figure
  EXPECT_DOUBLE_EQ(a.told_close_dead_s[3], 0.07);
  EXPECT_DOUBLE_EQ(a.told_open_dead_s[2], 0.03);
  EXPECT_DOUBLE_EQ(a.told_dead_s, 0.045);
  r.sections->dead_time_s = std::numeric_limits<double>::quiet_NaN();
  const auto b = test::load_with(config, to_overrides(rig_a_fragment(r, cfg, dp))).loop.section_timing;
  EXPECT_LT(b.told_close_dead_s[0], 0.0);        // a gap and no one figure: not written
  EXPECT_DOUBLE_EQ(b.told_open_dead_s[0], 0.03);  // every valve showed one
}
