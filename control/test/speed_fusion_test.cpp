#include "spray/control/speed_fusion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

using namespace spray::control;

namespace {

// A vehicle at true speed v(t), a wheel of factor f(t) with ±0.1 m/s uniform soil noise every
// 100 ms, and a ground source (σ 0.3 %) every 100 ms, `latency_s` late; 1 ms steps.
struct Drive {
  SpeedFusion fusion;
  std::mt19937_64 rng{7};
  std::uniform_real_distribution<double> soil{-0.1, 0.1};
  std::normal_distribution<double> unit{0.0, 1.0};
  int64_t t_ns = 0;
  double latency_s = 0.0;
  double claimed_latency_s = -1.0;  // what the measurement says; < 0: the true latency
  double mean_err = 0.0;  // signed (fused − true) / true, distance-weighted, of the last drive()
  explicit Drive(const SpeedFusionParams& p = {}) : fusion(p) {}

  // Steps for `seconds`; returns the largest |fused − true| / true seen after `settle_s`.
  template <class V, class F, class G>
  double drive(double seconds, V v_of_t, F f_of_t, G ground_on, double settle_s = 0.0) {
    double worst = 0.0, sum = 0.0, dist = 0.0;
    const int64_t end = t_ns + static_cast<int64_t>(seconds * 1e9);
    const int64_t start = t_ns;
    while (t_ns < end) {
      t_ns += 1'000'000;
      const double t = static_cast<double>(t_ns) * 1e-9;
      const bool frame = t_ns % 100'000'000 == 0;
      WheelSpeedMeasurement w{};
      GroundSpeedMeasurement g{};
      if (frame) {
        w = {v_of_t(t) * f_of_t(t) + soil(rng), t_ns, true};
        const double vg = v_of_t(t - latency_s);
        g = {vg * (1.0 + 0.003 * unit(rng)), t_ns,
             claimed_latency_s < 0.0 ? latency_s : claimed_latency_s, 0.0, GroundSpeedSourceKind::Radar,
             ground_on(t)};
      }
      const auto& s = fusion.update(1e-3, frame ? &w : nullptr, frame ? &g : nullptr);
      if (static_cast<double>(t_ns - start) * 1e-9 >= settle_s && v_of_t(t) > 0.5) {
        const double e = (s.speed_mps - v_of_t(t)) / v_of_t(t);
        worst = std::max(worst, std::fabs(e));
        sum += e * v_of_t(t);
        dist += v_of_t(t);
      }
    }
    mean_err = dist > 0.0 ? sum / dist : 0.0;
    return worst;
  }
};

auto constant(double v) { return [v](double) { return v; }; }
auto always(bool b) { return [b](double) { return b; }; }

}  // namespace

TEST(SpeedFusion, LearnsTheWheelFactorAndTracksTheTrueSpeed) {
  Drive r;
  const double f = 1.06 * 1.015;  // 6 % slip, 1.5 % calibration error
  const double worst = r.drive(30.0, constant(2.0), constant(f), always(true), 5.0);
  const auto& s = r.fusion.state();
  EXPECT_NEAR(s.wheel_factor, f, 0.015);
  EXPECT_NEAR(s.slip, f - 1.0, 0.015);
  EXPECT_LT(std::fabs(r.mean_err), 0.002);  // no bias left: the slip is gone from the speed
  EXPECT_LT(worst, 0.025);                  // every 1 ms step (a wheel alone: ±5 % and +7.6 %)
  EXPECT_LT(s.wheel_factor_sigma, 0.02);
  EXPECT_FALSE(s.disagreement);
  EXPECT_FALSE(s.dropout_warning);
  EXPECT_GT(s.ratio_updates, 200u);
}

