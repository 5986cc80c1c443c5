#include "spray/dashboard/telemetry_stream.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace spray::dashboard {
namespace {

constexpr int64_t kMs = 1'000'000;

TEST(StreamDecimator, HalvesA100HzStreamTo50HzDespiteJitter) {
  StreamDecimator d(50);
  int passed = 0;
  for (int i = 0; i < 1000; ++i) {
    const int64_t jitter = (i % 3 == 0 ? 1 : -1) * 300'000;  // +-0.3 ms
    passed += d.pass(5'000 * kMs + i * 10 * kMs + jitter) ? 1 : 0;
  }
  EXPECT_EQ(passed, 500);
}

TEST(StreamDecimator, PassesEverySampleOfASlowerStreamAndRestartsAfterAJump) {
  StreamDecimator d(50);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(d.pass(i * 40 * kMs));
  EXPECT_TRUE(d.pass(100'000 * kMs));    // forwards by 100 s: new grid, no burst
  EXPECT_FALSE(d.pass(100'005 * kMs));
  EXPECT_TRUE(d.pass(3 * kMs));          // backwards (another run): new grid
  EXPECT_FALSE(d.pass(13 * kMs));
  EXPECT_TRUE(d.pass(23 * kMs));
}

TEST(StreamDecimator, RefusesARateOutsideItsRange) {
  EXPECT_THROW(StreamDecimator(0), std::invalid_argument);
  EXPECT_THROW(StreamDecimator(-5), std::invalid_argument);
  EXPECT_THROW(StreamDecimator(NAN), std::invalid_argument);
}

spray_rig_Telemetry sample(int64_t t_ns, double applied, double target, double v, uint32_t mask) {
  spray_rig_Telemetry t{};
  t.t_ns = t_ns;
  t.applied_rate_lpha = applied;
  t.target_rate_lpha = target;
  t.speed_mps = v;
  t.sections_cmd_mask = mask;
  return t;
}

TEST(DoseTracker, WeighsByDistanceAndOpenSections) {
  DoseTracker d;
  EXPECT_FALSE(d.valid());
  // 1 s at 2 m/s, 4 sections, 210 L/ha on 200: +5 %; then 1 s at 2 m/s, 2 sections, 190 on 200:
  // half the width, so the total is (210*4 + 190*2) / (200*6) - 1 = +1.667 %.
  int64_t t = 0;
  for (int i = 0; i <= 100; ++i, t += 10 * kMs) d.add(sample(t, 210, 200, 2.0, 0xF));
  EXPECT_NEAR(d.error_pct(), 5.0, 1e-9);
  for (int i = 0; i < 100; ++i, t += 10 * kMs) d.add(sample(t, 190, 200, 2.0, 0x3));
  EXPECT_NEAR(d.error_pct(), (210.0 * 4 + 190.0 * 2) / (200.0 * 6) * 100.0 - 100.0, 1e-6);
  EXPECT_NEAR(d.sprayed_m(), 4.0, 1e-6);
}

TEST(DoseTracker, IgnoresStandstillClosedSectionsAndGaps) {
  DoseTracker d;
  d.add(sample(0, 300, 200, 0.0, 0xF));
  d.add(sample(10 * kMs, 300, 200, 0.0, 0xF));     // not moving
  d.add(sample(20 * kMs, 300, 200, 2.0, 0x0));     // sections closed
  d.add(sample(5'000 * kMs, 300, 200, 2.0, 0xF));  // after a 5 s gap: nothing across it
  EXPECT_FALSE(d.valid());
  d.add(sample(5'010 * kMs, 200, 200, 2.0, 0xF));
  EXPECT_TRUE(d.valid());
  EXPECT_NEAR(d.error_pct(), 0.0, 1e-9);
}

TEST(TelemetryFrameJson, IsJsonWithTheDrawnFieldsAndNullForNonFinite) {
  spray_rig_Telemetry t = sample(12'345'678'901, 199.5, 200, 2.01, 0xB);
  t.p_filt_bar = 3.012345;
  t.p_set_bar = 3.0;
  t.p_raw_bar = NAN;
  t.valve_cmd_v = -1.5;
  t.state = 1;
  t.setpoint_status = 2;
  t.active_faults = 0x10;
  std::strcpy(t.controller, "smc2\"<x>");  // anything but an identifier is dropped
  DoseTracker none;
  const auto j = nlohmann::json::parse(telemetry_frame_json(t, none));
  EXPECT_NEAR(j["t"].get<double>(), 12.345678901, 1e-6);
  EXPECT_NEAR(j["p"].get<double>(), 3.012345, 1e-5);
  EXPECT_EQ(j["p_set"], 3.0);
  EXPECT_TRUE(j["p_raw"].is_null());
  EXPECT_TRUE(j["dose_err_pct"].is_null());
  EXPECT_EQ(j["rate"], 199.5);
  EXPECT_EQ(j["rate_target"], 200.0);
  EXPECT_EQ(j["u"], -1.5);
  EXPECT_EQ(j["sections"], "0xb");  // hex string: 64 bits do not fit a JavaScript number
  EXPECT_EQ(j["faults"], 0x10);
  EXPECT_EQ(j["state"], 1);
  EXPECT_EQ(j["sp_status"], 2);
  EXPECT_EQ(j["ctl"], "smc2x");
}

}  // namespace
}  // namespace spray::dashboard
