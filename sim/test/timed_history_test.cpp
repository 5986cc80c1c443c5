#include "spray/sim/timed_history.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace spray::sim {
namespace {

TEST(TimedHistory, InterpolatesAndHoldsTheEnds) {
  TimedHistory h(1.0, 0.1, 0.0, 5.0);
  EXPECT_DOUBLE_EQ(h.value_at(-3.0), 5.0);  // the past before t0 is the initial value
  h.push(0.1, 6.0);
  h.push(0.2, 8.0);
  EXPECT_DOUBLE_EQ(h.value_at(0.05), 5.5);
  EXPECT_DOUBLE_EQ(h.value_at(0.15), 7.0);
  EXPECT_DOUBLE_EQ(h.value_at(0.2), 8.0);
  EXPECT_DOUBLE_EQ(h.value_at(9.0), 8.0);
}

TEST(TimedHistory, KeepsTheSpanWhenFull) {
  TimedHistory h(0.2, 0.01, 0.0, 0.0);
  const std::size_t cap = h.capacity();
  for (int i = 1; i <= 1000; ++i) h.push(i * 0.01, i * 0.01);  // a ramp v = t
  EXPECT_EQ(h.size(), cap);
  EXPECT_NEAR(h.value_at(10.0 - 0.2), 9.8, 1e-9);   // still inside the kept span
  EXPECT_NEAR(h.value_at(10.0 - 0.15), 9.85, 1e-9);
}

TEST(TimedHistory, DropsSamplesCloserThanMinimumOrBackwards) {
  TimedHistory h(1.0, 0.1, 0.0, 0.0);
  h.push(0.05, 100.0);  // too close to t0
  EXPECT_EQ(h.size(), 1U);
  h.push(0.1, 1.0);
  h.push(0.0, 50.0);  // backwards
  EXPECT_EQ(h.size(), 2U);
  EXPECT_DOUBLE_EQ(h.value_at(0.1), 1.0);
}

TEST(TimedHistory, ResetAndBadConstruction) {
  TimedHistory h(1.0, 0.1, 0.0, 0.0);
  h.push(0.5, 3.0);
  h.reset(2.0, 7.0);
  EXPECT_EQ(h.size(), 1U);
  EXPECT_DOUBLE_EQ(h.value_at(0.5), 7.0);
  EXPECT_THROW(TimedHistory(0.0, 0.1, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(TimedHistory(1.0, -0.1, 0.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace spray::sim