TEST(SpeedFusion, WithoutAGroundSourceItIsTheCalibratedWheel) {
  Drive r({.wheel_calibration = 1.02});
  r.drive(10.0, constant(2.0), constant(1.02), always(false));
  const auto& s = r.fusion.state();
  EXPECT_FALSE(s.ground_seen);
  EXPECT_FALSE(s.dropout_warning);  // never seen: nothing dropped out
  EXPECT_NEAR(s.speed_mps, 2.0, 0.05);
  EXPECT_DOUBLE_EQ(s.wheel_factor, 1.02);
}

TEST(SpeedFusion, DropoutCarriesOnFromTheWheelAndTheLastSlipWithGrowingUncertainty) {
  Drive r({.dropout_warn_s = 2.0});
  const double f = 1.076;
  r.drive(20.0, constant(2.0), constant(f), always(true));
  const double sigma_before = r.fusion.state().wheel_factor_sigma;
  // 5 s without the ground: warning after 2 s, the speed on average within 2 % (wheel / last f̂).
  const double worst = r.drive(1.9, constant(2.0), constant(f), always(false));
  const double mean1 = r.mean_err;
  EXPECT_FALSE(r.fusion.state().dropout_warning);
  const double worst2 = r.drive(3.1, constant(2.0), constant(f), always(false));
  EXPECT_LT(std::fabs(1.9 * mean1 + 3.1 * r.mean_err) / 5.0, 0.02);
  const auto& s = r.fusion.state();
  EXPECT_TRUE(s.dropout_warning);
  EXPECT_NEAR(s.ground_age_s, 5.0, 0.11);
  EXPECT_LT(std::max(worst, worst2), 0.08);  // the wheel's soil noise is back
  // stated growth: σ_f² grows by slip_q_per_m per metre (10 m here).
  const double q = SpeedFusionParams{}.slip_q_per_m;
  EXPECT_NEAR(s.wheel_factor_sigma * s.wheel_factor_sigma,
              sigma_before * sigma_before + q * 10.0, 0.2 * q * 10.0);
  // Back: the warning clears with the first ground frame.
  r.drive(0.2, constant(2.0), constant(f), always(true));
  EXPECT_FALSE(r.fusion.state().dropout_warning);
}

TEST(SpeedFusion, ASilenceRelaxesTheSlipToItsLearntMeanWithGaussMarkovUncertainty) {
  // The slip as a Gauss–Markov process over distance (L 15 m): over a silence of Δs the
  // least-squares predictor is μ̂ + (f̂0 − μ̂)·e^(−Δs/L), σ² = P0·e^(−2Δs/L) + σ_∞²(1 − e^(−2Δs/L)).
  const double L = 15.0, sig = 0.03;
  Drive r({.dropout_slip_correlation_m = L, .dropout_slip_sigma = sig, .slip_mean_distance_m = 100.0});
  r.drive(25.0, constant(2.0), constant(1.06), always(true));  // 50 m at 1.06
  r.drive(10.0, constant(2.0), constant(1.12), always(true));  // 20 m at 1.12: f̂ above μ̂
  const SpeedFusionState s0 = r.fusion.state();
  const double mu = s0.slip_mean + 1.0;  // calibration 1
  EXPECT_NEAR(s0.wheel_factor, 1.12, 0.01);
  EXPECT_NEAR(mu, (50.0 * 1.06 + 20.0 * 1.12) / 70.0, 0.01);  // the mean over what was learnt
  // A short silence (0.3 s: the ground still counts as live) leaves f̂ as it was; 0.6 s (0.5 m
  // past live) moves it by ≈ 3 % of f̂0 − μ̂.
  r.drive(0.3, constant(2.0), constant(1.12), always(false));
  EXPECT_DOUBLE_EQ(r.fusion.state().wheel_factor, s0.wheel_factor);
  r.drive(0.3, constant(2.0), constant(1.12), always(false));
  const double gap = s0.wheel_factor - mu;
  EXPECT_LT(std::fabs(r.fusion.state().wheel_factor - s0.wheel_factor), 0.05 * std::fabs(gap));
  EXPECT_GT(std::fabs(r.fusion.state().wheel_factor - s0.wheel_factor), 0.0);
  // 15 s silent in all (≈ 29.3 m relaxed): f̂ near μ̂ as stated, μ̂ unchanged, σ toward σ_∞.
  r.drive(14.4, constant(2.0), constant(1.12), always(false));
  const auto& s = r.fusion.state();
  const double ds = 2.0 * (15.0 - 0.35);
  EXPECT_NEAR(s.wheel_factor, mu + gap * std::exp(-ds / L), 0.1 * std::fabs(gap) * std::exp(-ds / L));
  EXPECT_DOUBLE_EQ(s.slip_mean, s0.slip_mean);
  const double e2 = std::exp(-2.0 * ds / L);
  const double p0 = s0.wheel_factor_sigma * s0.wheel_factor_sigma;
  EXPECT_NEAR(s.wheel_factor_sigma * s.wheel_factor_sigma, p0 * e2 + sig * sig * (1.0 - e2),
              0.02 * sig * sig);
  // Without the correlation length: the old hold, σ² growing by slip_q_per_m per metre.
  Drive h;
  h.drive(25.0, constant(2.0), constant(1.06), always(true));
  h.drive(10.0, constant(2.0), constant(1.12), always(true));
  const double held = h.fusion.state().wheel_factor;
  h.drive(15.0, constant(2.0), constant(1.12), always(false));
  EXPECT_DOUBLE_EQ(h.fusion.state().wheel_factor, held);
}

