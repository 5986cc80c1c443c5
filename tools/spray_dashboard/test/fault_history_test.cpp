#include "spray/dashboard/fault_history.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace spray::dashboard {
namespace {

spray_rig_Status status(uint64_t cycles, bool stale, bool over) {
  spray_rig_Status s{};
  s.t_ns = static_cast<int64_t>(cycles) * 1'000'000;
  s.cycles = cycles;
  s.fault_count = 2;
  std::strcpy(s.faults[0].name, "pressure_stale");
  std::strcpy(s.faults[1].name, "over_pressure");
  s.faults[0].active = stale;
  s.faults[1].active = over;
  return s;
}

TEST(FaultHistory, RecordsEachRaiseAndClearOnce) {
  FaultHistory h;
  h.on_status(status(1000, false, false));
  EXPECT_TRUE(h.events().empty());
  h.on_status(status(1500, true, false));
  h.on_status(status(2000, true, false));  // unchanged: no event
  h.on_status(status(2500, false, true));
  ASSERT_EQ(h.events().size(), 3u);
  EXPECT_EQ(h.events()[0].name, "pressure_stale");
  EXPECT_TRUE(h.events()[0].raised);
  EXPECT_DOUBLE_EQ(h.events()[0].t_s, 1.5);
  EXPECT_EQ(h.events()[1].name, "pressure_stale");
  EXPECT_FALSE(h.events()[1].raised);
  EXPECT_EQ(h.events()[2].name, "over_pressure");
  EXPECT_TRUE(h.events()[2].raised);
}

TEST(FaultHistory, FirstStatusListsWhatIsActiveAndARestartIsAnEvent) {
  FaultHistory h;
  h.on_status(status(1000, true, false));
  ASSERT_EQ(h.events().size(), 1u);
  EXPECT_TRUE(h.events()[0].raised);
  h.on_status(status(10, true, false));  // cycles went down: another daemon run
  ASSERT_EQ(h.events().size(), 2u);
  EXPECT_EQ(h.events()[1].name, "daemon restarted");
}

TEST(FaultHistory, KeepsOnlyTheNewestEvents) {
  FaultHistory h(4);
  for (uint64_t i = 1; i <= 10; ++i) h.on_status(status(i * 100, i % 2 == 1, false));
  ASSERT_EQ(h.events().size(), 4u);
  EXPECT_DOUBLE_EQ(h.events().back().t_s, 1.0);
}

}  // namespace
}  // namespace spray::dashboard
