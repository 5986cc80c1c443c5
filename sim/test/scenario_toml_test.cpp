#include "spray/sim/scenario_toml.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <iterator>
#include <stdexcept>
#include <string>
#include <utility>

#include "spray/sim/scenario_player.hpp"

namespace spray::sim {
namespace {

std::string repo_file(const std::string& rel) {
  const char* root = std::getenv("SPRAY_SOURCE_DIR");
  return std::string(root ? root : ".") + "/" + rel;
}

TEST(ScenarioToml, ShippedStepRigA) {
  const Scenario s = load_scenario_file(repo_file("config/scenarios/step-rig-a.toml"));
  EXPECT_EQ(s.name, "step-rig-a");
  EXPECT_EQ(s.rig, "rig-a");
  EXPECT_EQ(s.set_point, SetPointSource::Pressure);
  ASSERT_EQ(s.pressure_set.size(), 5U);
  const double want[] = {2, 4, 3, 5, 2};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_DOUBLE_EQ(s.pressure_set[i].t_s, 5.0 * static_cast<double>(i));
    EXPECT_DOUBLE_EQ(s.pressure_set[i].p_bar, want[i]);
  }
  EXPECT_DOUBLE_EQ(s.duration_s, 25.0);
}

TEST(ScenarioToml, ShippedStepRigB) {
  const Scenario s = load_scenario_file(repo_file("config/scenarios/step-rig-b.toml"));
  EXPECT_EQ(s.rig, "rig-b");
  ASSERT_EQ(s.pressure_set.size(), 5U);
  const double want[] = {7, 12, 9, 14, 7};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_DOUBLE_EQ(s.pressure_set[i].t_s, 20.0 * static_cast<double>(i));  // benchmarks.md: 20 s
    EXPECT_DOUBLE_EQ(s.pressure_set[i].p_bar, want[i]);
  }
  EXPECT_DOUBLE_EQ(s.duration_s, 100.0);
}

// benchmarks.md scenario 4: 200 L/ha, constant speed, no soil noise, changes 3–4 s apart:
// 4 → 3 → 2 → 1 open, all on, 4 → 1 at once, all on, the middle two off, all on.
TEST(ScenarioToml, ShippedSectionsFollowBenchmarks) {
  for (const auto& [file, mps] : {std::pair{"config/scenarios/sections.toml", 2.0},
                                  std::pair{"config/scenarios/sections-2.8.toml", 2.8}}) {
    SCOPED_TRACE(file);
    const ScenarioPlayer p(load_scenario_file(repo_file(file)));
    const Scenario& s = p.scenario();
    EXPECT_EQ(s.rig, "rig-a");
    EXPECT_EQ(s.set_point, SetPointSource::Rate);
    EXPECT_DOUBLE_EQ(s.vehicle.soil_noise_mps, 0.0);
    EXPECT_DOUBLE_EQ(p.at(0.0).speed_mps, mps);
    EXPECT_DOUBLE_EQ(p.at(s.duration_s).speed_mps, mps);
    EXPECT_DOUBLE_EQ(p.at(10.0).target_rate_l_per_ha, 200.0);
    const SectionMask want[] = {0b1111, 0b0111, 0b0011, 0b0001, 0b1111, 0b0001, 0b1111, 0b1001, 0b1111};
    ASSERT_EQ(s.sections.size(), std::size(want));
    for (std::size_t i = 0; i < s.sections.size(); ++i) {
      EXPECT_EQ(s.sections[i].open & 0xFU, want[i]) << "event " << i;
      if (i > 0) {
        const double gap = s.sections[i].t_s - s.sections[i - 1].t_s;
        if (i > 1) {
          EXPECT_GE(gap, 3.0);
          EXPECT_LE(gap, 4.0);
        }
      }
    }
    EXPECT_GE(s.duration_s - s.sections.back().t_s, 3.0);  // the last change has its window
  }
}

TEST(ScenarioToml, ShippedFieldPassFollowsBenchmarks) {
  const ScenarioPlayer p(load_scenario_file(repo_file("config/scenarios/field-pass.toml")));
  const Scenario& s = p.scenario();
  EXPECT_EQ(s.set_point, SetPointSource::Rate);
  EXPECT_DOUBLE_EQ(s.duration_s, 40.0);
  EXPECT_DOUBLE_EQ(s.vehicle.soil_noise_mps, 0.1);
  EXPECT_DOUBLE_EQ(p.at(0.0).speed_mps, 0.0);
  EXPECT_DOUBLE_EQ(p.at(3.0).speed_mps, 2.0);
  EXPECT_DOUBLE_EQ(p.at(10.0).speed_mps, 2.0);
  EXPECT_DOUBLE_EQ(p.at(22.0).speed_mps, 1.2);
  EXPECT_DOUBLE_EQ(p.at(30.0).speed_mps, 2.8);
  EXPECT_DOUBLE_EQ(p.at(40.0).speed_mps, 0.0);
  EXPECT_DOUBLE_EQ(p.at(20.0).target_rate_l_per_ha, 200.0);
  EXPECT_EQ(p.at(22.0).sections, 0b0011U);  // half the sections off for 5 s
  EXPECT_EQ(p.at(26.0).sections, 0b1111U);
  EXPECT_TRUE(p.at(30.0).spray_on);
}

