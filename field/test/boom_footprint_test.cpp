#include "spray/field/boom_footprint.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <stdexcept>

using namespace spray::field;

TEST(BoomFootprint, EdgesBehindAndRightOfTheAntenna) {
  BoomGeometry g{{2, 3, 2}, 1.5, 0.5};
  BoomFootprint b(g);
  EXPECT_EQ(b.sections(), 3);
  EXPECT_DOUBLE_EQ(b.width_m(), 7.0);
  // Heading north: the boom is 1.5 m south of the antenna, its centre 0.5 m east.
  const Vec2 c = b.boom_centre({10, 20}, 0.0);
  EXPECT_NEAR(c.x, 10.5, 1e-12);
  EXPECT_NEAR(c.y, 18.5, 1e-12);
  EXPECT_NEAR(b.edge(0, {10, 20}, 0.0).x, 10.5 - 3.5, 1e-12);  // left end west
  EXPECT_NEAR(b.edge(3, {10, 20}, 0.0).x, 10.5 + 3.5, 1e-12);
  // Heading east: left is north.
  const SectionEdges s0 = b.section(0, {0, 0}, std::numbers::pi / 2);
  EXPECT_NEAR(s0.left.x, -1.5, 1e-12);
  EXPECT_NEAR(s0.left.y, 3.0, 1e-12);
  EXPECT_NEAR(s0.right.y, 1.0, 1e-12);
}

TEST(BoomFootprint, RejectsBadGeometry) {
  EXPECT_THROW(BoomFootprint(BoomGeometry{{}, 0, 0}), std::invalid_argument);
  EXPECT_THROW(BoomFootprint(BoomGeometry{{1, 0}, 0, 0}), std::invalid_argument);
  EXPECT_THROW(BoomFootprint(BoomGeometry{std::vector<double>(65, 1.0), 0, 0}), std::invalid_argument);
}
