#include "spray/gnss/gnss_fix.hpp"

namespace spray::gnss {

std::optional<FixQuality> parse_fix_quality(std::string_view name) {
  if (name == "gps") return FixQuality::kGps;
  if (name == "dgps") return FixQuality::kDgps;
  if (name == "rtk_float" || name == "float") return FixQuality::kRtkFloat;
  if (name == "rtk_fixed" || name == "rtk") return FixQuality::kRtkFixed;
  return std::nullopt;
}

std::string_view fix_quality_name(FixQuality q) {
  switch (q) {
    case FixQuality::kNone: return "none";
    case FixQuality::kGps: return "gps";
    case FixQuality::kDgps: return "dgps";
    case FixQuality::kRtkFloat: return "rtk_float";
    case FixQuality::kRtkFixed: return "rtk_fixed";
  }
  return "none";
}

FixQuality quality_from_gga(int indicator) {
  switch (indicator) {
    case 1: return FixQuality::kGps;
    case 2: return FixQuality::kDgps;
    case 4: return FixQuality::kRtkFixed;
    case 5: return FixQuality::kRtkFloat;
    default: return FixQuality::kNone;  // 0 invalid, 3 PPS, 6 dead reckoning, 7 manual, 8 sim
  }
}

int gga_indicator(FixQuality q) {
  switch (q) {
    case FixQuality::kNone: return 0;
    case FixQuality::kGps: return 1;
    case FixQuality::kDgps: return 2;
    case FixQuality::kRtkFixed: return 4;
    case FixQuality::kRtkFloat: return 5;
  }
  return 0;
}

}  // namespace spray::gnss
