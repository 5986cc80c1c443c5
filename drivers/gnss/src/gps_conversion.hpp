#pragma once
// libgps's report to a GnssFix (separate from the socket so tests feed it gps_unpack output).
#include <gps.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "spray/gnss/gnss_fix.hpp"

namespace spray::gnss::detail {

inline FixQuality quality_from_status(int status, int mode) {
  if (mode < MODE_2D) return FixQuality::kNone;
  switch (status) {
    case STATUS_FIX: return FixQuality::kGps;
    case STATUS_DGPS_FIX: return FixQuality::kDgps;
    case STATUS_RTK_FIX: return FixQuality::kRtkFixed;
    case STATUS_RTK_FLT: return FixQuality::kRtkFloat;
    case STATUS_NO_FIX: return FixQuality::kGps;  // gpsd leaves status unset for a plain NMEA fix
    default: return FixQuality::kNone;            // dead reckoning, time only, simulated
  }
}

// A TPV report (MODE_SET in set) as a fix; nullopt for other reports (SKY, GST, VERSION...).
inline std::optional<GnssFix> fix_from_report(gps_mask_t set, const gps_fix_t& f) {
  if ((set & MODE_SET) == 0) return std::nullopt;
  GnssFix out;
  out.mode = static_cast<FixMode>(std::clamp(f.mode, 0, 3));
  out.quality = quality_from_status(f.status, f.mode);
  if ((set & TIME_SET) != 0)
    out.time_ns = static_cast<int64_t>(f.time.tv_sec) * 1'000'000'000 + f.time.tv_nsec;
  out.lat_deg = f.latitude;
  out.lon_deg = f.longitude;
  out.speed_mps = f.speed;
  out.track_deg = f.track;
  out.eph_m = f.eph;
  return out;
}

// The receiver's own error estimate (GST, 1 sigma): gpsd's TPV eph is HDOP x a fixed UERE, which
// says nothing of RTK. Returns the 2D sigma, or NaN when the report is not a GST.
inline double eph_from_gst(gps_mask_t set, const gst_t& g) {
  if ((set & GST_SET) == 0) return std::nan("");
  return std::hypot(g.lat_err_deviation, g.lon_err_deviation);
}

}  // namespace spray::gnss::detail
