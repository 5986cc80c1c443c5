#include "spray/control/stability.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

using spray::control::check_observer_gain;
using spray::control::max_stable_observer_gain;

TEST(Stability, Theorem1BoundForRigA) {
  EXPECT_NEAR(max_stable_observer_gain(0.2), 7.854, 1e-3);  // 002 §6: "maximum E ... of 7.85"
  EXPECT_THROW(max_stable_observer_gain(0.0), std::invalid_argument);
}

TEST(Stability, CheckAcceptsPaperGainAndNamesViolation) {
  EXPECT_FALSE(check_observer_gain(7.0, 0.2).has_value());
  const auto msg = check_observer_gain(12.0, 0.2);
  ASSERT_TRUE(msg.has_value());
  EXPECT_NE(msg->find("E = 12"), std::string::npos) << *msg;
  EXPECT_NE(msg->find("7.854"), std::string::npos) << *msg;
  EXPECT_NE(msg->find("h_max = 0.2"), std::string::npos) << *msg;
  EXPECT_TRUE(check_observer_gain(-1.0, 0.2).has_value());
  EXPECT_TRUE(check_observer_gain(1.0, 0.0).has_value());
}