TEST(SpeedFusion, WheelSpinRaisesTheDisagreementAndTheSpeedFollowsTheGround) {
  Drive r;
  r.drive(20.0, constant(2.0), constant(1.06), always(true));
  const double f_before = r.fusion.state().wheel_factor;
  bool raised = false;
  double worst = 0.0;
  for (int i = 0; i < 20; ++i) {  // 2 s of 30 % spin
    worst = std::max(worst, r.drive(0.1, constant(2.0), constant(1.30), always(true)));
    raised = raised || r.fusion.state().disagreement;
  }
  EXPECT_TRUE(raised);
  EXPECT_LT(worst, 0.03);  // the fused speed stays on the ground speed, not 30 % above it
  EXPECT_NEAR(r.fusion.state().wheel_factor, f_before, 0.005);  // the spin was not learnt as slip
  EXPECT_GT(r.fusion.state().ratio_rejected, 10u);
  r.drive(2.0, constant(2.0), constant(1.06), always(true));
  EXPECT_FALSE(r.fusion.state().disagreement);  // clears once they agree again
}

TEST(SpeedFusion, AWetPatchStepInSlipIsLearntNotFlagged) {
  Drive r;
  r.drive(15.0, constant(2.0), constant(1.06), always(true));
  r.drive(10.0, constant(2.0), constant(1.12), always(true));
  EXPECT_FALSE(r.fusion.state().disagreement);
  EXPECT_NEAR(r.fusion.state().wheel_factor, 1.12, 0.01);
}

TEST(SpeedFusion, GnssLatencyIsCompensatedOnARamp) {
  // 0.6 m/s² from 1 to 3 m/s with a GNSS speed 0.15 s late: measured as v − a·L.
  auto ramp = [](double t) { return t < 10.0 ? 1.0 : std::min(3.0, 1.0 + 0.6 * (t - 10.0)); };
  Drive late;
  late.latency_s = 0.15;
  late.drive(10.5, ramp, constant(1.05), always(true));  // and the first 0.5 s of the ramp
  const double with = late.drive(3.5, ramp, constant(1.05), always(true));
  EXPECT_LT(with, 0.05);  // the corner of the ramp: â takes ~0.5 s to build
  EXPECT_LT(std::fabs(late.mean_err), 0.005);
  // The same frames taken as on time: the estimate lags the ramp.
  Drive naive;
  naive.latency_s = 0.15;
  naive.claimed_latency_s = 0.0;
  naive.drive(10.5, ramp, constant(1.05), always(true));
  naive.drive(3.5, ramp, constant(1.05), always(true));
  EXPECT_LT(naive.mean_err, -0.01);
  EXPECT_LT(std::fabs(late.mean_err), 0.5 * std::fabs(naive.mean_err));
  EXPECT_GT(late.fusion.state().ground_updates, 100u);
}

