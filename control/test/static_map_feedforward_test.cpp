// The inverse static valve map used as feedforward (000 Table 2 as the identified map).
#include "spray/control/static_map_feedforward.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace spray::control {
namespace {

// Rig B's map falls with aperture (000 Table 2, opening column, rounded).
StaticMapFeedforwardParams table2() {
  return {{10, 40, 70, 100}, {15.5, 12.94, 6.96, 6.12}};
}

TEST(StaticMapFeedforward, InvertsTheMapByLinearInterpolation) {
  const StaticMapFeedforward ff(table2());
  ASSERT_TRUE(ff.enabled());
  EXPECT_NEAR(ff.aperture_pct(12.94), 40.0, 1e-9);
  EXPECT_NEAR(ff.aperture_pct(6.96), 70.0, 1e-9);
  // Half way between the 40 % and 70 % rows in pressure is half way in aperture.
  EXPECT_NEAR(ff.aperture_pct(0.5 * (12.94 + 6.96)), 55.0, 1e-9);
}

TEST(StaticMapFeedforward, ClampsBeyondTheMapAndPassesNaN) {
  const StaticMapFeedforward ff(table2());
  EXPECT_NEAR(ff.aperture_pct(20.0), 10.0, 1e-9);   // above the highest pressure: most closed
  EXPECT_NEAR(ff.aperture_pct(1.0), 100.0, 1e-9);   // below the lowest: fully open
  EXPECT_TRUE(std::isnan(ff.aperture_pct(std::nan(""))));
}

TEST(StaticMapFeedforward, EmptyIsDisabled) {
  const StaticMapFeedforward ff{};
  EXPECT_FALSE(ff.enabled());
  EXPECT_TRUE(std::isnan(ff.aperture_pct(7.0)));
}

TEST(StaticMapFeedforward, RejectsBadMaps) {
  EXPECT_THROW(StaticMapFeedforward({{10, 20}, {15.0}}), std::invalid_argument);       // lengths
  EXPECT_THROW(StaticMapFeedforward({{10}, {15.0}}), std::invalid_argument);           // one row
  EXPECT_THROW(StaticMapFeedforward({{10, 20, 30}, {15, 12, 13}}), std::invalid_argument);  // not monotonic
  EXPECT_THROW(StaticMapFeedforward({{10, 20}, {15, std::nan("")}}), std::invalid_argument);
}

}  // namespace
}  // namespace spray::control
