#include "spray/daemon/clock.hpp"

#include <gtest/gtest.h>

using spray::daemon::MonotonicClock;
using spray::daemon::SimulatedClock;

TEST(MonotonicClock, NeverGoesBackwards) {
  MonotonicClock clock;
  int64_t previous = clock.now_ns();
  EXPECT_GT(previous, 0);
  for (int i = 0; i < 1000; ++i) {
    const int64_t now = clock.now_ns();
    ASSERT_GE(now, previous);
    previous = now;
  }
  EXPECT_FALSE(clock.simulated());
}

TEST(MonotonicClock, SleepUntilReturnsNoEarlierThanTheDeadline) {
  MonotonicClock clock;
  const int64_t deadline = clock.now_ns() + 2'000'000;
  EXPECT_GE(clock.sleep_until(deadline), deadline);
  EXPECT_GE(clock.now_ns(), deadline);
}

TEST(MonotonicClock, PastDeadlineReturnsAtOnceWithTheCurrentTime) {
  MonotonicClock clock;
  const int64_t before = clock.now_ns();
  const int64_t woke = clock.sleep_until(before - 1'000'000'000);
  EXPECT_GE(woke, before);
}

TEST(SimulatedClock, SleepJumpsToTheDeadline) {
  SimulatedClock clock(100);
  EXPECT_EQ(clock.sleep_until(5'000), 5'000);
  EXPECT_EQ(clock.sleep_until(10), 5'000);  // never backwards
  EXPECT_TRUE(clock.simulated());
}
