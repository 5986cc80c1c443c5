#include "spray/sim/boom.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace spray::sim {
namespace {

TEST(Boom, CountsOpenNozzlesPerSection) {
  BoomLayout b;
  b.nozzles_per_section = {2, 3, 4};
  EXPECT_EQ(total_nozzles(b), 9);
  EXPECT_EQ(open_nozzles(b, kAllSections), 9);
  EXPECT_EQ(open_nozzles(b, 0b101), 6);
  EXPECT_EQ(open_nozzles(b, 0), 0);
  EXPECT_EQ(all_sections_mask(3), 0b111U);
  EXPECT_EQ(all_sections_mask(32), 0xFFFF'FFFFu);
  EXPECT_EQ(all_sections_mask(64), kAllSections);
  EXPECT_EQ(all_sections_mask(0), 0U);
}

TEST(Boom, NozzleLaw) {
  const BoomLayout b;  // ISO 03: 1.2 L/min at 3 bar
  EXPECT_DOUBLE_EQ(nozzle_flow_lpm(b, 3.0), 1.2);
  EXPECT_NEAR(nozzle_flow_lpm(b, 5.88), 1.2 * std::sqrt(5.88 / 3.0), 1e-12);
  EXPECT_DOUBLE_EQ(nozzle_flow_lpm(b, -1.0), 0.0);
  EXPECT_DOUBLE_EQ(nozzle_flow_lpm(b, NAN), 0.0);
}

TEST(Boom, ValidationNamesTheField) {
  BoomLayout b;
  b.nozzle_spacing_m = 0.0;
  try {
    validate_boom(b, "RigX");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "RigX.boom.nozzle_spacing_m must be positive");
  }
  BoomLayout c;
  c.nozzles_per_section = {0, 0};
  EXPECT_THROW(validate_boom(c, "RigX"), std::invalid_argument);
  EXPECT_NO_THROW(validate_boom(BoomLayout{}, "RigX"));
}

}  // namespace
}  // namespace spray::sim