TEST(SpeedFusion, InvalidGroundFramesAreIgnored) {
  Drive r;
  r.drive(5.0, constant(2.0), constant(1.0), always(false));
  EXPECT_FALSE(r.fusion.state().ground_seen);
  GroundSpeedMeasurement nan{std::nan(""), r.t_ns, 0.0, 0.0, GroundSpeedSourceKind::Radar, true};
  r.fusion.update(1e-3, nullptr, &nan);
  EXPECT_FALSE(r.fusion.state().ground_seen);
}

TEST(SpeedFusion, RejectsBadParameters) {
  EXPECT_THROW(SpeedFusion({.wheel_calibration = 0.0}), std::invalid_argument);
  EXPECT_THROW(SpeedFusion({.wheel_calibration = 3.0}), std::invalid_argument);
  EXPECT_THROW(SpeedFusion({.wheel_sigma_mps = -1.0}), std::invalid_argument);
  EXPECT_THROW(SpeedFusion({.disagreement_bound = std::nan("")}), std::invalid_argument);
  EXPECT_THROW(SpeedFusion({.wheel_noise_tau_s = -0.2}), std::invalid_argument);
  EXPECT_THROW(SpeedFusion({.manoeuvre_nis = std::nan("")}), std::invalid_argument);
  EXPECT_THROW(SpeedFusion({.dropout_slip_correlation_m = -1.0}), std::invalid_argument);
  EXPECT_THROW(SpeedFusion({.slip_mean_distance_m = 0.0}), std::invalid_argument);
  EXPECT_THROW(SpeedFusion({.knot_llr = -1.0}), std::invalid_argument);
  EXPECT_THROW(SpeedFusion({.knot_window_s = 0.0}), std::invalid_argument);
}

