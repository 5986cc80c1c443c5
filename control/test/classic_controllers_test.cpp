#include "spray/control/classic_controllers.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>

#include "spray/alloc/heap_allocation_counter.hpp"
#include "spray/control/actuator_shaping.hpp"

using namespace spray::control;

namespace {
constexpr double kDt = 0.001;

// Rig A-like: integrating valve, 0.15 s transport delay, ~0.93 bar/(V·s) near 3–5 bar.
struct IntegratingPlant {
  std::deque<double> delay = std::deque<double>(150, 0.0);
  double p = 2.0;
  double step(double u_v) {
    delay.push_back(u_v);
    const double u = delay.front();
    delay.pop_front();
    p += 0.93 * u * kDt;
    return p;
  }
};

// Rig B-like: 000 Table 2 opening branch (aperture % → bar), FOPDT τ = 2 s, t_r = 0.5 s.
struct RigBPlant {
  static constexpr std::array<double, 11> kMap{15.5, 15.5, 15.374, 14.607, 12.94, 10.499, 8.177, 6.959, 6.4795, 6.224, 6.1185};
  std::deque<double> delay = std::deque<double>(500, 50.0);
  double p = 10.499;
  static double static_pressure(double a) {
    const double x = std::fmin(std::fmax(a, 0.0), 100.0) / 10.0;
    const auto i = static_cast<std::size_t>(std::fmin(std::floor(x), 9.0));
    return kMap[i] + (x - static_cast<double>(i)) * (kMap[i + 1] - kMap[i]);
  }
  double step(double aperture) {
    delay.push_back(aperture);
    const double a = delay.front();
    delay.pop_front();
    p += (1.0 - std::exp(-kDt / 2.0)) * (static_pressure(a) - p);
    return p;
  }
};
}  // namespace

TEST(ClassicControllers, NamesAndOutputKinds) {
  EXPECT_EQ(PiController(PiControllerParams{}).name(), "pi");
  EXPECT_EQ(PidController(PidControllerParams{}).name(), "pid");
  EXPECT_EQ(SplitPiController(SplitPiControllerParams{}).name(), "pi-split");
  EXPECT_EQ(GainScheduledController(GainScheduledControllerParams{}).name(), "gain-scheduled");
  EXPECT_EQ(PiController(PiControllerParams{}).output_kind(), OutputKind::MotorVoltage);
  EXPECT_EQ(GainScheduledController(GainScheduledControllerParams{}).output_kind(), OutputKind::AperturePercent);
  PiControllerParams p;
  p.output_kind = OutputKind::AperturePercent;
  EXPECT_EQ(PiController(p).output_kind(), OutputKind::AperturePercent);
}

TEST(ClassicControllers, PiOnRigAStepsAndReportsGains) {
  PiController pi(PiControllerParams{});  // MotorVoltage, Kp 4 V/bar, Ti 2 s
  IntegratingPlant plant;
  pi.reset(0.0);
  ControlOutput out;
  double max_p = 0.0;
  for (int k = 0; k < 10000; ++k) {
    out = pi.step({.dt_s = kDt, .p_set_bar = 4.0, .p_bar = plant.p, .p_raw_bar = plant.p});
    plant.step(out.u);
    max_p = std::fmax(max_p, plant.p);
  }
  EXPECT_NEAR(plant.p, 4.0, 0.02);
  EXPECT_LT(max_p, 4.0 + 0.3 * 2.0);  // overshoot < 30 % of the 2 bar step
  EXPECT_DOUBLE_EQ(out.diag.kp, 4.0);
  EXPECT_DOUBLE_EQ(out.diag.ti_s, 2.0);
  EXPECT_TRUE(std::isnan(out.diag.observer_x_deg));  // not this law's
}

