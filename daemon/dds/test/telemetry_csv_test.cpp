#include "spray/dds/telemetry_csv.hpp"

#include <gtest/gtest.h>

#include <array>
#include <string>

namespace spray::daemon {
namespace {

std::size_t count(std::string_view s, char c) {
  std::size_t n = 0;
  for (char x : s) n += x == c;
  return n;
}

TEST(TelemetryCsv, HeaderHasTheDaemonsEighteenColumns) {
  EXPECT_EQ(count(kTelemetryCsvHeader, ','), 17u);
  EXPECT_TRUE(kTelemetryCsvHeader.starts_with("t_s,p_raw_bar,"));
  EXPECT_TRUE(kTelemetryCsvHeader.ends_with(",faults,state,controller"));
}

TEST(TelemetryCsv, RowMatchesHeaderAndFormatsFields) {
  TelemetrySample s;
  s.t_ns = 1'500'000'000;
  s.p_raw_bar = 3.25;
  s.p_true_bar = -1;
  s.sections_cmd_mask = 15;
  s.active_faults = 4096;
  s.state = 1;
  s.controller = {'s', 'm', 'c', '2'};
  std::array<char, kTelemetryCsvRowMax> buf{};
  const std::size_t n = format_telemetry_csv_row(s, buf);
  const std::string row(buf.data(), n);
  EXPECT_EQ(count(row, ','), 17u);
  EXPECT_EQ(row, "1.500000,3.25,0,0,-1,0,0,0,0,0,0,0,0,15,0,4096,1,smc2\n");
}

TEST(TelemetryCsv, TooSmallBufferGivesZero) {
  std::array<char, 8> buf{};
  EXPECT_EQ(format_telemetry_csv_row(TelemetrySample{}, buf), 0u);
}

}  // namespace
}  // namespace spray::daemon