namespace {

// A drive with the field pass's soil noise (±0.1 m/s uniform every 0.2 s, linear between draws),
// a wheel factor of 1.06 and a GNSS σ 0.02 m/s 0.15 s late, on a speed profile v(t), 1-ms steps;
// the instants knots were put at and when each was found, the straight model's mean weight.
// Returns the RMS of (fused − true) / true after 5 s.
struct KnotFound {
  double at_s, found_s;
};
template <class V>
double knot_drive(const SpeedFusionParams& p, V v_of, double seconds, uint64_t seed,
                  std::vector<KnotFound>* found = nullptr, double claimed_latency_s = 0.15,
                  SpeedFusionState* end_state = nullptr, double* straight_weight = nullptr) {
  SpeedFusionBank fusion(p);  // one model unless p.wandering_jerk_psd > 0
  double weight = 0.0;
  int64_t weighed = 0;
  std::mt19937_64 rng{seed};
  std::uniform_real_distribution<double> soil{-0.1, 0.1};
  std::normal_distribution<double> gnss{0.0, 0.02};
  double n0 = soil(rng), n1 = soil(rng), t0 = 0.0, sq = 0.0, dist = 0.0;
  uint64_t knots = 0;
  const auto end = static_cast<int64_t>(seconds * 1e9);
  for (int64_t t_ns = 1'000'000; t_ns <= end; t_ns += 1'000'000) {
    const double t = static_cast<double>(t_ns) * 1e-9;
    while (t >= t0 + 0.2) {
      t0 += 0.2;
      n0 = n1;
      n1 = soil(rng);
    }
    const bool frame = t_ns % 100'000'000 == 0;
    WheelSpeedMeasurement w{v_of(t) * 1.06 + n0 + (n1 - n0) * (t - t0) / 0.2, t_ns, true};
    GroundSpeedMeasurement g{v_of(t - 0.15) + gnss(rng), t_ns, claimed_latency_s, 0.02,
                             GroundSpeedSourceKind::Gnss, true};
    const auto& s = fusion.update(1e-3, frame ? &w : nullptr, frame ? &g : nullptr);
    if (s.knots != knots && found != nullptr) {
      found->push_back({static_cast<double>(s.last_knot_ns) * 1e-9, t});
    }
    knots = s.knots;
    if (t > 5.0) {
      const double e = (s.speed_mps - v_of(t)) / v_of(t);
      sq += e * e * v_of(t);
      dist += v_of(t);
      weight += s.straight_weight;
      ++weighed;
    }
  }
  if (end_state != nullptr) *end_state = fusion.state();
  if (straight_weight != nullptr) *straight_weight = weight / static_cast<double>(weighed);
  return std::sqrt(sq / dist);
}

// Rig A's shipped [speed_fusion] (config/rig-a.toml): straight between knots, the test on.
SpeedFusionParams with_knot_test() {
  SpeedFusionParams p;
  p.wheel_sigma_mps = 0.05;
  p.wheel_noise_tau_s = 0.133;
  p.manoeuvre_nis = 0.0;
  p.jerk_psd = 0.001;
  p.manoeuvre_accel_mps2 = 0.4;
  p.knot_llr = 6.0;
  return p;
}

double ramps(double t) {  // knots at 8, 10, 15 and 17 s
  if (t < 8.0) return 2.0;
  if (t < 10.0) return 2.0 - 0.4 * (t - 8.0);
  if (t < 15.0) return 1.2;
  if (t < 17.0) return 1.2 + 0.8 * (t - 15.0);
  return 2.8;
}

}  // namespace

// The field pass's soil noise: ±0.1 m/s uniform drawn every 0.2 s, linear between draws
// (coloured), a wheel factor of 1.06, and a GNSS speed σ 0.02 m/s, 0.15 s late; 1 ms steps.
// Returns the RMS of (fused − true) / true over the ramps and holds after 5 s.
double coloured_drive(const SpeedFusionParams& p, SpeedFusionState* end = nullptr,
                      double claimed_latency_s = 0.15) {
  return knot_drive(p, ramps, 25.0, 11, nullptr, claimed_latency_s, end);
}

TEST(SpeedFusion, TracksTheFieldPassRampsThroughColouredSoilNoiseAndALateGnss) {
  // The defaults (coloured wheel noise, the GNSS applied at its instant, manoeuvres): ≈ 1.7 %
  // RMS; the same frames with the GNSS taken as on time lag every ramp.
  EXPECT_LT(coloured_drive(SpeedFusionParams{}), 0.02);
  EXPECT_GT(coloured_drive(SpeedFusionParams{}, nullptr, 0.0), 0.021);  // ≈ 2.3 %
}

TEST(SpeedFusion, ALateGroundSpeedIsAppliedAtItsInstantAndRampsOpenTheAcceleration) {
  SpeedFusionState st{};
  coloured_drive(SpeedFusionParams{}, &st);
  EXPECT_GT(st.replays, 200u);   // every GNSS frame once the wheel history covers its latency
  EXPECT_GT(st.manoeuvres, 0u);  // the ramps' starts and ends
  EXPECT_NEAR(st.slip, 0.06, 0.02);  // σ ≈ 0.8 % (docs/speed.md)
  // Without the manoeuvre gate none opens; on time (a radar) no frame is replayed.
  SpeedFusionParams off;
  off.manoeuvre_nis = 0.0;
  coloured_drive(off, &st);
  EXPECT_EQ(st.manoeuvres, 0u);
  Drive radar;
  radar.drive(5.0, constant(2.0), constant(1.05), always(true));
  EXPECT_EQ(radar.fusion.state().replays, 0u);
  EXPECT_GT(radar.fusion.state().ground_updates, 40u);
}

