#include "spray/gnss/gnss_monitor.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::gnss {

std::string_view gnss_state_name(GnssState s) {
  switch (s) {
    case GnssState::kOk: return "ok";
    case GnssState::kWarning: return "warning";
    case GnssState::kHolding: return "holding";
    case GnssState::kClosed: return "closed";
  }
  return "closed";
}

std::string_view gnss_reason_name(GnssReason r) {
  switch (r) {
    case GnssReason::kNone: return "none";
    case GnssReason::kNoFixYet: return "no_fix_yet";
    case GnssReason::kNoFix: return "no_fix";
    case GnssReason::kStale: return "stale";
    case GnssReason::kQualityBelow: return "quality_below";
    case GnssReason::kEphHigh: return "eph_high";
    case GnssReason::kQualityDegraded: return "quality_degraded";
  }
  return "none";
}

GnssMonitor::GnssMonitor(const MonitorConfig& config) : config_(config) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("gnss monitor: " + what); };
  if (config.required == FixQuality::kNone) bad("required quality must be gps, dgps, rtk_float or rtk_fixed");
  if (!(config.hold_distance_m >= 0.0 && config.hold_distance_m <= 100.0))
    bad("hold_distance_m must be in 0..100 m");
  if (!(config.fix_timeout_s > 0.0 && config.fix_timeout_s <= 10.0)) bad("fix_timeout_s must be in (0, 10] s");
  if (!(config.warn_eph_m > 0.0)) bad("warn_eph_m must be > 0 m");
  if (config.restore_fixes < 1 || config.restore_fixes > 100) bad("restore_fixes must be in 1..100");
}

double GnssMonitor::hold_left_m() const {
  if (state_ == GnssState::kClosed) return 0.0;
  if (state_ == GnssState::kHolding)
    return std::max(0.0, config_.hold_distance_m - (odometer_m_ - lost_at_m_));
  return config_.hold_distance_m;
}

void GnssMonitor::lose(double odometer_m, GnssReason why) {
  good_run_ = 0;
  if (!fault()) {
    state_ = GnssState::kHolding;
    lost_at_m_ = odometer_m;
    ++faults_;
  }
  reason_ = why;
  advance_hold(odometer_m);
}

void GnssMonitor::advance_hold(double odometer_m) {
  odometer_m_ = odometer_m;
  if (state_ == GnssState::kHolding && odometer_m - lost_at_m_ >= config_.hold_distance_m)
    state_ = GnssState::kClosed;
}

void GnssMonitor::on_fix(double t_s, double odometer_m, const GnssFix& fix) {
  odometer_m_ = odometer_m;
  if (!fix.has_position() || !std::isfinite(fix.lat_deg) || !std::isfinite(fix.lon_deg)) {
    lose(odometer_m, GnssReason::kNoFix);
    return;
  }
  if (fix.quality < config_.required) {
    lose(odometer_m, GnssReason::kQualityBelow);
    return;
  }
  have_fix_time_ = true;
  last_good_t_s_ = t_s;
  if (fault()) {
    if (++good_run_ < config_.restore_fixes) {
      advance_hold(odometer_m);
      return;
    }
    good_run_ = 0;
  }
  if (fix.quality > best_) best_ = fix.quality;
  if (std::isfinite(fix.eph_m) && fix.eph_m > config_.warn_eph_m) {
    state_ = GnssState::kWarning;
    reason_ = GnssReason::kEphHigh;
  } else if (fix.quality < best_) {
    state_ = GnssState::kWarning;
    reason_ = GnssReason::kQualityDegraded;
  } else {
    state_ = GnssState::kOk;
    reason_ = GnssReason::kNone;
  }
}

void GnssMonitor::tick(double t_s, double odometer_m) {
  if (position_usable() && have_fix_time_ && t_s - last_good_t_s_ > config_.fix_timeout_s) {
    lose(odometer_m, GnssReason::kStale);
    return;
  }
  advance_hold(odometer_m);
}

}  // namespace spray::gnss
