#pragma once
// Is the position good enough to switch sections on? A pure state machine over fixes, a time and
// an odometer the host injects (no clock, no I/O), so the same rule runs live and in tests.
//
// The rule:
//  - a fix that meets the job's required quality, with eph <= warn_eph_m and no worse than the
//    best quality seen so far: kOk;
//  - a fix that meets the requirement but has eph above warn_eph_m, or a lower quality than the
//    best seen (RTK fixed -> RTK float with float required): kWarning, sections still follow it;
//  - no fix, a fix below the requirement, or no fix for fix_timeout_s: kHolding, the sections
//    keep their state for at most hold_distance_m of travel (odometer), then kClosed (all off);
//  - restore_fixes consecutive good fixes end kHolding / kClosed: back to kOk / kWarning.
#include <cstdint>
#include <string_view>

#include "spray/gnss/gnss_fix.hpp"

namespace spray::gnss {

struct MonitorConfig {
  FixQuality required = FixQuality::kRtkFixed;
  double hold_distance_m = 2.0;  // travel on a lost fix before every section closes
  double fix_timeout_s = 0.5;    // no fix for this long = lost (5 fixes at 10 Hz)
  double warn_eph_m = 0.10;      // a usable fix above this eph warns
  int restore_fixes = 3;         // consecutive good fixes before resuming
};

enum class GnssState : uint8_t { kOk = 0, kWarning = 1, kHolding = 2, kClosed = 3 };

enum class GnssReason : uint8_t {
  kNone = 0,         // kOk
  kNoFixYet,         // nothing received since start
  kNoFix,            // the receiver reports no fix
  kStale,            // no fix for fix_timeout_s (gpsd or the receiver gone)
  kQualityBelow,     // fix quality below the requirement
  kEphHigh,          // warning: eph above warn_eph_m
  kQualityDegraded,  // warning: lower quality than the best seen, still meeting the requirement
};

std::string_view gnss_state_name(GnssState s);    // "ok", "warning", "holding", "closed"
std::string_view gnss_reason_name(GnssReason r);  // "none", "no_fix_yet", "no_fix", ...

class GnssMonitor {
 public:
  explicit GnssMonitor(const MonitorConfig& config);  // throws std::invalid_argument on a bad config

  // A fix received at host time t_s with the vehicle's odometer at odometer_m.
  void on_fix(double t_s, double odometer_m, const GnssFix& fix);
  // Between fixes: ages the last fix and advances the hold distance.
  void tick(double t_s, double odometer_m);

  GnssState state() const { return state_; }
  GnssReason reason() const { return reason_; }
  // Sections may follow the planner (kOk, kWarning).
  bool position_usable() const { return state_ == GnssState::kOk || state_ == GnssState::kWarning; }
  // kHolding or kClosed: the GNSS fault is active.
  bool fault() const { return state_ == GnssState::kHolding || state_ == GnssState::kClosed; }
  // Travel left before the sections close (kHolding), 0 when closed, the full distance otherwise.
  double hold_left_m() const;
  const MonitorConfig& config() const { return config_; }
  uint32_t faults() const { return faults_; }  // times the fault became active

 private:
  void lose(double odometer_m, GnssReason why);
  void advance_hold(double odometer_m);

  MonitorConfig config_;
  GnssState state_ = GnssState::kClosed;
  GnssReason reason_ = GnssReason::kNoFixYet;
  bool have_fix_time_ = false;
  double last_good_t_s_ = 0.0;
  double lost_at_m_ = 0.0;
  double odometer_m_ = 0.0;
  int good_run_ = 0;
  FixQuality best_ = FixQuality::kNone;
  uint32_t faults_ = 0;
};

}  // namespace spray::gnss
