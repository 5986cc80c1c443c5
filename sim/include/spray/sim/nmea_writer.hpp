#pragma once
// NMEA 0183 from the simulator's true position: what a GNSS receiver on the vehicle would send,
// with the configured noise, fix rate and fix-quality script. Each epoch is GST (eph as lat/lon
// sigma, first so that gpsd has it when the epoch's TPV goes out), RMC, GGA and VTG, the set gpsd needs for a TPV with time, position, speed, track,
// quality and eph. Pure and deterministic for a seed: strings out, no files or clocks.
#include <cstdint>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace spray::sim {

// Values are the GGA quality indicator.
enum class NmeaQuality : uint8_t { kNone = 0, kGps = 1, kDgps = 2, kRtkFixed = 4, kRtkFloat = 5 };

// "none" | "gps" | "dgps" | "rtk_float" | "rtk_fixed"; throws std::invalid_argument otherwise.
NmeaQuality parse_nmea_quality(std::string_view name);
// 1-sigma horizontal noise for a quality when the config gives none: RTK fixed 2 cm, RTK float
// 20 cm, DGPS 50 cm, GPS 2 m (typical receiver data sheets).
double default_sigma_m(NmeaQuality q);

// From t_s (inclusive) on, the receiver reports this quality (until the next entry).
struct QualityStep {
  double t_s = 0.0;
  NmeaQuality quality = NmeaQuality::kRtkFixed;
  double sigma_m = -1.0;  // < 0: default_sigma_m(quality)
};

struct NmeaConfig {
  double rate_hz = 10.0;
  NmeaQuality quality = NmeaQuality::kRtkFixed;  // before the script's first step
  double sigma_m = -1.0;                         // < 0: default_sigma_m(quality)
  std::vector<QualityStep> script;               // sorted by t_s
  int64_t start_utc_s = 1'777'629'600;           // 2026-05-01 10:00:00 UTC: the epoch of t = 0
  uint64_t seed = 1;
};

// One true state of the antenna.
struct TruePose {
  double t_s = 0.0;  // simulated time since the start
  double lat_deg = 0.0, lon_deg = 0.0;
  double speed_mps = 0.0;
  double track_deg = 0.0;  // course over ground, from true north
};

// "$" body "*" checksum "\r\n".
std::string nmea_sentence(std::string_view body);
uint8_t nmea_checksum(std::string_view body);

class NmeaWriter {
 public:
  explicit NmeaWriter(NmeaConfig config);  // throws std::invalid_argument on a bad config

  // The sentences of the epoch at pose.t_s (noise added), or "" when no epoch is due since the
  // last one (the fix rate). Feed it every simulator step.
  std::string update(const TruePose& pose);
  NmeaQuality quality_at(double t_s) const;
  double sigma_at(double t_s) const;
  uint64_t epochs() const { return epochs_; }

 private:
  std::string epoch(const TruePose& pose);

  NmeaConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double next_t_s_ = 0.0;
  uint64_t epochs_ = 0;
};

}  // namespace spray::sim
