#include "spray/dds/fault_names.hpp"

#include <gtest/gtest.h>

#include <array>
#include <string>

namespace spray::daemon {
namespace {

TEST(FaultNames, OneNamePerFaultIdInOrder) {
  constexpr auto names = fault_names();
  static_assert(names.size() == kFaultCount);
  EXPECT_EQ(names[0], "pressure_stale");
  EXPECT_EQ(names[static_cast<std::size_t>(FaultId::OffRate)], "off_rate");
  EXPECT_EQ(names[static_cast<std::size_t>(FaultId::ValveNotResponding)], "valve_not_responding");
  EXPECT_EQ(names[static_cast<std::size_t>(FaultId::SpeedGroundDropout)], "speed_ground_dropout");
  EXPECT_EQ(names[static_cast<std::size_t>(FaultId::SpeedSourcesDisagree)], "speed_sources_disagree");
  for (auto n : names) EXPECT_NE(n, "?");
}

TEST(FaultNames, FormatsMaskAsCommaList) {
  std::array<char, 128> buf{};
  EXPECT_EQ(format_fault_list(0, buf), 4u);
  EXPECT_STREQ(buf.data(), "none");
  format_fault_list(fault_bit(FaultId::OverPressure) | fault_bit(FaultId::SpeedStale), buf);
  EXPECT_STREQ(buf.data(), "over_pressure,speed_stale");
  format_fault_list(1u << 20, buf);
  EXPECT_STREQ(buf.data(), "fault_20");
}

TEST(FaultNames, TruncatesWithEllipsisWhenBufferSmall) {
  std::array<char, 16> buf{};
  const std::size_t n = format_fault_list(0xfff, buf);
  EXPECT_EQ(n, 15u);
  EXPECT_EQ(std::string(buf.data()).substr(12), "...");
}

}  // namespace
}  // namespace spray::daemon
