#include "spray/sim/scenario_player.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::sim {
namespace {

Scenario field_like() {
  Scenario s;
  s.name = "t";
  s.rig = "rig-a";
  s.duration_s = 40.0;
  s.set_point = SetPointSource::Rate;
  s.speed = {{0.0, 0.0}, {3.0, 2.0}, {18.0, 2.0}, {20.0, 1.2}};
  s.target_rate = {{0.0, 200.0}, {30.0, 150.0}};
  s.sections = {{0.0, 0b1111}, {20.0, 0b0011}, {25.0, 0b1111}};
  s.spray = {{0.0, true}, {39.0, false}};
  return s;
}

TEST(ScenarioPlayer, AnswersSpeedRateSectionsAndSpray) {
  const ScenarioPlayer p(field_like());
  EXPECT_DOUBLE_EQ(p.at(1.5).speed_mps, 1.0);
  EXPECT_DOUBLE_EQ(p.at(19.0).speed_mps, 1.6);
  EXPECT_DOUBLE_EQ(p.at(29.999).target_rate_l_per_ha, 200.0);
  EXPECT_DOUBLE_EQ(p.at(30.0).target_rate_l_per_ha, 150.0);
  EXPECT_TRUE(std::isnan(p.at(10.0).p_set_bar));
  EXPECT_EQ(p.at(19.9).sections, 0b1111U);
  EXPECT_EQ(p.at(22.0).sections, 0b0011U);
  EXPECT_EQ(p.at(25.0).sections, 0b1111U);
  EXPECT_TRUE(p.at(38.9).spray_on);
  EXPECT_FALSE(p.at(39.5).spray_on);
  EXPECT_FALSE(p.at(39.9).finished);
  EXPECT_TRUE(p.at(40.0).finished);
  // Order of queries does not matter
  EXPECT_EQ(p.at(22.0).sections, p.at(22.0).sections);
}

TEST(ScenarioPlayer, PressureStepsAndDefaults) {
  Scenario s;
  s.name = "steps";
  s.duration_s = 25.0;
  s.speed = {{0.0, -1.0}};
  s.pressure_set = {{0.0, 2.0}, {5.0, 4.0}};
  const ScenarioPlayer p(s);
  EXPECT_DOUBLE_EQ(p.at(4.999).p_set_bar, 2.0);
  EXPECT_DOUBLE_EQ(p.at(5.0).p_set_bar, 4.0);
  EXPECT_TRUE(std::isnan(p.at(5.0).target_rate_l_per_ha));
  EXPECT_EQ(p.at(1.0).sections, kAllSections);  // no section events: all open
  EXPECT_TRUE(p.at(1.0).spray_on);              // no spray events: on
  EXPECT_DOUBLE_EQ(p.at(1.0).speed_mps, 1.0);
  EXPECT_EQ(p.at(1.0).direction, Direction::Reverse);
}

void expect_rejected(Scenario s, const std::string& field) {
  try {
    ScenarioPlayer p(std::move(s));
    FAIL() << "accepted, expected an error about " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(ScenarioValidation, NamesTheBadField) {
  Scenario s = field_like();
  s.duration_s = 0.0;
  expect_rejected(s, "Scenario.duration_s");
  s = field_like();
  s.rig = "rig-z";
  expect_rejected(s, "Scenario.rig");
  s = field_like();
  s.sections[2].t_s = 20.0;
  expect_rejected(s, "Scenario.sections[2].t_s");
  s = field_like();
  s.spray[0].t_s = 1.0;
  expect_rejected(s, "Scenario.spray[0].t_s");
  s = field_like();
  s.target_rate.clear();
  expect_rejected(s, "Scenario.target_rate");
  s = field_like();
  s.pressure_set = {{0.0, 3.0}};
  expect_rejected(s, "Scenario.pressure_set");
  s = field_like();
  s.speed.clear();
  expect_rejected(s, "Scenario.speed");
  s = field_like();
  s.target_rate[1].t_s = 41.0;
  expect_rejected(s, "Scenario.target_rate[1].t_s");
}

}  // namespace
}  // namespace spray::sim
