#include "spray/daemon/timed_commands.hpp"

#include <gtest/gtest.h>

using namespace spray::daemon;

TEST(TimedCommandQueue, ReleasesEachAtTMinusLeadInOrder) {
  TimedCommandQueue<4> q;
  TimedCommand a{TimedCommand::Kind::Sections, 1'000'000'000, 0, 0x3, 0, 1};
  TimedCommand b{TimedCommand::Kind::TargetRate, 900'000'000, 0, 0, 180.0, 2};
  ASSERT_TRUE(q.push(a, 300'000'000));  // release at 0.7 s
  ASSERT_TRUE(q.push(b, 100'000'000));  // release at 0.8 s
  TimedCommand out{};
  EXPECT_FALSE(q.pop_due(699'999'999, out));
  ASSERT_TRUE(q.pop_due(700'000'000, out));
  EXPECT_EQ(out.sequence, 1u);
  EXPECT_FALSE(q.pop_due(799'999'999, out));
  ASSERT_TRUE(q.pop_due(800'000'000, out));
  EXPECT_EQ(out.sequence, 2u);
  EXPECT_EQ(q.size(), 0u);
}

TEST(TimedCommandQueue, SectionsSwitchedOffByHandStayOffInQueuedMasks) {
  TimedCommandQueue<4> q;
  ASSERT_TRUE(q.push({TimedCommand::Kind::Sections, 1'000'000'000, 0, 0xF, 0, 1}, 0));
  ASSERT_TRUE(q.push({TimedCommand::Kind::TargetRate, 1'100'000'000, 0, 0xF, 180.0, 2}, 0));
  ASSERT_TRUE(q.push({TimedCommand::Kind::Sections, 1'200'000'000, 0, 0x6, 0, 3}, 0));
  q.switch_off_sections(0x4);  // section 3 off by hand
  TimedCommand out{};
  ASSERT_TRUE(q.pop_due(2'000'000'000, out));
  EXPECT_EQ(out.mask, 0xBu);
  ASSERT_TRUE(q.pop_due(2'000'000'000, out));
  EXPECT_EQ(out.mask, 0xFu);  // a rate's mask is not a section command
  ASSERT_TRUE(q.pop_due(2'000'000'000, out));
  EXPECT_EQ(out.mask, 0x2u);
}

TEST(TimedCommandQueue, EraseAtRemovesOnlyThatKindAtThatT) {
  TimedCommandQueue<4> q;
  ASSERT_TRUE(q.push({TimedCommand::Kind::Sections, 1'000'000'000, 0, 0x3, 0, 1}, 0));
  ASSERT_TRUE(q.push({TimedCommand::Kind::TargetRate, 1'000'000'000, 0, 0, 180.0, 2}, 0));
  ASSERT_TRUE(q.push({TimedCommand::Kind::Sections, 1'000'200'000, 0, 0x1, 0, 3}, 0));
  EXPECT_EQ(q.erase_at(TimedCommand::Kind::Sections, 1'000'050'000, 100'000), 1u);
  ASSERT_EQ(q.size(), 2u);
  TimedCommand out{};
  ASSERT_TRUE(q.pop_due(2'000'000'000, out));
  EXPECT_EQ(out.sequence, 2u);  // the rate for the same T stays
  ASSERT_TRUE(q.pop_due(2'000'000'000, out));
  EXPECT_EQ(out.sequence, 3u);  // 0.2 ms later is another T
}

TEST(TimedCommandQueue, FullQueueRefuses) {
  TimedCommandQueue<2> q;
  EXPECT_TRUE(q.push({}, 0));
  EXPECT_TRUE(q.push({}, 0));
  EXPECT_FALSE(q.push({}, 0));
}

TEST(ConfigLeadProvider, SectionLeadAndRateLeadOnTheModel) {
  spray::control::SetpointCalculator sp({});
  ConfigLeadParams p;
  p.max_lead_s = 0.6;
  p.section_switch_s = 0.4;
  p.has_angle_map = true;
  ConfigLeadProvider leads(p, sp);
  EXPECT_DOUBLE_EQ(leads.section_lead_s(0xF, 0x7), 0.6 + 0.2);
  p.compensation = false;
  EXPECT_DOUBLE_EQ(ConfigLeadProvider(p, sp).section_lead_s(0xF, 0x7), 0.2);
  // Raising: the fast direction's dead time + half the travel; more rate, more travel.
  const double up_small = leads.rate_lead_s(150, 160, 2.0, 12), up_big = leads.rate_lead_s(150, 250, 2.0, 12);
  EXPECT_GT(up_small, 0.1);
  EXPECT_GT(up_big, up_small);
  EXPECT_GT(leads.rate_lead_s(250, 150, 2.0, 12), 0.2);  // lowering: 0.2 s dead time
}

// What the loop orders section changes by: the mask in force before a change (the change due
// last before it, else the current one) and the first release among changes due before it.
TEST(TimedCommandQueue, MaskBeforeAndEarliestReleaseBeforeFollowT) {
  TimedCommandQueue<4> q;
  TimedCommand a{TimedCommand::Kind::Sections, 1'000'000'000, 0, 0x3, 0, 1};
  TimedCommand b{TimedCommand::Kind::Sections, 1'100'000'000, 0, 0x7, 0, 2};
  TimedCommand r{TimedCommand::Kind::TargetRate, 1'050'000'000, 0, 0x1, 180.0, 3};
  ASSERT_TRUE(q.push(b, 0));            // release 1.1 s
  ASSERT_TRUE(q.push(a, 50'000'000));   // release 0.95 s
  ASSERT_TRUE(q.push(r, 0));
  EXPECT_EQ(q.latest_mask_before(TimedCommand::Kind::Sections, 1'000'000'000, 0xF), 0xFu);  // none before a
  EXPECT_EQ(q.latest_mask_before(TimedCommand::Kind::Sections, 1'100'000'000, 0xF), 0x3u);  // a, not the rate
  EXPECT_EQ(q.latest_mask_before(TimedCommand::Kind::Sections, 2'000'000'000, 0xF), 0x7u);
  EXPECT_EQ(q.earliest_release_before(TimedCommand::Kind::Sections, 1'000'000'000), INT64_MAX);
  EXPECT_EQ(q.earliest_release_before(TimedCommand::Kind::Sections, 1'100'000'000), 950'000'000);
}
