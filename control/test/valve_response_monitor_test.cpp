#include "spray/control/valve_response_monitor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "spray/alloc/heap_allocation_counter.hpp"
#include "spray/control/delay_line.hpp"
#include "spray/control/valve_map.hpp"

namespace spray::control {
namespace {

constexpr double kDt = 1e-3;

// Rig A's valve as 002 models it: ẋ = K_m·f_d(u) (eq. 1–2) between mechanical stops, the pressure
// seen h later through the map (eq. 1), and a check valve that holds it at 7 bar.
struct Valve {
  double k_m = 1.71, c0 = 2.72, c1 = 3.0;
  double h_up = 0.1, h_down = 0.2;
  double x_min = 60.0, x_max = 90.0, check_valve_bar = 7.0;
  double response = 1.0;  // fraction of the motion that reaches the valve (0: jammed)
  double x = 69.6;        // ≈ 3 bar
  ValveMap map{};
  DelayLine history{kDt, 0.5};
  double h = 0.1;
  bool started = false;

  double pressure(double u) {
    if (!started) {
      history.reset(x);
      started = true;
    }
    const double fd = std::fabs(u) < c1 ? 0.0 : u - std::copysign(c0, u);
    if (fd > 0) h = h_up;
    if (fd < 0) h = h_down;
    x = std::clamp(x + response * k_m * fd * kDt, x_min, x_max);
    history.push(x);
    return std::min(map.pressure_bar(history.at(h)), check_valve_bar);
  }
};

struct Tally {
  int not_responding = 0, not_judged = 0, ok = 0;
  int longest_not_responding = 0;  // cycles in a row
  int first_not_responding = -1;   // cycle
};

// Drives `valve` with u(k) for n cycles and counts what the monitor says.
template <class U>
Tally drive(ValveResponseMonitor& m, Valve& valve, int n, U u_of_k, double nozzles = 12) {
  Tally r;
  int streak = 0;
  for (int k = 0; k < n; ++k) {
    const double u = u_of_k(k);
    const double p = valve.pressure(u);
    const ValveResponse v = m.step(u, p, nozzles).response;
    if (v == ValveResponse::NotResponding) {
      ++r.not_responding;
      if (r.first_not_responding < 0) r.first_not_responding = k;
      r.longest_not_responding = std::max(r.longest_not_responding, ++streak);
    } else {
      streak = 0;
      (v == ValveResponse::Ok ? r.ok : r.not_judged)++;
    }
  }
  return r;
}

ValveResponseMonitorParams params() { return {}; }

TEST(ValveResponseMonitor, GuaranteedTravelIsTheDeadZoneModelWithTheMargin) {
  const ValveResponseMonitor m(params(), kDt);
  // c1·1.2 = 3.6 V: below it the command may not move the valve at all.
  EXPECT_EQ(m.guaranteed_travel_deg(3.5, 1.0), 0.0);
  EXPECT_EQ(m.guaranteed_travel_deg(-3.5, 1.0), 0.0);
  // 12 V: 0.8·1.71·(12 − 1.2·2.72) = 12.0 °/s, against 15.9 °/s nominal.
  EXPECT_NEAR(m.guaranteed_travel_deg(12.0, 1.0), 0.8 * 1.71 * (12.0 - 3.264), 1e-12);
  EXPECT_NEAR(m.guaranteed_travel_deg(-12.0, 0.5), -0.5 * 0.8 * 1.71 * (12.0 - 3.264), 1e-12);
  EXPECT_EQ(m.guaranteed_travel_deg(std::nan(""), 1.0), 0.0);
}

TEST(ValveResponseMonitor, AJammedValveDrivenAtFullVoltageIsNotResponding) {
  ValveResponseMonitor m(params(), kDt);
  Valve v;
  v.response = 0.0;
  const Tally r = drive(m, v, 3000, [](int k) { return k >= 500 ? 12.0 : 0.0; });
  ASSERT_GE(r.first_not_responding, 0);
  // d (0.3 s) for the first commands to count, then 2° at 12 °/s guaranteed.
  EXPECT_LE(r.first_not_responding - 500, 300 + 200);
  EXPECT_EQ(r.longest_not_responding, 3000 - r.first_not_responding);  // and it stays so
}

TEST(ValveResponseMonitor, AJammedValveThatIsNotDrivenIsNotJudgedAFault) {
  ValveResponseMonitor m(params(), kDt);
  Valve v;
  v.response = 0.0;
  // Resting, and commands inside the (widened) dead zone: nothing the valve must have done.
  const Tally r = drive(m, v, 5000, [](int k) { return k % 2000 < 1000 ? 0.0 : 3.5; });
  EXPECT_EQ(r.not_responding, 0);
  EXPECT_EQ(r.not_judged, 0);
}

TEST(ValveResponseMonitor, AValveThatMovesIsNeverFlagged) {
  ValveResponseMonitor m(params(), kDt);
  Valve v;
  // Moves up and down between 2 and 5 bar at several voltages, with reversals and rests.
  const Tally r = drive(m, v, 20000, [&](int k) {
    const int phase = (k / 700) % 6;
    static constexpr double volts[] = {12.0, 0.0, -8.0, 5.0, -12.0, 0.0};
    const double u = volts[phase];
    if (u > 0 && v.map.pressure_bar(v.x) > 5.0) return 0.0;
    if (u < 0 && v.map.pressure_bar(v.x) < 2.0) return 0.0;
    return u;
  });
  EXPECT_EQ(r.not_responding, 0);
}

TEST(ValveResponseMonitor, AValveOffItsIdentifiedModelWithinTheMarginIsNeverFlagged) {
  // The robustness corners of tools/reports/robustness.py: delays +25 %, dead zone +15 %,
  // K_m −15 % (the slowest valve the model margin still covers).
  ValveResponseMonitor m(params(), kDt);
  Valve v;
  v.h_up = 0.125;
  v.h_down = 0.25;
  v.c0 *= 1.15;
  v.c1 *= 1.15;
  v.k_m *= 0.85;
  const Tally r = drive(m, v, 20000, [&](int k) {
    const double p = v.map.pressure_bar(v.x);
    switch ((k / 400) % 4) {
      case 0: return p < 5.5 ? 12.0 : 0.0;   // short full-voltage moves
      case 1: return p > 1.5 ? -4.2 : 0.0;   // just above the widened dead zone
      case 2: return p < 5.5 ? 4.2 : 0.0;
      default: return p > 1.5 ? -12.0 : 0.0;
    }
  });
  EXPECT_EQ(r.not_responding, 0);
}

// A slipping coupling: part of the travel still reaches the valve.
TEST(ValveResponseMonitor, AValveThatMovesHalfAsFarIsNotFlagged) {
  Valve half;
  half.response = 0.5;
  ValveResponseMonitor m(params(), kDt);
  EXPECT_EQ(drive(m, half, 1200, [](int) { return 12.0; }).not_responding, 0);
}

TEST(ValveResponseMonitor, AValveThatMovesATenthAsFarIsFlagged) {
  Valve tenth;
  tenth.response = 0.1;  // below min_response_frac (25 %)
  ValveResponseMonitor m(params(), kDt);
  EXPECT_GT(drive(m, tenth, 1200, [](int) { return 12.0; }).not_responding, 0);
}

TEST(ValveResponseMonitor, AValveDrivenIntoItsLowerStopIsNotAStuckValve) {
  // Driven down past the zero-pressure angle (65.4°) to the 60° stop and held there: the
  // pressure stays 0, the map cannot tell the angle, nothing is counted.
  ValveResponseMonitor m(params(), kDt);
  Valve v;
  const Tally r = drive(m, v, 6000, [](int) { return -12.0; });
  EXPECT_EQ(v.x, v.x_min);
  EXPECT_EQ(r.not_responding, 0);
  EXPECT_GT(r.not_judged, 4000);
  // ... and back up from the stop: the first degrees give no pressure either.
  const Tally up = drive(m, v, 3000, [](int) { return 6.0; });
  EXPECT_EQ(up.not_responding, 0);
}

TEST(ValveResponseMonitor, AValveDrivenAgainstTheCheckValveIsNotAStuckValve) {
  // Driven up until the check valve holds the pressure at 7 bar, then on into the 90° stop.
  ValveResponseMonitor m(params(), kDt);
  Valve v;
  const Tally r = drive(m, v, 6000, [](int) { return 12.0; });
  EXPECT_EQ(v.x, v.x_max);
  EXPECT_EQ(r.not_responding, 0);
}

TEST(ValveResponseMonitor, AJammedValveIsFoundAfterTheWindowsRestart) {
  ValveResponseMonitor m(params(), kDt);
  Valve v;
  v.response = 0.0;
  // A section change (nozzle count 12 → 9) restarts the windows and holds off for hold_off_s.
  auto u = [](int) { return 12.0; };
  Tally r = drive(m, v, 200, u, 12);
  EXPECT_EQ(r.not_responding, 0);
  r = drive(m, v, 300, u, 9);
  EXPECT_EQ(r.not_judged, 300);  // hold-off
  r = drive(m, v, 1000, u, 9);
  EXPECT_GT(r.not_responding, 0);
  // A pressure frame that is not good restarts them too.
  EXPECT_EQ(m.step(12.0, std::nan(""), 9).response, ValveResponse::NotJudged);
  EXPECT_EQ(m.step(12.0, v.pressure(12.0), 9).response, ValveResponse::Ok);
}

TEST(ValveResponseMonitor, ReportsTheTravelItCompared) {
  ValveResponseMonitor m(params(), kDt);
  Valve v;
  drive(m, v, 1500, [](int) { return 6.0; });
  const ValveResponseStatus& s = m.status();
  // Over the last second the valve moved ≈ 1.71·(6 − 2.72) = 5.6°; the commands of the
  // delayed window guarantee 0.8·1.71·(6 − 3.264) = 3.7°.
  EXPECT_NEAR(s.commanded_deg, 3.74, 0.05);
  EXPECT_NEAR(s.measured_deg, 5.61, 0.1);
  EXPECT_EQ(s.response, ValveResponse::Ok);
}

TEST(ValveResponseMonitor, StepDoesNotAllocate) {
  using spray::alloc::HeapAllocationCounter;
  ASSERT_TRUE(HeapAllocationCounter::hooks_linked());
  ValveResponseMonitor m(params(), kDt);
  Valve v;
  v.pressure(0.0);  // the test valve's history is set up outside the count
  HeapAllocationCounter::track_this_thread();
  const uint64_t before = HeapAllocationCounter::this_thread_allocations();
  for (int k = 0; k < 5000; ++k) m.step(k % 1000 < 500 ? 12.0 : -12.0, 3.0 + 1e-3 * (k % 7), 12 - (k / 2000));
  const uint64_t during = HeapAllocationCounter::this_thread_allocations() - before;
  HeapAllocationCounter::untrack_this_thread();
  EXPECT_EQ(during, 0u);
}

TEST(ValveResponseMonitor, RejectsBadParameters) {
  const auto bad = [](auto edit) {
    ValveResponseMonitorParams p;
    edit(p);
    EXPECT_THROW(ValveResponseMonitor(p, kDt), std::invalid_argument);
  };
  bad([](auto& p) { p.k_m_deg_per_vs = 0; });
  bad([](auto& p) { p.c1_v = 1.0; });
  bad([](auto& p) { p.model_margin_frac = 1.0; });
  bad([](auto& p) { p.window_s = 0; });
  bad([](auto& p) { p.response_delay_min_s = p.response_delay_s + 0.01; });
  bad([](auto& p) { p.min_travel_deg = 0; });
  bad([](auto& p) { p.min_response_frac = -0.1; });
  bad([](auto& p) { p.max_bar = p.min_bar; });
  bad([](auto& p) { p.map.beta_sqrtpa = 1.0; });
  EXPECT_THROW(ValveResponseMonitor(ValveResponseMonitorParams{}, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace spray::control
