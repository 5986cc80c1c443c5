#include "spray/sim/nmea_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <numbers>
#include <stdexcept>

namespace spray::sim {

namespace {
constexpr double kEarthRadiusM = 6'378'137.0;  // WGS84 a: metres to degrees near the point
constexpr double kKnotsPerMps = 3600.0 / 1852.0;

[[gnu::format(printf, 1, 2)]] std::string fmt(const char* format, ...) {
  char buf[160];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  return std::string(buf, static_cast<std::size_t>(std::clamp(n, 0, static_cast<int>(sizeof buf) - 1)));
}

// ddmm.mmmmmmm,N / dddmm.mmmmmmm,E: 7 decimals of minutes = 0.2 mm, below RTK's 2 cm.
std::string angle(double deg, bool lat) {
  const char hemi = lat ? (deg >= 0 ? 'N' : 'S') : (deg >= 0 ? 'E' : 'W');
  const double a = std::fabs(deg);
  int d = static_cast<int>(a);
  double m = (a - d) * 60.0;
  if (m >= 59.99999995) {  // rounding would print 60.0000000
    m = 0.0;
    ++d;
  }
  return lat ? fmt("%02d%010.7f,%c", d, m, hemi) : fmt("%03d%010.7f,%c", d, m, hemi);
}
}  // namespace

NmeaQuality parse_nmea_quality(std::string_view name) {
  if (name == "none") return NmeaQuality::kNone;
  if (name == "gps") return NmeaQuality::kGps;
  if (name == "dgps") return NmeaQuality::kDgps;
  if (name == "rtk_float") return NmeaQuality::kRtkFloat;
  if (name == "rtk_fixed") return NmeaQuality::kRtkFixed;
  throw std::invalid_argument("unknown fix quality \"" + std::string(name) +
                              "\" (none, gps, dgps, rtk_float, rtk_fixed)");
}

double default_sigma_m(NmeaQuality q) {
  switch (q) {
    case NmeaQuality::kRtkFixed: return 0.02;
    case NmeaQuality::kRtkFloat: return 0.20;
    case NmeaQuality::kDgps: return 0.50;
    case NmeaQuality::kGps: return 2.0;
    case NmeaQuality::kNone: return 0.0;
  }
  return 0.0;
}

uint8_t nmea_checksum(std::string_view body) {
  uint8_t c = 0;
  for (char ch : body) c ^= static_cast<uint8_t>(ch);
  return c;
}

std::string nmea_sentence(std::string_view body) {
  return "$" + std::string(body) + fmt("*%02X\r\n", nmea_checksum(body));
}

NmeaWriter::NmeaWriter(NmeaConfig config) : config_(std::move(config)), rng_(config_.seed) {
  if (!(config_.rate_hz > 0.0 && config_.rate_hz <= 20.0))
    throw std::invalid_argument("nmea: rate_hz must be in (0, 20] Hz");
  for (std::size_t i = 1; i < config_.script.size(); ++i)
    if (config_.script[i].t_s < config_.script[i - 1].t_s)
      throw std::invalid_argument("nmea: the quality script must be sorted by time");
}

NmeaQuality NmeaWriter::quality_at(double t_s) const {
  NmeaQuality q = config_.quality;
  for (const auto& s : config_.script)
    if (t_s >= s.t_s) q = s.quality;
  return q;
}

double NmeaWriter::sigma_at(double t_s) const {
  NmeaQuality q = config_.quality;
  double sigma = config_.sigma_m;
  for (const auto& s : config_.script)
    if (t_s >= s.t_s) {
      q = s.quality;
      sigma = s.sigma_m;
    }
  return sigma >= 0.0 ? sigma : default_sigma_m(q);
}

std::string NmeaWriter::update(const TruePose& pose) {
  if (pose.t_s + 1e-9 < next_t_s_) return {};
  std::string out = epoch(pose);
  ++epochs_;
  // The next epoch on the rate's grid, not drifting with the caller's step.
  next_t_s_ = std::floor(pose.t_s * config_.rate_hz + 1e-6 + 1.0) / config_.rate_hz;
  return out;
}

std::string NmeaWriter::epoch(const TruePose& pose) {
  const NmeaQuality q = quality_at(pose.t_s);
  const double sigma = sigma_at(pose.t_s);
  const double north = sigma * normal_(rng_), east = sigma * normal_(rng_);
  const double lat = pose.lat_deg + north / kEarthRadiusM * 180.0 / std::numbers::pi;
  const double lon = pose.lon_deg + east / (kEarthRadiusM * std::cos(pose.lat_deg * std::numbers::pi / 180.0)) *
                                        180.0 / std::numbers::pi;

  // UTC time of day (centiseconds) and date of the epoch.
  const double t_utc = static_cast<double>(config_.start_utc_s) + pose.t_s;
  const auto whole = static_cast<std::time_t>(std::floor(t_utc));
  const int cs = std::clamp(static_cast<int>(std::lround((t_utc - std::floor(t_utc)) * 100.0)), 0, 99);
  std::tm tm{};
  gmtime_r(&whole, &tm);
  const std::string hms = fmt("%02d%02d%02d.%02d", tm.tm_hour, tm.tm_min, tm.tm_sec, cs);
  const std::string date = fmt("%02d%02d%02d", tm.tm_mday, tm.tm_mon + 1, tm.tm_year % 100);

  double track = std::fmod(pose.track_deg, 360.0);
  if (track < 0) track += 360.0;
  const double knots = pose.speed_mps * kKnotsPerMps, kmh = pose.speed_mps * 3.6;
  std::string out;
  if (q == NmeaQuality::kNone) {
    // What a receiver sends without a fix: empty fields, status V, quality 0.
    out += nmea_sentence("GPRMC," + hms + ",V,,,,,,," + date + ",,,N");
    out += nmea_sentence("GPGGA," + hms + ",,,,,0,00,99.9,,M,,M,,");
    out += nmea_sentence("GPVTG,,T,,M,,N,,K,N");
    return out;
  }
  const char mode = q == NmeaQuality::kRtkFixed ? 'R' : q == NmeaQuality::kRtkFloat ? 'F'
                    : q == NmeaQuality::kDgps  ? 'D' : 'A';
  const std::string pos = angle(lat, true) + "," + angle(lon, false);
  // HDOP 0.9 with 14 satellites: a clear sky; the quality is in the indicator and GST.
  const double sd = std::max(sigma, 0.001);
  out += nmea_sentence(fmt("GPGST,%s,%.3f,%.3f,%.3f,0.0,%.3f,%.3f,%.3f", hms.c_str(), sd, sd, sd, sd, sd,
                           2.0 * sd));
  out += nmea_sentence(fmt("GPRMC,%s,A,%s,%.3f,%.2f,%s,,,%c", hms.c_str(), pos.c_str(), knots, track,
                           date.c_str(), mode));
  out += nmea_sentence(fmt("GPGGA,%s,%s,%d,14,0.9,10.000,M,46.000,M,%s,%s", hms.c_str(), pos.c_str(),
                           static_cast<int>(q), q == NmeaQuality::kGps ? "" : "1.0",
                           q == NmeaQuality::kGps ? "" : "0001"));
  out += nmea_sentence(fmt("GPVTG,%.2f,T,,M,%.3f,N,%.3f,K,%c", track, knots, kmh, mode));
  return out;
}

}  // namespace spray::sim
