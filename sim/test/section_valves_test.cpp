// The section valves as they are: each section's own time per direction, a dead time, a drift.
#include "spray/sim/section_valves.hpp"

#include <gtest/gtest.h>

namespace spray::sim {
namespace {

constexpr double kDt = 1e-3;

void run(SectionValveBank& b, double s) {
  for (int i = 0; i < static_cast<int>(s / kDt + 0.5); ++i) b.step(kDt);
}

BoomLayout four(std::vector<double> open_s, std::vector<double> close_s) {
  BoomLayout boom{};
  boom.section_open_s = std::move(open_s);
  boom.section_close_s = std::move(close_s);
  return boom;
}

TEST(SectionValveBank, EachSectionAndDirectionHasItsOwnTime) {
  SectionValveBank b(four({0.2, 0.4, 0.6, 0.8}, {0.1, 0.2, 0.3, 0.4}));
  b.command(0b0000);
  run(b, 0.1);
  EXPECT_EQ(b.feedback(), 0b1110U);  // section 1 closed in 0.1 s
  EXPECT_NEAR(b.open_fraction(3), 0.75, 1e-9);
  run(b, 0.3);
  EXPECT_EQ(b.feedback(), 0b0000U);
  b.command(0b1111);
  run(b, 0.3);
  EXPECT_EQ(b.feedback(), 0b0001U);  // only the 0.2-s opener is open
  EXPECT_NEAR(b.open_fraction(1), 0.75, 1e-9);
  run(b, 0.5);
  EXPECT_EQ(b.feedback(), 0b1111U);
}

TEST(SectionValveBank, DeadTimeDelaysTheRampAndInstantValves) {
  BoomLayout boom{};
  boom.section_dead_time_s = 0.05;
  SectionValveBank b(boom);  // instant, but 50 ms late
  b.command(0b0001);
  EXPECT_DOUBLE_EQ(b.effective_nozzles(), 12.0);
  run(b, 0.049);
  EXPECT_DOUBLE_EQ(b.effective_nozzles(), 12.0);
  run(b, 0.002);
  EXPECT_DOUBLE_EQ(b.effective_nozzles(), 3.0);
  EXPECT_EQ(b.feedback(), 0b0001U);
}

TEST(SectionValveBank, DriftSlowsTheValvesOverTheRun) {
  BoomLayout boom{};
  boom.section_switch_s = 0.4;
  boom.section_drift_factor = 2.0;
  boom.section_drift_over_s = 10.0;
  SectionValveBank b(boom);
  EXPECT_DOUBLE_EQ(b.switch_time_s(0, true), 0.4);
  run(b, 5.0);
  EXPECT_NEAR(b.switch_time_s(0, false), 0.6, 1e-9);
  run(b, 6.0);
  EXPECT_NEAR(b.switch_time_s(0, false), 0.8, 1e-9);  // stays at 2× after drift_over_s
  b.command(0b0111);
  run(b, 0.79);
  EXPECT_EQ(b.feedback(), 0b1111U);
  run(b, 0.02);
  EXPECT_EQ(b.feedback(), 0b0111U);
}

TEST(SectionValveBank, SpreadIsDeterministicAndWithinItsBounds) {
  BoomLayout a{}, b{};
  spread_section_times(a, 0.5, 0.3, 1.5, 7);
  spread_section_times(b, 0.5, 0.3, 1.5, 7);
  ASSERT_EQ(a.section_open_s.size(), 4U);
  EXPECT_EQ(a.section_open_s, b.section_open_s);
  EXPECT_EQ(a.section_close_s, b.section_close_s);
  bool differ = false;
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_GE(a.section_close_s[i], 0.35 - 1e-12);
    EXPECT_LE(a.section_close_s[i], 0.65 + 1e-12);
    EXPECT_GE(a.section_open_s[i], 0.75 * 0.7 - 1e-12);
    EXPECT_LE(a.section_open_s[i], 0.75 * 1.3 + 1e-12);
    differ |= a.section_close_s[i] != a.section_close_s[0];
  }
  EXPECT_TRUE(differ);
  BoomLayout bad{};
  bad.section_open_s = {0.1, 0.2};  // not one per section
  EXPECT_THROW(validate_boom(bad, "sim"), std::invalid_argument);
}

}  // namespace
}  // namespace spray::sim
