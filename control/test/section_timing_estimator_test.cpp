// Section valve timing learnt from command → end-position feedback.
#include "spray/control/section_timing_estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

namespace spray::control {
namespace {

constexpr double kDt = 1e-3;

// A boom whose section i takes close_s[i] / open_s[i]; feedback on a 20 ms frame grid.
struct Bench {
  SectionTimingEstimator est;
  double t = 0.0;
  SectionBits cmd = 0xF, fb = 0xF, fb_true = 0xF;
  std::array<double, 4> close_s{}, open_s{}, edge_at{};
  void run(double s) {
    for (int k = 0; k < static_cast<int>(s / kDt + 0.5); ++k) {
      t += kDt;
      for (int i = 0; i < 4; ++i) {
        const bool open = (cmd >> i) & 1U;
        const double T = open ? open_s[static_cast<std::size_t>(i)] : close_s[static_cast<std::size_t>(i)];
        if (t - edge_at[static_cast<std::size_t>(i)] >= T) {
          if (open) fb_true |= SectionBits{1} << i;
          else fb_true &= ~(SectionBits{1} << i);
        }
      }
      if (std::fmod(t + 1e-9, 0.02) < kDt) fb = fb_true;  // a feedback frame
      est.observe(t, cmd, fb);
    }
  }
  void command(SectionBits m) {
    for (int i = 0; i < 4; ++i)
      if (((m ^ cmd) >> i) & 1U) edge_at[static_cast<std::size_t>(i)] = t;
    cmd = m;
  }
};

TEST(SectionTimingEstimator, NotToldStartsFromTheCautiousPrior) {
  SectionTimingEstimator e({.prior_max_s = 2.0}, 4);
  const SectionRampBounds b = e.bounds(0b0100, true);
  EXPECT_DOUBLE_EQ(b.total_lo_s, 0.0);
  EXPECT_DOUBLE_EQ(b.total_hi_s, 2.0);
  SectionTimingEstimator told({.told_total_s = 0.5}, 4);
  EXPECT_DOUBLE_EQ(told.bounds(0b0100, false).total_lo_s, 0.5);
  EXPECT_DOUBLE_EQ(told.bounds(0b0100, false).total_hi_s, 0.5);
}

TEST(SectionTimingEstimator, LearnsEachSectionAndDirectionWithinFiveSwitches) {
  Bench b{SectionTimingEstimator({}, 4)};
  b.close_s = {0.10, 0.42, 0.70, 1.00};
  b.open_s = {0.15, 0.63, 1.05, 1.50};
  b.run(0.5);
  for (int k = 0; k < 5; ++k) {
    b.command(0x0);
    b.run(2.0);
    b.command(0xF);
    b.run(2.0);
  }
  for (int i = 0; i < 4; ++i) {
    for (const bool opening : {false, true}) {
      const ValveTiming& v = b.est.timing(i, opening);
      const double truth = opening ? b.open_s[static_cast<std::size_t>(i)] : b.close_s[static_cast<std::size_t>(i)];
      EXPECT_EQ(v.switches, 5);
      EXPECT_NEAR(v.total_s, truth, std::max(0.1 * truth, 0.02)) << i << opening;
      EXPECT_LE(v.lo(), truth);
      EXPECT_GE(v.hi(), truth);
      EXPECT_LT(v.uncertainty_s, 0.5 * truth + 0.03);  // narrower than the prior's 1 s
    }
  }
  EXPECT_EQ(b.est.overdue(), 0U);
  EXPECT_EQ(b.est.slowed(), 0U);
  EXPECT_EQ(b.est.deadline_short(), 0b1100U);  // closes/opens beyond the 0.75 s deadline
}

TEST(SectionTimingEstimator, ASteadyValvesFastEndNarrowsOnTheFrameGrid) {
  // A 0.153-s valve commanded at varying phases of the 20-ms feedback grid. It reached its end no
  // later than each edge, so no sooner than the latest edge less a frame: less the margin, the
  // range's lower end rises above total - uncertainty, and never above the truth. A valve that
  // keeps slowing (a rate) keeps the symmetric range.
  const auto closings = [](double grow_s) {
    Bench b{SectionTimingEstimator({}, 4)};
    b.close_s = b.open_s = {0.153, 0.153, 0.153, 0.153};
    b.run(0.5);
    for (int k = 0; k < 5; ++k) {
      b.command(0x0);
      b.run(1.0 + 0.007 * k);
      b.command(0xF);
      b.run(1.0);
      for (auto& c : b.close_s) c += grow_s;
    }
    return b.est.timing(0, false);
  };
  const ValveTiming steady = closings(0.0);
  EXPECT_LE(steady.lo(), 0.153);
  EXPECT_GT(steady.lo(), steady.total_s - steady.uncertainty_s + 0.001);
  std::printf("  steady 0.153-s valve: range %.3f-%.3f, lower end %.3f\n", steady.total_s - steady.uncertainty_s,
              steady.hi(), steady.lo());
  const ValveTiming wearing = closings(0.06);
  EXPECT_NE(wearing.rate_per_s, 0.0);
  EXPECT_DOUBLE_EQ(wearing.lo(), wearing.total_s - wearing.uncertainty_s);
}

TEST(SectionTimingEstimator, StuckValveIsOverdueAgainstItsOwnTime) {
  Bench b{SectionTimingEstimator({}, 4)};
  b.close_s = {0.1, 0.1, 0.1, 0.1};
  b.open_s = {0.1, 0.1, 0.1, 0.1};
  b.run(0.1);
  for (int k = 0; k < 3; ++k) {
    b.command(0x0);
    b.run(0.5);
    b.command(0xF);
    b.run(0.5);
  }
  b.close_s[2] = 100.0;  // section 3 jams open
  b.command(0x0);
  b.run(0.2);
  EXPECT_EQ(b.est.overdue(), 0U);
  b.run(0.25);
  EXPECT_EQ(b.est.overdue(), 0b0100U);  // before the configured 0.75 s
}

TEST(SectionTimingEstimator, AValveThatSlowsIsAMaintenanceWarning) {
  Bench b{SectionTimingEstimator({}, 4)};
  b.close_s = {0.4, 0.4, 0.4, 0.4};
  b.open_s = {0.4, 0.4, 0.4, 0.4};
  b.run(0.1);
  for (int k = 0; k < 6; ++k) {
    b.close_s[2] = 0.4 * (1.0 + 0.2 * k);  // section 3 closes slower each time
    b.command(0x0);
    b.run(2.0);
    b.command(0xF);
    b.run(2.0);
  }
  EXPECT_EQ(b.est.slowed(), 0b0100U);
  EXPECT_EQ(b.est.overdue(), 0U);  // slower, yet within its learnt range: not a fault
}

// Wear: a valve slowing with the run time is predicted where it is now, within 10 % after three
// switches; a running mean alone lags it by more than its drift between switches.
TEST(SectionTimingEstimator, AWearingValveIsFollowedByItsRate) {
  Bench b{SectionTimingEstimator({}, 4)};
  b.close_s = {0.5, 0.5, 0.5, 0.5};
  b.open_s = {0.5, 0.5, 0.5, 0.5};
  b.run(0.1);
  const auto truth = [&] { return 0.5 * (1.0 + b.t / 32.0); };  // 2x over 32 s, as the drift row
  for (int k = 0; k < 3; ++k) {
    b.close_s[1] = truth();
    b.command(0b1101);
    b.run(2.0);
    b.command(0xF);
    b.run(5.0);
  }
  const ValveTiming& v = b.est.timing(1, false);
  ASSERT_EQ(v.switches, 3);
  EXPECT_GT(v.rate_per_s, 0.0);
  EXPECT_NEAR(v.total_s, truth(), 0.1 * truth());
  EXPECT_LE(v.total_s - v.uncertainty_s, truth());
  EXPECT_GE(v.total_s + v.uncertainty_s, truth());
  // Steady valves on the frame grid show no wear.
  EXPECT_EQ(b.est.timing(0, false).rate_per_s, 0.0);
  EXPECT_EQ(b.est.timing(1, true).rate_per_s, 0.0);
}

TEST(SectionTimingEstimator, ToldPerSectionStartsEachValveFromItsOwnTime) {
  SectionTimingParams p{.told_total_s = 0.0};  // the single figure, overridden per valve
  p.told_close_s[1] = 0.4;
  p.told_open_s[1] = 0.6;
  SectionTimingEstimator e(p, 4);
  EXPECT_DOUBLE_EQ(e.bounds(0b0010, false).total_lo_s, 0.4);
  EXPECT_DOUBLE_EQ(e.bounds(0b0010, false).total_hi_s, 0.4);
  EXPECT_DOUBLE_EQ(e.bounds(0b0010, true).total_hi_s, 0.6);
  EXPECT_DOUBLE_EQ(e.bounds(0b0001, true).total_hi_s, 0.0);  // section 1: the single figure
  // Measured as told: still planned as told.
  Bench b{SectionTimingEstimator(p, 4)};
  b.close_s = {0.0, 0.4, 0.0, 0.0};
  b.open_s = {0.0, 0.6, 0.0, 0.0};
  b.run(0.1);
  for (int k = 0; k < 3; ++k) {
    b.command(0b1101);
    b.run(1.0);
    b.command(0xF);
    b.run(1.0);
  }
  EXPECT_EQ(b.est.timing(1, false).switches, 3);
  EXPECT_TRUE(b.est.timing(1, false).confirms_told);
  EXPECT_DOUBLE_EQ(b.est.bounds(0b0010, true).total_hi_s, 0.6);
}

TEST(SectionTimingEstimator, ToldDeadTimePerSectionAndDirectionIsEachValvesOwnWindow) {
  SectionTimingParams p;  // nothing else told: the valves not told keep the window [0, dead_max_s]
  p.told_close_dead_s[0] = 0.03;
  p.told_open_dead_s[0] = 0.07;
  p.told_close_dead_s[2] = 0.12;
  p.told_open_dead_s[2] = 0.02;
  const SectionTimingEstimator e(p, 4);
  EXPECT_DOUBLE_EQ(e.dead_lo_s(0, false), 0.03);
  EXPECT_DOUBLE_EQ(e.dead_hi_s(0, false), 0.03);
  EXPECT_DOUBLE_EQ(e.dead_lo_s(0, true), 0.07);
  EXPECT_DOUBLE_EQ(e.dead_hi_s(0, true), 0.07);
  EXPECT_DOUBLE_EQ(e.dead_lo_s(2, false), 0.12);
  EXPECT_DOUBLE_EQ(e.dead_hi_s(2, true), 0.02);
  EXPECT_DOUBLE_EQ(e.timing(2, false).dead_s, 0.12);
  EXPECT_DOUBLE_EQ(e.dead_lo_s(1, false), 0.0);  // not told: its window
  EXPECT_DOUBLE_EQ(e.dead_hi_s(1, false), p.dead_max_s);
  // The one figure for every valve, the arrays winning where given; a told switching time adds
  // each valve's own dead time.
  p.told_dead_s = 0.05;
  p.told_total_s = 0.3;
  const SectionTimingEstimator f(p, 4);
  EXPECT_DOUBLE_EQ(f.dead_hi_s(0, true), 0.07);
  EXPECT_DOUBLE_EQ(f.dead_lo_s(1, true), 0.05);
  EXPECT_DOUBLE_EQ(f.dead_hi_s(1, false), 0.05);
  EXPECT_DOUBLE_EQ(f.timing(2, false).total_s, 0.42);
  EXPECT_DOUBLE_EQ(f.timing(1, false).total_s, 0.35);
  p.told_open_dead_s[3] = 6.0;
  EXPECT_THROW(SectionTimingEstimator(p, 4), std::invalid_argument);
}

TEST(SectionTimingEstimator, RejectsBadParameters) {
  EXPECT_THROW(SectionTimingEstimator({.prior_max_s = 0.0}, 4), std::invalid_argument);
  EXPECT_THROW(SectionTimingEstimator({.blend = 0.0}, 4), std::invalid_argument);
  EXPECT_THROW(SectionTimingEstimator({}, 0), std::invalid_argument);
}

// A change's ramp as the pressure shows it: the share of its nozzles moved, `dead` after the
// command over `T`, with noise; the return valve's delay uncertainty moves the early / late views
// `bias` either way.
struct OnsetBench {
  SectionTimingEstimator est{SectionTimingParams{.dead_max_s = 0.1, .margin_s = 0.01}, 4};
  double t = 0.0;
  SectionBits cmd = 0xF;
  std::mt19937 rng{7};
  void change(SectionBits to, double dead, double T, double noise, double bias = 0.0, bool ramp = true) {
    const SectionBits from = cmd;
    cmd = to;
    std::normal_distribution<double> n(0.0, noise);
    const auto share = [&](double s) { return ramp ? std::clamp((s - dead) / T, 0.0, 1.0) : 0.0; };
    for (int k = 0; k < 1500; ++k) {
      const double since = k * kDt;
      // The end-position feedback at the end of the ramp (20-ms frames are not the point here).
      est.observe(t + since, cmd, since >= dead + T ? to : from);
      if (k > 0 && since < dead + T) {
        const double e = n(rng);
        est.pressure_onset(since, share(since + bias) + e, share(since - bias) + e);
      }
    }
    t += 1.5;
  }
  // The mask's valves close (ramp T) and reopen (1.5 T), three times, all after `dead`.
  void close_and_reopen_three_times(SectionBits closed, double dead, double T, double noise, double bias = 0.0) {
    for (int k = 0; k < 3; ++k) {
      change(closed, dead, T, noise, bias);
      change(0b1111, dead, 1.5 * T, noise, bias);
    }
  }
};

TEST(SectionTimingEstimator, LearnsTheDeadTimeFromThePressuresOnset) {
  OnsetBench b;
  b.est.observe(0.0, b.cmd, b.cmd);
  // Unlearnt: the plan's window is [0, dead_max_s].
  EXPECT_DOUBLE_EQ(b.est.dead_lo_s(1, false), 0.0);
  EXPECT_DOUBLE_EQ(b.est.dead_hi_s(1, false), 0.1);
  b.close_and_reopen_three_times(0b1101, 0.05, 0.5, 0.01);  // section 2 closes alone
  for (const bool opening : {false, true}) {
    const ValveTiming& v = b.est.timing(1, opening);
    EXPECT_EQ(v.dead_switches, 3);
    EXPECT_NEAR(v.dead_s, 0.05, 0.01) << opening;
    // Narrowed to the estimate ± its uncertainty, still around the truth.
    EXPECT_LE(b.est.dead_lo_s(1, opening), 0.05);
    EXPECT_GE(b.est.dead_hi_s(1, opening), 0.05);
    EXPECT_GT(b.est.dead_lo_s(1, opening), 0.025);
    EXPECT_LT(b.est.dead_hi_s(1, opening), 0.075);
  }
  EXPECT_NEAR(b.est.half_travel_s(1, false), 0.05 + 0.5 * (b.est.timing(1, false).total_s - 0.05), 0.011);
  // The plans' bounds take it: a closing change no longer assumes no dead time.
  EXPECT_GT(b.est.bounds(0b0010, false).dead_lo_s, 0.025);
  // The other sections never moved: unlearnt.
  EXPECT_DOUBLE_EQ(b.est.dead_lo_s(0, false), 0.0);
}

TEST(SectionTimingEstimator, TheReturnValvesDelayUncertaintyWidensTheDeadTimeWindow) {
  OnsetBench b;
  b.est.observe(0.0, b.cmd, b.cmd);
  b.close_and_reopen_three_times(0b1101, 0.05, 0.5, 0.005, 0.03);
  EXPECT_NEAR(b.est.timing(1, false).dead_s, 0.05, 0.01);
  EXPECT_NEAR(b.est.dead_lo_s(1, false), 0.05 - 0.03 - 0.01, 0.01);
  EXPECT_NEAR(b.est.dead_hi_s(1, false), 0.05 + 0.03 + 0.01, 0.01);
}

TEST(SectionTimingEstimator, NoOnsetOrNoiseAloneGivesNoDeadTime) {
  OnsetBench b;
  b.est.observe(0.0, b.cmd, b.cmd);
  // The pressure shows nothing moving (a held return valve and no ramp in it), or only noise.
  for (int k = 0; k < 3; ++k) {
    b.change(0b1101, 0.05, 0.5, 0.0, 0.0, false);
    b.change(0b1111, 0.05, 0.5, 0.05, 0.0, false);
  }
  // A ramp buried in noise: the fit's residual drops it.
  for (int k = 0; k < 3; ++k) b.change(k % 2 == 0 ? 0b1101 : 0b1111, 0.05, 0.5, 0.2);
  for (const bool opening : {false, true}) {
    EXPECT_EQ(b.est.timing(1, opening).dead_switches, 0);
    EXPECT_DOUBLE_EQ(b.est.dead_lo_s(1, opening), 0.0);
  }
}

TEST(SectionTimingEstimator, SeveralValvesInOneChangeKeepTheDeadTimesUpperEnd) {
  // The pressure shows the earliest of several valves: a lower bound for each, not an upper one.
  OnsetBench b;
  b.est.observe(0.0, b.cmd, b.cmd);
  b.close_and_reopen_three_times(0b1001, 0.05, 0.5, 0.01);
  EXPECT_EQ(b.est.timing(2, false).dead_switches, 3);
  EXPECT_GT(b.est.dead_lo_s(2, false), 0.025);
  EXPECT_DOUBLE_EQ(b.est.dead_hi_s(2, true), 0.1);
}

}  // namespace
}  // namespace spray::control
