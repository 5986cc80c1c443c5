#include "spray/control/fopdt_identification.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

using namespace spray::control;

namespace {
struct Record {
  std::vector<double> t, u, y;
};

// Open-loop step of a FOPDT with pump ripple (0.3 bar at 23 Hz) and white noise, 1 kHz.
Record synthetic_step(const FopdtModel& m, double du, double y0, double noise_sigma, unsigned seed) {
  Record r;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_sigma);
  const double fs = 1000.0, t_step = 2.0, length = t_step + m.delay_s + 8.0 * m.tau_s;
  for (int k = 0; k < static_cast<int>(length * fs); ++k) {
    const double t = k / fs;
    r.t.push_back(t);
    r.u.push_back(t >= t_step ? 40.0 + du : 40.0);
    const double ripple = noise_sigma > 0.0 ? 0.3 * std::sin(2.0 * std::numbers::pi * 23.0 * t) : 0.0;
    r.y.push_back(fopdt_step_response(m, t - t_step, du, y0) + ripple + noise(rng));
  }
  return r;
}

void expect_within_10pct(const FopdtModel& got, const FopdtModel& want, const char* label) {
  std::printf("  %-10s k %7.4f (%7.4f)  tau %5.3f (%5.3f) s  t_r %5.3f (%5.3f) s\n", label, got.k, want.k, got.tau_s,
              want.tau_s, got.delay_s, want.delay_s);
  EXPECT_NEAR(got.k, want.k, 0.1 * std::fabs(want.k)) << label;
  EXPECT_NEAR(got.tau_s, want.tau_s, 0.1 * want.tau_s) << label;
  EXPECT_NEAR(got.delay_s, want.delay_s, 0.1 * want.delay_s) << label;
}
}  // namespace

TEST(FopdtIdentification, NoiseFreeStepIsRecoveredClosely) {
  const FopdtModel truth{-0.2, 2.45, 0.4};  // 000 Table 2, 40 % opening
  const Record rec = synthetic_step(truth, 10.0, 12.94, 0.0, 1);
  for (auto method : {FopdtMethod::TangentAnd63, FopdtMethod::TwoPoint28And63}) {
    const auto id = identify_fopdt(rec.t, rec.u, rec.y, {.method = method, .prefilter_time_constant_s = 0.0});
    EXPECT_NEAR(id.model.k, truth.k, 1e-3);
    EXPECT_NEAR(id.model.tau_s, truth.tau_s, 0.02);
    EXPECT_NEAR(id.model.delay_s, truth.delay_s, 0.02);
    EXPECT_NEAR(id.t_step_s, 2.0, 1e-9);
  }
}

TEST(FopdtIdentification, NoisyStepsWithin10Percent) {
  // Rows of 000 Table 2 (k bar/%, τ, t_r), noise in line with Fig. 3 (±0.5 bar).
  const FopdtModel rows[] = {{-0.2, 2.45, 0.4}, {-0.27, 2.3, 0.5}, {-0.12, 2.3, 0.9}, {0.15, 1.1, 0.5}};
  unsigned seed = 7;
  for (const auto& truth : rows) {
    const Record rec = synthetic_step(truth, 10.0, 10.0, 0.1, seed++);
    expect_within_10pct(identify_fopdt(rec.t, rec.u, rec.y).model, truth, "tangent");
    expect_within_10pct(identify_fopdt(rec.t, rec.u, rec.y, {.method = FopdtMethod::TwoPoint28And63}).model, truth,
                        "two-point");
  }
}

TEST(FopdtIdentification, PrefilterIsWhatMakesItRobust) {
  // Without the pre-filter the first 28 % crossing is triggered by the ripple: the fit is off.
  const FopdtModel truth{-0.06, 0.96, 0.63};  // 000 Table 3, 7–6 bar: small gain, noise dominates
  const Record rec = synthetic_step(truth, 10.0, 7.0, 0.1, 3);
  const auto raw = identify_fopdt(rec.t, rec.u, rec.y, {.method = FopdtMethod::TwoPoint28And63, .prefilter_time_constant_s = 0.0});
  const auto filtered = identify_fopdt(rec.t, rec.u, rec.y, {.method = FopdtMethod::TwoPoint28And63, .prefilter_time_constant_s = 0.1});
  EXPECT_GT(std::fabs(raw.model.delay_s - truth.delay_s), 0.1 * truth.delay_s);
  EXPECT_NEAR(filtered.model.delay_s, truth.delay_s, 0.1 * truth.delay_s);
  EXPECT_NEAR(filtered.model.tau_s, truth.tau_s, 0.1 * truth.tau_s);
}

TEST(FopdtIdentification, BadRecordsThrow) {
  const Record rec = synthetic_step({1.0, 1.0, 0.5}, 10.0, 0.0, 0.0, 1);
  std::vector<double> short_t(rec.t.begin(), rec.t.begin() + 5);
  EXPECT_THROW(identify_fopdt(short_t, short_t, short_t), std::invalid_argument);
  std::vector<double> flat_u(rec.u.size(), 40.0);
  EXPECT_THROW(identify_fopdt(rec.t, flat_u, rec.y), std::invalid_argument);
  std::vector<double> bad_y = rec.y;
  bad_y[100] = std::nan("");
  EXPECT_THROW(identify_fopdt(rec.t, rec.u, bad_y), std::invalid_argument);
  std::vector<double> bad_t = rec.t;
  bad_t[50] = bad_t[49];
  EXPECT_THROW(identify_fopdt(bad_t, rec.u, rec.y), std::invalid_argument);
  std::vector<double> mismatched(rec.y.begin(), rec.y.end() - 1);
  EXPECT_THROW(identify_fopdt(rec.t, rec.u, mismatched), std::invalid_argument);
}
