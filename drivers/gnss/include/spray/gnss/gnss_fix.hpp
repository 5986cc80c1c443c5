#pragma once
// One GNSS fix as gpsd reports it, in plain types (no libgps in users' headers).
#include <cstdint>
#include <optional>
#include <string_view>

namespace spray::gnss {

// Ordered: a higher value is a better fix. RTK float is better than DGPS (dm against m).
enum class FixQuality : uint8_t { kNone = 0, kGps = 1, kDgps = 2, kRtkFloat = 3, kRtkFixed = 4 };

enum class FixMode : uint8_t { kNotSeen = 0, kNoFix = 1, k2d = 2, k3d = 3 };

struct GnssFix {
  int64_t time_ns = 0;       // the receiver's UTC time of the fix (Unix ns), 0 when unknown
  FixMode mode = FixMode::kNotSeen;
  FixQuality quality = FixQuality::kNone;
  double lat_deg = 0.0;      // WGS84, valid when has_position()
  double lon_deg = 0.0;
  double speed_mps = 0.0;    // speed over ground, NaN when not reported
  double track_deg = 0.0;    // course over ground from true north, NaN when not reported
  double eph_m = 0.0;        // horizontal position error, m: the receiver's GST 1-sigma when it
                             // sends GST, else gpsd's (HDOP-based) eph; NaN when not reported

  bool has_position() const { return mode >= FixMode::k2d && quality != FixQuality::kNone; }
};

// "gps" | "dgps" | "rtk_float" (or "float") | "rtk_fixed" (or "rtk", the job file's names);
// nullopt when unknown.
std::optional<FixQuality> parse_fix_quality(std::string_view name);
std::string_view fix_quality_name(FixQuality q);  // "none", "gps", ...

// The NMEA GGA quality indicator (0 none, 1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float) to FixQuality.
FixQuality quality_from_gga(int indicator);
int gga_indicator(FixQuality q);

}  // namespace spray::gnss
