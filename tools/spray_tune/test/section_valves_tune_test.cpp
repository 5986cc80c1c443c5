// spray-tune's section-valve experiment on the simulated Rig A: valves of known, different times
// per section and direction, with a dead time ([sim.section_valves]). The measured times, the
// TOML written from them (read back by toml++) and the daemon's estimator started from that
// config must hold them within 10 % or 20 ms; the dead time within 20 ms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "spray/control/section_timing_estimator.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/tune/tune_app.hpp"
#include "tune_test_support.hpp"

namespace {

using namespace spray::tune;

constexpr double kDead = 0.05;
constexpr double kClose[] = {0.15, 0.35, 0.60, 0.90};  // ramps, after the dead time
constexpr double kOpen[] = {0.25, 0.50, 0.80, 1.20};

double tol(double truth) { return std::max(0.1 * truth, 0.020); }
// One valve's onsets, one direction: the line fit's bias (late on a closing ramp's convex start,
// early on an opening's concave one) is not averaged out as in the one figure.
constexpr double kDeadTol = 0.030;

TEST(SprayTuneSectionValves, MeasuresEachValveAndWritesItToTheConfig) {
  const std::string dir = test::scratch_dir("section_valves");
  TuneOptions o;
  o.config = test::source_path("config/rig-a.toml");
  o.sets = {"sim.section_valves.close_s=[0.15, 0.35, 0.60, 0.90]", "sim.section_valves.open_s=[0.25, 0.50, 0.80, 1.20]",
            "sim.section_valves.dead_time_s=0.05"};
  o.experiments = {"sections"};
  o.sim = true;
  o.out = dir + "/tuned.toml";
  o.report = dir + "/tune.json";
  const TuneOutcome out = run_tune(o);
  ASSERT_EQ(out.exit_code, 0) << out.message;
  ASSERT_TRUE(out.rig_a && out.rig_a->sections);
  std::printf("%s", out.summary.c_str());
  const SectionTimingResults& st = *out.rig_a->sections;
  ASSERT_EQ(st.valves.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(st.valves[i].close_samples_s.size(), 5u);
    EXPECT_NEAR(st.valves[i].close_s, kDead + kClose[i], tol(kDead + kClose[i])) << "section " << i + 1;
    EXPECT_NEAR(st.valves[i].open_s, kDead + kOpen[i], tol(kDead + kOpen[i])) << "section " << i + 1;
  }
  EXPECT_NEAR(st.dead_time_s, kDead, 0.020);

  // The written TOML, read by toml++ (not the tool's writer), applied over the config.
  const auto sets = test::overrides_from_toml_file(o.out);
  auto all = o.sets;
  all.insert(all.end(), sets.begin(), sets.end());
  const auto cfg = test::load_with(o.config, all);
  const auto& p = cfg.loop.section_timing;
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(p.told_close_s[i], kDead + kClose[i], tol(kDead + kClose[i])) << "section " << i + 1;
    EXPECT_NEAR(p.told_open_s[i], kDead + kOpen[i], tol(kDead + kOpen[i])) << "section " << i + 1;
  }
  EXPECT_NEAR(p.told_dead_s, kDead, 0.020);
  // Each valve's own dead time, per direction (every valve here shows its onsets).
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(p.told_close_dead_s[i], std::round(st.valves[i].close_dead_s * 1e3) / 1e3) << "section " << i + 1;
    EXPECT_DOUBLE_EQ(p.told_open_dead_s[i], std::round(st.valves[i].open_dead_s * 1e3) / 1e3) << "section " << i + 1;
    EXPECT_NEAR(p.told_close_dead_s[i], kDead, kDeadTol) << "section " << i + 1;
    EXPECT_NEAR(p.told_open_dead_s[i], kDead, kDeadTol) << "section " << i + 1;
  }
  EXPECT_NEAR(cfg.loop.compensation.section_switch_s, kOpen[3], tol(kOpen[3]));  // the slowest ramp

  // The daemon's estimator starts from them, trusted as told.
  spray::control::SectionTimingEstimator est(p, 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(est.timing(i, false).total_s, kDead + kClose[i], tol(kDead + kClose[i]));
    EXPECT_NEAR(est.timing(i, true).hi(), kDead + kOpen[i], tol(kDead + kOpen[i]));
    EXPECT_TRUE(est.timing(i, true).confirms_told);
  }
  std::filesystem::remove_all(dir);
}

TEST(SprayTuneSectionValves, ATimeListOfTheWrongLengthIsAConfigError) {
  try {
    (void)test::load_with(test::source_path("config/rig-a.toml"), {"section_valves.close_s=[0.1, 0.2]"});
    FAIL() << "accepted two times for four sections";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("close_s"), std::string::npos) << what;
    EXPECT_NE(what.find("one time per section (4"), std::string::npos) << what;
  }
  for (const auto& [set, says] : {std::pair<std::string, std::string>{"section_valves.open_dead_s=[0.05]", "one dead time per section (4"},
                                   {"section_valves.close_dead_s=[0.05, 0.05, 7.0, 0.05]", "[0, 5]"}}) {
    try {
      (void)test::load_with(test::source_path("config/rig-a.toml"), {set});
      FAIL() << "accepted " << set;
    } catch (const std::exception& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(set.substr(15, set.find('=') - 15)), std::string::npos) << what;
      EXPECT_NE(what.find(says), std::string::npos) << what;
    }
  }
}

}  // namespace
