#include "spray/control/pressure_filters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

using namespace spray::control;

namespace {
constexpr double kFs = 1000.0;

// Amplitude of the steady-state response to a unit sine at f_hz, from samples (RMS·√2 over
// whole periods after the transient has died out).
template <typename Filter>
double measured_gain(Filter f, double f_hz, double fs_hz = kFs) {
  const int settle = static_cast<int>(3.0 * fs_hz);
  const int n = static_cast<int>(2.0 * fs_hz);  // 2 s: whole periods for every tested f
  double sum_sq = 0.0;
  for (int k = 0; k < settle + n; ++k) {
    const double y = f.step(std::sin(2.0 * std::numbers::pi * f_hz * k / fs_hz));
    if (k >= settle) sum_sq += y * y;
  }
  return std::sqrt(2.0 * sum_sq / n);
}
double db(double g) { return 20.0 * std::log10(std::fmax(g, 1e-15)); }
}  // namespace

TEST(PressureFilters, NotchAt23HzResponse) {
  const Biquad notch = design_notch(23.0, 2.0, kFs);
  std::printf("  notch 23 Hz, Q 2 @ 1 kHz\n  f [Hz]   |H| coeff [dB]   |H| sine [dB]\n");
  for (double f : {1.0, 5.0, 10.0, 18.0, 23.0, 28.0, 46.0, 100.0}) {
    const double g_coeff = notch.magnitude_at(f);
    const double g_sine = measured_gain(notch, f);
    std::printf("  %6.1f   %14.2f   %13.2f\n", f, db(g_coeff), db(g_sine));
    if (f != 23.0) {
      EXPECT_NEAR(g_sine, g_coeff, 0.01) << f << " Hz";
    }
  }
  EXPECT_LE(notch.magnitude_db_at(23.0), -30.0);
  EXPECT_LE(db(measured_gain(notch, 23.0)), -30.0);
  EXPECT_GT(notch.magnitude_db_at(5.0), -1.0);
  EXPECT_GT(db(measured_gain(notch, 5.0)), -1.0);
  EXPECT_NEAR(notch.magnitude_at(0.0), 1.0, 1e-12);
}

TEST(PressureFilters, LowPassResponses) {
  const Biquad lp1 = design_lowpass_first_order(8.0, kFs);
  const Biquad lp2 = design_lowpass_butterworth2(8.0, kFs);
  std::printf("  low-pass 8 Hz @ 1 kHz\n  f [Hz]   1st coeff/sine [dB]   2nd coeff/sine [dB]\n");
  for (double f : {1.0, 4.0, 8.0, 23.0, 46.0, 200.0}) {
    const double m1 = measured_gain(lp1, f), m2 = measured_gain(lp2, f);
    std::printf("  %6.1f   %8.2f / %8.2f   %8.2f / %8.2f\n", f, lp1.magnitude_db_at(f), db(m1),
                lp2.magnitude_db_at(f), db(m2));
    EXPECT_NEAR(m1, lp1.magnitude_at(f), 0.005) << f;
    EXPECT_NEAR(m2, lp2.magnitude_at(f), 0.005) << f;
  }
  // Prewarped: exactly −3 dB at the cut-off for both.
  EXPECT_NEAR(lp1.magnitude_db_at(8.0), -3.0103, 1e-3);
  EXPECT_NEAR(lp2.magnitude_db_at(8.0), -3.0103, 1e-3);
  EXPECT_NEAR(lp2.magnitude_at(0.0), 1.0, 1e-12);
  // The justification for the 2nd order: twice the attenuation (dB) at the pump ripple.
  EXPECT_LT(lp2.magnitude_db_at(23.0), 1.8 * lp1.magnitude_db_at(23.0));
}

TEST(PressureFilters, ChainRemovesPumpRipple) {
  PressureFilterChain chain(PressureFilterParams{});  // 23+46 Hz notches, 8 Hz Butterworth
  EXPECT_EQ(chain.notch_count(), 2u);
  EXPECT_LE(chain.magnitude_db_at(23.0), -30.0);
  EXPECT_LE(chain.magnitude_db_at(46.0), -30.0);
  EXPECT_GT(chain.magnitude_db_at(0.5), -0.5);  // loop band almost untouched
  // 3 bar + rigs.md ripple (0.3 bar at 23 Hz, 0.1 bar at 46 Hz).
  chain.reset(3.0);
  double max_dev = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const double t = k / kFs;
    const double p = 3.0 + 0.3 * std::sin(2 * std::numbers::pi * 23 * t) + 0.1 * std::sin(2 * std::numbers::pi * 46 * t);
    const double y = chain.step(p);
    if (k > 1000) max_dev = std::fmax(max_dev, std::fabs(y - 3.0));
  }
  EXPECT_LT(max_dev, 0.01);
}

TEST(PressureFilters, ResetGivesNoTransientAndNaNIsHeld) {
  PressureFilterChain chain(PressureFilterParams{});
  chain.reset(4.0);
  EXPECT_NEAR(chain.step(4.0), 4.0, 1e-12);
  EXPECT_NEAR(chain.step(std::nan("")), 4.0, 1e-12);
  EXPECT_NEAR(chain.step(4.0), 4.0, 1e-12);
  PressureFilterChain passthrough({.notch_hz = 0.0, .lowpass_hz = 0.0});
  EXPECT_DOUBLE_EQ(passthrough.step(2.5), 2.5);
  EXPECT_DOUBLE_EQ(passthrough.step(std::nan("")), 2.5);
}

TEST(PressureFilters, InvalidDesignsThrow) {
  EXPECT_THROW(design_notch(600.0, 2.0, kFs), std::invalid_argument);  // above Nyquist
  EXPECT_THROW(design_notch(23.0, 0.0, kFs), std::invalid_argument);
  EXPECT_THROW(design_lowpass_butterworth2(-1.0, kFs), std::invalid_argument);
  EXPECT_THROW(PressureFilterChain({.notch_harmonics = 9}), std::invalid_argument);
}
