#include "spray/control/gain_schedule.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "spray/control/split_pi.hpp"

using namespace spray::control;

namespace {
std::string error_of(GainScheduleParams p) {
  try {
    GainSchedule s(std::move(p));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(GainSchedule, Table3NearestBand) {
  const GainSchedule s(paper000_table3(ScheduleLookup::NearestBand));
  EXPECT_DOUBLE_EQ(s.gains(12.0, kOpening).kp, -3.5);
  EXPECT_DOUBLE_EQ(s.gains(12.0, kOpening).ti_s, 1.2);
  EXPECT_DOUBLE_EQ(s.gains(6.5, kOpening).kp, -7.0);
  EXPECT_DOUBLE_EQ(s.gains(12.0, kClosing).kp, -3.3);
  EXPECT_DOUBLE_EQ(s.gains(6.5, kClosing).kp, -8.0);
  EXPECT_DOUBLE_EQ(s.gains(6.5, kClosing).ti_s, 1.1);
  // Outside the table: nearest band (000 runs 5–15 bar).
  EXPECT_DOUBLE_EQ(s.gains(15.0, kOpening).kp, -3.5);
  EXPECT_DOUBLE_EQ(s.gains(5.0, kClosing).kp, -8.0);
  // Model columns.
  EXPECT_DOUBLE_EQ(s.model(10.0, kClosing).k, -0.21);
  EXPECT_DOUBLE_EQ(s.model(10.0, kClosing).tau_s, 1.42);
  EXPECT_DOUBLE_EQ(s.model(6.5, kOpening).delay_s, 0.63);
  // Stored ascending whatever the table order.
  EXPECT_DOUBLE_EQ(s.bands(kOpening).front().p_from_bar, 6.0);
  EXPECT_DOUBLE_EQ(s.bands(kOpening).back().p_to_bar, 14.0);
}

TEST(GainSchedule, Table3Interpolated) {
  const GainSchedule s(paper000_table3(ScheduleLookup::Interpolated));
  // Centres 6.5 and 10.5 bar: halfway (8.5 bar) is the mean of the two rows.
  EXPECT_NEAR(s.gains(8.5, kOpening).kp, -5.25, 1e-12);
  EXPECT_NEAR(s.gains(8.5, kOpening).ti_s, 1.1, 1e-12);
  EXPECT_NEAR(s.gains(8.5, kClosing).kp, -5.65, 1e-12);
  EXPECT_DOUBLE_EQ(s.gains(14.0, kOpening).kp, -3.5);  // held beyond the outer centres
  EXPECT_DOUBLE_EQ(s.gains(6.0, kClosing).kp, -8.0);
  // Continuous across the 7 bar band edge, unlike nearest-band.
  EXPECT_NEAR(s.gains(7.0 - 1e-6, kOpening).kp, s.gains(7.0 + 1e-6, kOpening).kp, 1e-5);
  const GainSchedule n(paper000_table3(ScheduleLookup::NearestBand));
  EXPECT_GT(std::fabs(n.gains(7.0 - 1e-6, kOpening).kp - n.gains(7.0 + 1e-6, kOpening).kp), 3.0);
}

TEST(GainSchedule, ValidationNamesTheOffendingRow) {
  auto p = paper000_table3();
  p.closing[1].p_from_bar = 15.0;  // 15–6 overlaps 14–7
  EXPECT_NE(error_of(p).find("closing[1]"), std::string::npos) << error_of(p);

  p = paper000_table3();
  p.opening.push_back({9.0, 8.0, {-4.0, 1.0, 0.0}, {}});  // 9–8 after 7–6: not monotonic
  EXPECT_NE(error_of(p).find("opening[2]"), std::string::npos) << error_of(p);

  p = paper000_table3();
  p.opening[0].p_to_bar = 14.0;  // 14–14: empty
  EXPECT_NE(error_of(p).find("opening[0]: empty band"), std::string::npos) << error_of(p);

  p = paper000_table3();
  p.closing[0].gains.ti_s = std::nan("");
  EXPECT_NE(error_of(p).find("closing[0]: ti_s"), std::string::npos) << error_of(p);

  p = paper000_table3();
  p.opening[1].gains.kp = INFINITY;
  EXPECT_NE(error_of(p).find("opening[1]: kp"), std::string::npos) << error_of(p);

  p = paper000_table3();
  p.closing.clear();
  EXPECT_NE(error_of(p).find("closing: no bands"), std::string::npos) << error_of(p);

  EXPECT_EQ(error_of(paper000_table3()), "");
}