TEST(SpeedFusion, TheKnotTestFindsEachRampsStartAndEndAtItsInstant) {
  const double knots[] = {8.0, 10.0, 15.0, 17.0};
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    std::vector<KnotFound> found;
    knot_drive(with_knot_test(), ramps, 25.0, seed, &found);
    std::string list;
    for (const auto& k : found) list += std::to_string(k.at_s) + "@" + std::to_string(k.found_s) + " ";
    for (double knot : knots) {
      // Put at the wheel frame nearest the jump, found once the late GNSS shows it (a large
      // jump may take a second step within the second after).
      bool hit = false;
      for (const auto& k : found) {
        hit = hit || (std::fabs(k.at_s - knot) <= 0.21 && k.found_s > knot + 0.15 && k.found_s < knot + 0.8);
      }
      EXPECT_TRUE(hit) << "seed " << seed << " knot " << knot << ": " << list;
    }
    for (const auto& k : found) {
      bool near = false;
      for (double knot : knots) near = near || (k.at_s > knot - 0.21 && k.at_s < knot + 1.0);
      EXPECT_TRUE(near) << "seed " << seed << ": a knot put where there is none: " << list;
    }
  }
}

TEST(SpeedFusion, TheKnotTestFindsNoKnotAtASteadySpeed) {
  std::size_t n = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    std::vector<KnotFound> found;
    knot_drive(with_knot_test(), constant(2.0), 60.0, seed, &found);
    n += found.size();
  }
  EXPECT_LE(n, 1u);  // five minutes of soil noise and GNSS noise
}

TEST(SpeedFusion, WithTheKnotTestTheRampsAreTrackedCloserThanByAWhiteJerk) {
  // The linear filter of the same sources (white jerk of the profile's mean power, docs/speed.md)
  // against the straight filter with the knot test.
  SpeedFusionParams linear = with_knot_test();
  linear.knot_llr = 0.0;
  linear.jerk_psd = 0.106;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const double with = knot_drive(with_knot_test(), ramps, 25.0, seed);
    const double without = knot_drive(linear, ramps, 25.0, seed);
    EXPECT_LT(with, without) << "seed " << seed;
  }
  // Straight without the test: the ramps are missed altogether.
  SpeedFusionParams blind = with_knot_test();
  blind.knot_llr = 0.0;
  EXPECT_GT(knot_drive(blind, ramps, 25.0, 1), knot_drive(with_knot_test(), ramps, 25.0, 1));
}

