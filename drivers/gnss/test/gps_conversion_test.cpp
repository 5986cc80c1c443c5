// libgps's own JSON parser (gps_unpack) on gpsd TPV reports, into GnssFix.
#include <gps.h>
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "../src/gps_conversion.hpp"

using namespace spray::gnss;

namespace {
std::optional<GnssFix> unpack(std::string json) {
  gps_data_t data{};
  if (gps_unpack(json.data(), &data) < 0) return std::nullopt;
  return detail::fix_from_report(data.set, data.fix);
}
}  // namespace

TEST(GpsConversion, RtkFixedTpv) {
  auto f = unpack(
      R"({"class":"TPV","device":"/dev/pts/1","mode":3,"status":3,"time":"2026-05-01T10:00:01.200Z",)"
      R"("lat":52.1,"lon":5.2,"altHAE":10.0,"track":87.5,"speed":2.8,"eph":0.021})");
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->mode, FixMode::k3d);
  EXPECT_EQ(f->quality, FixQuality::kRtkFixed);
  EXPECT_DOUBLE_EQ(f->lat_deg, 52.1);
  EXPECT_DOUBLE_EQ(f->lon_deg, 5.2);
  EXPECT_DOUBLE_EQ(f->speed_mps, 2.8);
  EXPECT_DOUBLE_EQ(f->track_deg, 87.5);
  EXPECT_NEAR(f->eph_m, 0.021, 1e-12);
  EXPECT_EQ(f->time_ns % 1'000'000'000, 200'000'000);
  EXPECT_TRUE(f->has_position());
}

TEST(GpsConversion, NoFixTpvHasNoPosition) {
  auto f = unpack(R"({"class":"TPV","device":"/dev/pts/1","mode":1,"time":"2026-05-01T10:00:02.000Z"})");
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->mode, FixMode::kNoFix);
  EXPECT_FALSE(f->has_position());
}

TEST(GpsConversion, DgpsAndFloatStatus) {
  auto d = unpack(R"({"class":"TPV","mode":3,"status":2,"lat":52.0,"lon":5.0})");
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->quality, FixQuality::kDgps);
  auto fl = unpack(R"({"class":"TPV","mode":2,"status":4,"lat":52.0,"lon":5.0})");
  ASSERT_TRUE(fl.has_value());
  EXPECT_EQ(fl->quality, FixQuality::kRtkFloat);
}

TEST(GpsConversion, OtherReportsAreNotFixes) {
  EXPECT_FALSE(unpack(R"({"class":"VERSION","release":"3.22","rev":"3.22","proto_major":3,"proto_minor":14})")
                   .has_value());
}

TEST(GpsConversion, GstGivesTheReceiversSigma) {
  std::string json =
      R"({"class":"GST","device":"/dev/pts/1","time":"2026-05-01T10:00:02.300Z","rms":0.020,"major":0.020,)"
      R"("minor":0.020,"orient":0.000,"lat":0.030,"lon":0.040,"alt":0.040})";
  gps_data_t data{};
  ASSERT_GE(gps_unpack(json.data(), &data), 0);
  EXPECT_NEAR(detail::eph_from_gst(data.set, data.gst), 0.05, 1e-12);
  EXPECT_FALSE(detail::fix_from_report(data.set, data.fix).has_value());
}
