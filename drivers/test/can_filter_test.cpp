#include "spray/can/can_filter.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

using spray::can::CanFilter;
using spray::can::CanFrame;

namespace {
CanFrame std_frame(uint32_t id) { return CanFrame{id, false, false, 0, {}, 0}; }
CanFrame ext_frame(uint32_t id) { return CanFrame{id, true, false, 0, {}, 0}; }
}  // namespace

TEST(CanFilter, ExactStdMatchesOnlyThatStdId) {
  const auto f = CanFilter::exact_std(0x181);
  EXPECT_TRUE(f.matches(std_frame(0x181)));
  EXPECT_FALSE(f.matches(std_frame(0x182)));
  EXPECT_FALSE(f.matches(ext_frame(0x181)));  // format is part of the match
}

TEST(CanFilter, MaskSelectsARange) {
  const CanFilter tpdo1_any_node{0x180, 0x780, false};  // 0x180..0x1FF
  EXPECT_TRUE(tpdo1_any_node.matches(std_frame(0x1A5)));
  EXPECT_FALSE(tpdo1_any_node.matches(std_frame(0x285)));
}

TEST(CanFilter, J1939IgnoringSourceAddress) {
  const auto f = CanFilter::ext_ignoring_source(0x0CFE48F0);
  EXPECT_TRUE(f.matches(ext_frame(0x0CFE4801)));
  EXPECT_TRUE(f.matches(ext_frame(0x18FE48F0)));  // other priority, same PGN
  EXPECT_FALSE(f.matches(ext_frame(0x0CFE49F0)));
}

TEST(CanFilter, ErrorFramesNeverMatchIdFilters) {
  CanFrame e = std_frame(0x40);
  e.error = true;
  EXPECT_FALSE(CanFilter::exact_std(0x40).matches(e));
}

TEST(CanFilter, EmptyListPassesEverything) {
  std::vector<CanFilter> none;
  EXPECT_TRUE(spray::can::passes_filters(none, std_frame(0x7FF)));
  std::vector<CanFilter> two{CanFilter::exact_std(1), CanFilter::exact_ext(2)};
  EXPECT_TRUE(spray::can::passes_filters(two, ext_frame(2)));
  EXPECT_FALSE(spray::can::passes_filters(two, std_frame(2)));
}

TEST(CanFilter, ValidateRejectsOutOfRangeWithTheParameterName) {
  EXPECT_NO_THROW(spray::can::validate_filter(CanFilter::exact_ext(0x1FFFFFFF), "f"));
  try {
    spray::can::validate_filter(CanFilter{0x800, 0x7FF, false}, "can.filters[3]");
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("can.filters[3]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(spray::can::validate_filter(CanFilter{1, 0x3FFFFFFF, true}, "m"), std::invalid_argument);
}