// The knot test's settings against the profile's shape (docs/speed.md, Known limits). Rig A's
// (straight between knots, jerk 0.001) suits straight ramps; on a speed that wanders smoothly it
// costs against the linear filter. With the linear filter's white jerk the test is that filter
// where nothing jumps, and still gains on ramps. Prints the table; five seeds of 60 s each.
TEST(SpeedFusion, TheKnotTestAgainstTheLinearFilterOnSmoothAndRampedSpeeds) {
  SpeedFusionParams linear = with_knot_test();
  linear.knot_llr = 0.0;
  linear.jerk_psd = 0.106;
  linear.manoeuvre_accel_mps2 = 0.6;
  SpeedFusionParams knots_on_white_jerk = with_knot_test();
  knots_on_white_jerk.jerk_psd = 0.106;
  struct Profile {
    const char* name;
    double (*v)(double);
  };
  const Profile profiles[] = {
      {"steady 2 m/s", [](double) { return 2.0; }},
      {"2 ± 0.4 m/s, 8-s sine", [](double t) { return 2.0 + 0.4 * std::sin(2.0 * M_PI * t / 8.0); }},
      {"2 ± 0.4 m/s, 4-s sine", [](double t) { return 2.0 + 0.4 * std::sin(2.0 * M_PI * t / 4.0); }},
      {"2 ± 0.1 m/s, 3-s sine", [](double t) { return 2.0 + 0.1 * std::sin(2.0 * M_PI * t / 3.0); }},
      {"2 → 1.2 m/s, 3-s S-curves", [](double t) {
         const double x = std::fmod(t, 20.0);
         const double u = std::clamp((x - 10.0) / 3.0, 0.0, 1.0);
         return x < 10.0 ? 2.0 : 2.0 - 0.8 * (0.5 - 0.5 * std::cos(M_PI * u));
       }},
      {"the field pass's ramps", ramps},
  };
  const auto rms = [](const SpeedFusionParams& p, double (*v)(double)) {
    double sum = 0.0;
    for (uint64_t seed = 1; seed <= 5; ++seed) sum += knot_drive(p, v, 60.0, seed);
    return 100.0 * sum / 5.0;
  };
  SpeedFusionParams both = with_knot_test();  // the two models (SpeedFusionBank)
  both.wandering_jerk_psd = 0.106;
  std::printf("  fused speed error RMS %%: rig A (knots, jerk 0.001) | knots on jerk 0.106 | linear (jerk 0.106)"
              " | both models [the straight one's weight]\n");
  for (const Profile& pr : profiles) {
    const double a = rms(with_knot_test(), pr.v), b = rms(knots_on_white_jerk, pr.v), c = rms(linear, pr.v);
    double w = 0.0;
    double d = 0.0;
    for (uint64_t seed = 1; seed <= 5; ++seed) {
      double ws = 0.0;
      d += 100.0 * knot_drive(both, pr.v, 60.0, seed, nullptr, 0.15, nullptr, &ws) / 5.0;
      w += ws / 5.0;
    }
    std::printf("  %-28s %5.2f | %5.2f | %5.2f | %5.2f [%.2f]\n", pr.name, a, b, c, d, w);
    EXPECT_LE(b, c * 1.02) << pr.name;  // the test on the linear filter's jerk: never worse
    EXPECT_LE(d, std::min(a, c) * 1.1) << pr.name;  // both models: within 10 % of the better one
  }
  EXPECT_LT(rms(knots_on_white_jerk, profiles[4].v), 0.8 * rms(linear, profiles[4].v));
  EXPECT_GT(rms(with_knot_test(), profiles[1].v), rms(linear, profiles[1].v));  // the cost, stated
}

TEST(SpeedFusionBank, OneModelIsTheFusionItself) {
  SpeedFusionParams p = with_knot_test();
  SpeedFusion one(p);
  SpeedFusionBank bank(p);
  EXPECT_FALSE(bank.two_models());
  std::mt19937_64 rng{3};
  std::normal_distribution<double> n{0.0, 0.03};
  for (int64_t t_ns = 1'000'000; t_ns <= 20'000'000'000; t_ns += 1'000'000) {
    const double t = static_cast<double>(t_ns) * 1e-9;
    const bool frame = t_ns % 100'000'000 == 0;
    const double v = ramps(t);
    WheelSpeedMeasurement w{v * 1.05 + n(rng), t_ns, true};
    GroundSpeedMeasurement g{ramps(t - 0.15) + n(rng), t_ns, 0.15, 0.02, GroundSpeedSourceKind::Gnss, true};
    const auto& a = one.update(1e-3, frame ? &w : nullptr, frame ? &g : nullptr);
    const auto& b = bank.update(1e-3, frame ? &w : nullptr, frame ? &g : nullptr);
    ASSERT_EQ(a.speed_mps, b.speed_mps) << t;
    ASSERT_EQ(a.accel_mps2, b.accel_mps2) << t;
    ASSERT_EQ(b.straight_weight, 1.0);
  }
}

