#include "spray/sim/nmea_writer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace spray::sim;

namespace {
std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}
std::vector<std::string> fields(const std::string& sentence) {
  std::vector<std::string> out;
  std::string body = sentence.substr(1, sentence.find('*') - 1);
  std::istringstream in(body);
  for (std::string f; std::getline(in, f, ',');) out.push_back(f);
  return out;
}
double dm_to_deg(const std::string& v) {
  const double x = std::stod(v);
  const double d = std::floor(x / 100.0);
  return d + (x - d * 100.0) / 60.0;
}
TruePose pose(double t) { return TruePose{t, 52.1, 5.2, 2.8, 90.0}; }
}  // namespace

TEST(NmeaWriter, ChecksumOfAKnownSentence) {
  // The NMEA reference example (widely quoted GGA): checksum 47.
  EXPECT_EQ(nmea_sentence("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
            "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n");
}

TEST(NmeaWriter, TenHertzFromAOneKilohertzSimulator) {
  NmeaWriter w{NmeaConfig{}};
  int epochs = 0;
  for (int i = 0; i <= 2000; ++i)
    if (!w.update(pose(i * 0.001)).empty()) ++epochs;
  EXPECT_EQ(epochs, 21);  // t = 0, 0.1, ..., 2.0
}

TEST(NmeaWriter, EpochHasRmcGgaGstVtgWithQualityAndTime) {
  NmeaWriter w{NmeaConfig{}};
  const auto l = lines(w.update(pose(1.25)));
  ASSERT_EQ(l.size(), 4u);
  EXPECT_EQ(fields(l[0])[0], "GPGST");
  EXPECT_DOUBLE_EQ(std::stod(fields(l[0])[6]), 0.02);
  EXPECT_EQ(l[1].rfind("$GPRMC,100001.25,A,", 0), 0u) << l[1];
  EXPECT_NE(l[1].find(",010526,"), std::string::npos) << l[1];  // 2026-05-01
  const auto gga = fields(l[2]);
  ASSERT_EQ(gga[0], "GPGGA");
  EXPECT_EQ(gga[6], "4");  // RTK fixed
  EXPECT_NEAR(dm_to_deg(gga[2]), 52.1, 0.2 / 111e3);  // within 20 cm (10 sigma)
  const auto vtg = fields(l[3]);
  EXPECT_NEAR(std::stod(vtg[7]), 2.8 * 3.6, 1e-3);
  for (const auto& s : l) {  // every checksum is right
    const auto star = s.find('*');
    EXPECT_EQ(std::stoi(s.substr(star + 1, 2), nullptr, 16), nmea_checksum(s.substr(1, star - 1))) << s;
  }
}

TEST(NmeaWriter, NoiseHasTheConfiguredSigma) {
  NmeaConfig c;
  c.quality = NmeaQuality::kDgps;
  NmeaWriter w{c};
  double sum2 = 0.0;
  int n = 0;
  for (int i = 0; i < 2000; ++i) {
    const auto l = lines(w.update(pose(i * 0.1)));
    const double north_m = (dm_to_deg(fields(l[2])[2]) - 52.1) * std::numbers::pi / 180.0 * 6378137.0;
    sum2 += north_m * north_m;
    ++n;
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.5, 0.05);
}

TEST(NmeaWriter, ScriptLosesAndDegradesTheFix) {
  NmeaConfig c;
  c.script = {{10.0, NmeaQuality::kNone, -1.0}, {12.0, NmeaQuality::kRtkFloat, 0.3},
              {14.0, NmeaQuality::kRtkFixed, -1.0}};
  NmeaWriter w{c};
  EXPECT_EQ(w.quality_at(9.9), NmeaQuality::kRtkFixed);
  EXPECT_EQ(w.quality_at(10.0), NmeaQuality::kNone);
  EXPECT_DOUBLE_EQ(w.sigma_at(13.0), 0.3);
  EXPECT_DOUBLE_EQ(w.sigma_at(15.0), 0.02);
  const auto lost = lines(w.update(pose(11.0)));
  ASSERT_EQ(lost.size(), 3u);
  EXPECT_EQ(fields(lost[0])[2], "V");
  EXPECT_EQ(fields(lost[1])[6], "0");
  const auto flt = lines(w.update(pose(13.0)));
  EXPECT_EQ(fields(flt[2])[6], "5");
  EXPECT_EQ(flt[1].substr(flt[1].find('*') - 1, 1), "F");  // RMC mode indicator
}

TEST(NmeaWriter, BadConfigIsRejected) {
  NmeaConfig c;
  c.rate_hz = 0.0;
  EXPECT_THROW(NmeaWriter{c}, std::invalid_argument);
  c = NmeaConfig{};
  c.script = {{5.0, NmeaQuality::kNone, -1.0}, {1.0, NmeaQuality::kGps, -1.0}};
  EXPECT_THROW(NmeaWriter{c}, std::invalid_argument);
  EXPECT_THROW(parse_nmea_quality("rtk"), std::invalid_argument);
}
