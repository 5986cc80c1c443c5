#pragma once
// Synthetic experiment records for the analysis tests: the models of rigs.md written out again
// here (not the simulator's code), with the pump ripple and sensor noise, sampled at 1 kHz.
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "spray/control/pressure_filters.hpp"
#include "spray/control/valve_map.hpp"
#include "spray/tune/record.hpp"

namespace spray::tune::test {

inline control::PressureFilterParams rig_a_filters() {
  control::PressureFilterParams f;
  f.sample_rate_hz = 1000.0;
  f.notch_hz = 23.0;
  f.notch_harmonics = 2;
  f.lowpass_hz = 8.0;
  return f;
}

// Rig A: ẋ = K_m f_d(u) (002 eq. 1-2), p = map(x(t − h)), h by the last motion's direction.
struct SynthRigA {
  double k_m = 1.71, c0 = 2.72, c1 = 3.0, h_up = 0.1, h_down = 0.2;
  double x0_deg = 71.9;  // ≈ 3.5 bar
  double ripple_bar = 0.3, ripple2_bar = 0.1, sigma_bar = 0.05;
  unsigned seed = 7;
  double dt = 1e-3;

  // u(t) for t in [0, t_total); t_cmd/t_end mark the segment.
  Segment run(const std::function<double(double)>& u_of_t, double t_total, double t_cmd, double t_end, int dir,
              const std::string& kind, double amplitude) const {
    const control::ValveMap map;
    control::PressureFilterChain filt(rig_a_filters());
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, sigma_bar);
    Segment s;
    s.kind = kind;
    s.direction = dir;
    s.t_cmd_s = t_cmd;
    s.t_end_s = t_end;
    s.amplitude = amplitude;
    std::vector<double> xs;
    double x = x0_deg, h = h_up;
    const auto n = static_cast<std::size_t>(std::llround(t_total / dt));
    for (std::size_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) * dt;
      const double u = u_of_t(t);
      const double fd = std::fabs(u) < c1 ? 0.0 : (u > 0 ? u - c0 : u + c0);
      if (fd > 0) h = h_up;
      if (fd < 0) h = h_down;
      xs.push_back(x);
      const auto lag = static_cast<std::ptrdiff_t>(std::llround(h / dt));
      const double x_del = xs[static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, static_cast<std::ptrdiff_t>(i) - lag))];
      const double p = map.pressure_bar(x_del) + ripple_bar * std::sin(2 * std::numbers::pi * 23.0 * t) +
                       ripple2_bar * std::sin(2 * std::numbers::pi * 46.0 * t + 0.7) + noise(rng);
      if (i == 0) filt.reset(p);
      s.rec.push(t, u, u, p, filt.step(p));
      x += k_m * fd * dt;
    }
    return s;
  }

  Segment ramp(int dir, double rate, double t_rest, double t_stop, double t_total) const {
    return run([=](double t) { return t < t_rest || t >= t_stop ? 0.0 : dir * rate * (t - t_rest); }, t_total, t_rest,
               t_stop, dir, "ramp", rate);
  }
  Segment pulse(int dir, double u, double t_rest, double duration, double t_total) const {
    return run([=](double t) { return t >= t_rest && t < t_rest + duration ? dir * u : 0.0; }, t_total, t_rest,
               t_rest + duration, dir, "pulse", u);
  }
};

// A FOPDT step response (000 Fig. 4) with a 5 Hz pump ripple and white noise.
inline Segment synth_fopdt_step(double k, double tau, double delay, double u0, double u1, double y0, double t_step,
                                double t_total, int dir, unsigned seed = 3) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  control::PressureFilterParams f;
  f.notch_hz = 5.0;
  f.lowpass_hz = 2.0;
  control::PressureFilterChain filt(f);
  Segment s;
  s.kind = "reaction";
  s.direction = dir;
  s.t_cmd_s = t_step;
  s.t_end_s = t_total;
  s.from = u0;
  s.to = u1;
  s.amplitude = std::fabs(u1 - u0);
  const auto n = static_cast<std::size_t>(std::llround(t_total / 1e-3));
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * 1e-3;
    const double u = t < t_step ? u0 : u1;
    const double ts = t - t_step - delay;
    const double y = y0 + (ts > 0 ? k * (u1 - u0) * (1 - std::exp(-ts / tau)) : 0.0) +
                     0.35 * std::sin(2 * std::numbers::pi * 5.0 * t) + noise(rng);
    if (i == 0) filt.reset(y);
    s.rec.push(t, u, 0.0, y, filt.step(y));
  }
  return s;
}

}  // namespace spray::tune::test