TEST(SpeedFusionBank, WeighsTheStraightModelWhereTheSpeedHoldsAndTheWanderingOneOnASine) {
  SpeedFusionParams both = with_knot_test();
  both.wandering_jerk_psd = 0.106;
  EXPECT_TRUE(SpeedFusionBank(both).two_models());
  double steady = 0.0, sine = 0.0;
  knot_drive(both, constant(2.0), 60.0, 1, nullptr, 0.15, nullptr, &steady);
  knot_drive(both, [](double t) { return 2.0 + 0.4 * std::sin(2.0 * M_PI * t / 4.0); }, 60.0, 1,
             nullptr, 0.15, nullptr, &sine);
  EXPECT_GT(steady, 0.8);
  EXPECT_LT(sine, 0.2);
}

TEST(SpeedFusionBank, RejectsBadParameters) {
  EXPECT_THROW(SpeedFusionBank({.wandering_jerk_psd = -1.0}), std::invalid_argument);
  EXPECT_THROW(SpeedFusionBank({.model_forgetting = 1.0}), std::invalid_argument);
  EXPECT_THROW(SpeedFusionBank({.model_forgetting = 0.0}), std::invalid_argument);
}

TEST(WheelCalibrationLearner, LearnsTheFactorWithin0p3PercentOverA100mRun) {
  // Hard ground, no slip: wheel = 1.015 · true + soil noise; GNSS speed σ 0.5 %, 10 Hz held.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> soil(-0.1, 0.1);
  std::normal_distribution<double> gnss(0.0, 0.01);
  WheelCalibrationLearner l;
  double w = 0.0, g = 0.0;
  for (int k = 0; k < 60'000 && !l.done(); ++k) {
    if (k % 100 == 0) {
      w = 2.0 * 1.015 + soil(rng);
      g = 2.0 + gnss(rng);
    }
    l.add(1e-3, w, true, g, true);
  }
  EXPECT_TRUE(l.done());
  EXPECT_NEAR(l.ground_distance_m(), 100.0, 0.1);
  EXPECT_NEAR(l.factor(), 1.015, 0.003 * 1.015);
}

TEST(WheelCalibrationLearner, CountsOnlyWhileBothAreValidAndMoving) {
  WheelCalibrationLearner l(0.5, 100.0);
  EXPECT_TRUE(std::isnan(l.factor()));
  l.add(1.0, 2.0, false, 2.0, true);
  l.add(1.0, 2.0, true, 2.0, false);
  l.add(1.0, 0.2, true, 0.2, true);  // too slow
  EXPECT_EQ(l.ground_distance_m(), 0.0);
  l.add(1.0, 2.5, true, 2.0, true, 0.5);  // speeding up: a late ground speed would bias it
  EXPECT_EQ(l.ground_distance_m(), 0.0);
  l.add(1.0, 2.1, true, 2.0, true);
  EXPECT_DOUBLE_EQ(l.factor(), 1.05);
  EXPECT_FALSE(l.done());
  EXPECT_THROW(WheelCalibrationLearner(0.5, 0.0), std::invalid_argument);
}

TEST(WheelCalibrationLearner, NothingCountsUntilSettleAfterARamp) {
  WheelCalibrationLearner l(0.5, 100.0, 0.3, 1.0);
  l.add(0.25, 2.2, true, 2.0, true, 0.6);  // ramp
  for (int k = 0; k < 3; ++k) l.add(0.25, 2.2, true, 2.0, true, 0.0);  // 0.75 s after it
  EXPECT_EQ(l.ground_distance_m(), 0.0);
  l.add(0.25, 2.1, true, 2.0, true, 0.25);  // 1 s: settled; |a| within the gate counts
  EXPECT_DOUBLE_EQ(l.factor(), 1.05);
  l.add(0.25, 2.2, true, 2.0, true, std::nan(""));  // unknown acceleration: a ramp
  l.add(0.25, 2.2, true, 2.0, true, 0.0);
  EXPECT_DOUBLE_EQ(l.factor(), 1.05);
  EXPECT_THROW(WheelCalibrationLearner(0.5, 100.0, 0.3, -1.0), std::invalid_argument);
}