TEST(ClassicControllers, PidAndPiAreAllocationFree) {
  PiController pi(PiControllerParams{});
  PidController pid(PidControllerParams{});
  SplitPiController split(SplitPiControllerParams{});
  GainScheduledController gs(GainScheduledControllerParams{.schedule = paper000_table3(ScheduleLookup::Interpolated)});
  std::array<PressureController*, 4> laws{&pi, &pid, &split, &gs};
  for (auto* law : laws) law->reset(50.0);
  using spray::alloc::HeapAllocationCounter;
  ASSERT_TRUE(HeapAllocationCounter::hooks_linked());
  HeapAllocationCounter::track_this_thread();
  const uint64_t before = HeapAllocationCounter::this_thread_allocations();
  double sink = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const ControlInput in{.dt_s = kDt, .p_set_bar = 6.0 + 8.0 * ((k / 1000) % 2), .p_bar = 6.0 + 0.001 * (k % 1500)};
    for (auto* law : laws) sink += law->step(in).u;
  }
  const uint64_t during = HeapAllocationCounter::this_thread_allocations() - before;
  HeapAllocationCounter::untrack_this_thread();
  EXPECT_EQ(during, 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(ClassicControllers, ResetIsBumplessForEveryLaw) {
  PiController pi(PiControllerParams{});
  PidController pid(PidControllerParams{});
  SplitPiController split(SplitPiControllerParams{});
  GainScheduledController gs(GainScheduledControllerParams{});
  for (PressureController* law : std::array<PressureController*, 4>{&pi, &pid, &split, &gs}) {
    const bool aperture = law->output_kind() == OutputKind::AperturePercent;
    const double u0 = aperture ? 37.0 : 3.5;
    law->reset(u0);
    EXPECT_NEAR(law->step({.dt_s = kDt, .p_set_bar = 9.0, .p_bar = 8.0}).u, u0, 1e-12) << law->name();
  }
}

TEST(ClassicControllers, GainScheduleChangeAtBandEdgeIsBumpless) {
  // Nearest band: the closing Kp jumps from −8 to −3.3 %/bar when the set point crosses 7 bar.
  GainScheduledController gs(GainScheduledControllerParams{.schedule = paper000_table3(ScheduleLookup::NearestBand)});
  gs.reset(60.0);
  ControlOutput out;
  double prev = 60.0, max_jump = 0.0;
  for (int k = 0; k < 400; ++k) {
    const double p_set = 6.8 + 0.001 * k;  // ramp 6.8 → 7.2 bar, measured pressure 6.5 constant
    out = gs.step({.dt_s = kDt, .p_set_bar = p_set, .p_bar = 6.5});
    if (k == 0) {
      EXPECT_DOUBLE_EQ(out.diag.kp, -8.0);
    }
    max_jump = std::fmax(max_jump, std::fabs(out.u - prev));
    prev = out.u;
  }
  EXPECT_DOUBLE_EQ(out.diag.kp, -3.3);
  EXPECT_DOUBLE_EQ(out.diag.ti_s, 1.0);
  EXPECT_EQ(out.diag.direction, kClosing);  // pressure too low → close (Rig B)
  EXPECT_LT(max_jump, 0.05);  // without bumpless retune: 4.7 %/bar × 0.5 bar = a 2.35 % bump
}

TEST(ClassicControllers, GainScheduledOnRigBWithTimeProportioning) {
  // 000 Results: gain scheduling with the 1 % / 0.2 s output resolution; the shaper's aperture
  // estimate is fed back (000: feed the real valve opening to the controller).
  GainScheduledControllerParams params;
  params.track_applied_command = true;
  GainScheduledController gs(params);
  TimeProportioningShaper shaper({.initial_aperture_pct = 50.0});
  RigBPlant plant;
  gs.reset(50.0);
  std::printf("  set point [bar]  mean |e|/p_set over last 2 s [%%]\n");
  for (double p_set : {7.0, 12.0, 9.0, 14.0, 7.0}) {
    double err_sum = 0.0;
    int n = 0;
    for (int k = 0; k < 15000; ++k) {
      const ControlOutput out =
          gs.step({.dt_s = kDt, .p_set_bar = p_set, .p_bar = plant.p, .u_applied_prev = shaper.aperture_estimate_pct()});
      const auto drive = shaper.shape(out.u, kDt);
      plant.step(drive.aperture_estimate_pct);
      if (k >= 13000) {
        err_sum += std::fabs(plant.p - p_set) / p_set;
        ++n;
      }
    }
    const double sse_pct = 100.0 * err_sum / n;
    std::printf("  %15.1f  %6.2f\n", p_set, sse_pct);
    EXPECT_LT(sse_pct, 5.0) << p_set;  // 000 Discussion: < 5 % acceptable; resolution forbids 0
  }
}

TEST(ClassicControllers, InvalidParamsThrow) {
  PiControllerParams pi;
  pi.u_min = 10.0;
  pi.u_max = 0.0;
  EXPECT_THROW(PiController{pi}, std::invalid_argument);
  GainScheduledControllerParams gs;
  gs.schedule.closing[0].gains.kp = +3.0;
  EXPECT_THROW(GainScheduledController{gs}, std::invalid_argument);
  SplitPiControllerParams sp;
  sp.split.ramp_time_s = -1.0;
  EXPECT_THROW(SplitPiController{sp}, std::invalid_argument);
}