TEST(ScenarioToml, ShippedRateChangeStaysInTheNozzleWindow) {
  const ScenarioPlayer p(load_scenario_file(repo_file("config/scenarios/rate-change.toml")));
  // Rig A nozzles (ISO 03, 0.5 m): p = 3 bar · (V·v/400)²; window 1–6 bar
  for (double t = 0.0; t <= p.duration_s(); t += 0.01) {
    const auto a = p.at(t);
    const double bar = 3.0 * std::pow(a.target_rate_l_per_ha * a.speed_mps / 400.0, 2.0);
    ASSERT_GE(bar, 1.0) << t;
    ASSERT_LE(bar, 6.0) << t;
  }
  EXPECT_GE(p.scenario().target_rate.size(), 4U);
}

void expect_error(const std::string& text, const std::string& expected) {
  try {
    parse_scenario_toml(text, "t.toml");
    FAIL() << "accepted; expected: " << expected;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
}

const std::string kHead =
    "[scenario]\nname = \"x\"\nrig = \"rig-a\"\nduration_s = 10\nset_point = \"pressure\"\n"
    "[vehicle]\nspeed = [ { t_s = 0, mps = 2 } ]\n";

TEST(ScenarioToml, MinimalFileWithIntegersForNumbers) {
  const Scenario s = parse_scenario_toml(kHead + "[events]\npressure_set = [ { t_s = 0, bar = 3 } ]\n", "t.toml");
  EXPECT_DOUBLE_EQ(s.pressure_set[0].p_bar, 3.0);
  EXPECT_DOUBLE_EQ(s.speed[0].speed_mps, 2.0);
  EXPECT_TRUE(s.sections.empty());
}

TEST(ScenarioToml, ErrorsCarryFileLineColumnAndKey) {
  const std::string ok_events = "[events]\npressure_set = [ { t_s = 0, bar = 3 } ]\n";
  // unknown key, at its own position (line 2, column 1)
  expect_error("[scenario]\ncolour = 1\n", "t.toml:2:1: scenario.colour: unknown key");
  // unknown key inside an inline table
  expect_error(kHead + "[events]\npressure_set = [ { t_s = 0, bars = 3 } ]\n",
               "t.toml:9:29: events.pressure_set[0].bars: unknown key");
  // bad value (line 4 is duration_s)
  expect_error("[scenario]\nname = \"x\"\nrig = \"rig-a\"\nduration_s = -5\nset_point = \"pressure\"\n",
               "t.toml:4:14: scenario.duration_s: must lie within (0, 86400], got -5");
  expect_error(kHead + "[events]\npressure_set = [ { t_s = 0, bar = \"3\" } ]\n",
               "events.pressure_set[0].bar: must be a number");
  expect_error(kHead + "[events]\npressure_set = [ { t_s = 0, bar = 3 }, { t_s = 0, bar = 4 } ]\n",
               "t.toml:9:48: events.pressure_set[1].t_s: times must increase strictly");
  expect_error(kHead + "[events]\npressure_set = [ { t_s = 1, bar = 3 } ]\n",
               "events.pressure_set[0].t_s: the first point must be at t_s = 0");
  expect_error(kHead + "[events]\npressure_set = [ { t_s = 0, bar = 3 }, { t_s = 11, bar = 3 } ]\n",
               "events.pressure_set[1].t_s: must lie within [0, 10]");
  expect_error(kHead + ok_events + "target_rate = [ { t_s = 0, l_per_ha = 200 } ]\n",
               "events.target_rate: not allowed with scenario.set_point = \"pressure\"");
  expect_error(kHead + "[events]\nsections = [ { t_s = 0, open = [true, 1] } ]\n",
               "events.pressure_set: missing required key");
  expect_error(kHead + ok_events + "sections = [ { t_s = 0, open = [true, 1] } ]\n",
               "events.sections[0].open[1]: must be true or false");
  expect_error(kHead + ok_events + "spray = [ { t_s = 0 } ]\n", "events.spray[0].on: missing required key");
  expect_error("[scenario]\nname = \"x\"\nrig = \"rig-q\"\n", "t.toml:3:7: scenario.rig: must be \"rig-a\" or \"rig-b\"");
  expect_error(kHead, "events: missing required key");
  expect_error("[scenario]\nname = \"x\"\nrig = \"rig-a\"\nduration_s = 10\nset_point = \"flow\"\n",
               "scenario.set_point: must be \"pressure\" or \"rate\", got \"flow\"");
  expect_error(kHead + "seed = -1\n" + ok_events, "vehicle.seed: must be an integer >= 0");
}

TEST(ScenarioToml, SyntaxErrorsAndUnreadableFiles) {
  expect_error("[scenario\n", "t.toml:1:");
  try {
    load_scenario_file("/nonexistent/x.toml");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/x.toml: cannot read file");
  }
}

TEST(ScenarioToml, TableEntryPointUsesThePathInMessages) {
  const toml::table t = toml::parse(std::string_view{"[scenario]\nname = 1\n"}, std::string_view{"ignored.toml"});
  try {
    load_scenario_toml(t, "given.toml");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("given.toml:2:8: scenario.name: must be a string"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace spray::sim

namespace spray::sim {
namespace {

// Wheel slip, radar and GNSS ([vehicle] slip keys, [radar], [gnss]).
TEST(ScenarioToml, ShippedSlipScenarios) {
  const Scenario w = load_scenario_file(repo_file("config/scenarios/field-pass-slip-wheel.toml"));
  EXPECT_DOUBLE_EQ(w.vehicle.slip_mean, 0.06);
  EXPECT_DOUBLE_EQ(w.vehicle.slip_spread, 0.03);
  EXPECT_DOUBLE_EQ(w.vehicle.wheel_calibration, 1.015);
  ASSERT_EQ(w.vehicle.wet_patches.size(), 1U);
  EXPECT_DOUBLE_EQ(w.vehicle.wet_patches[0].slip, 0.12);
  EXPECT_FALSE(w.radar.enabled);
  EXPECT_FALSE(w.gnss.enabled);
  const Scenario r = load_scenario_file(repo_file("config/scenarios/field-pass-slip-radar.toml"));
  EXPECT_TRUE(r.radar.enabled);
  EXPECT_EQ(r.radar.bus, GroundSensorBus::GroundBased);
  const Scenario g = load_scenario_file(repo_file("config/scenarios/field-pass-slip-gnss.toml"));
  EXPECT_TRUE(g.gnss.enabled);
  EXPECT_EQ(g.gnss.bus, GroundSensorBus::MachineSelected);
  EXPECT_DOUBLE_EQ(g.gnss.latency_s, 0.15);
  const Scenario d = load_scenario_file(repo_file("config/scenarios/field-pass-radar-dropout.toml"));
  ASSERT_EQ(d.radar.dropouts.size(), 1U);
  EXPECT_DOUBLE_EQ(d.radar.dropouts[0].duration_s, 5.0);
  const Scenario s = load_scenario_file(repo_file("config/scenarios/field-pass-wheel-spin.toml"));
  ASSERT_EQ(s.vehicle.spins.size(), 1U);
  EXPECT_DOUBLE_EQ(s.vehicle.spins[0].slip, 0.30);
  const Scenario f = load_scenario_file(repo_file("config/scenarios/field-pass.toml"));
  EXPECT_FALSE(f.radar.enabled);  // the shipped field pass: the wheel only, as before
  EXPECT_EQ(f.vehicle.slip_mean, 0.0);
  EXPECT_EQ(f.vehicle.wheel_calibration, 1.0);
}

TEST(ScenarioToml, SlipAndSensorErrorsNameTheKey) {
  const std::string head =
      "[scenario]\nname = \"x\"\nrig = \"rig-a\"\nduration_s = 10\nset_point = \"rate\"\n"
      "[events]\ntarget_rate = [ { t_s = 0, l_per_ha = 200 } ]\n";
  const std::string veh = "[vehicle]\nspeed = [ { t_s = 0, mps = 2 } ]\n";
  auto error_of = [&](const std::string& text) {
    try {
      parse_scenario_toml(head + text, "t.toml");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of(veh + "wheel_calibration = 3.0\n").find("t.toml:10:21: vehicle.wheel_calibration: must lie within"),
            std::string::npos) << error_of(veh + "wheel_calibration = 3.0\n");
  EXPECT_NE(error_of(veh + "wet_patch = [ { from_m = 20, to_m = 10, slip = 0.1 } ]\n")
                .find("vehicle.wet_patch[0].to_m: must be greater than from_m"),
            std::string::npos);
  EXPECT_NE(error_of(veh + "[radar]\npgn = \"wheel\"\n").find("radar.pgn: must be"), std::string::npos);
  EXPECT_NE(error_of(veh + "[gnss]\nlatency = 0.1\n").find("gnss.latency: unknown key"), std::string::npos);
  EXPECT_NE(error_of(veh + "[radar]\ndropouts = [ { t_s = 20, duration_s = 1 } ]\n")
                .find("radar.dropouts[0].t_s: must lie within"),
            std::string::npos);
}

}  // namespace
}  // namespace spray::sim
