#pragma once
// A gpsd client through libgps: connects, watches JSON reports, turns each TPV into a GnssFix and
// reconnects (with a back-off) when gpsd goes away. Not real-time; one thread; blocking waits.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "spray/gnss/gnss_fix.hpp"

namespace spray::gnss {

class GpsdClient {
 public:
  struct Options {
    std::string host = "localhost";
    std::string port = "2947";  // gpsd's default port
    std::chrono::milliseconds reconnect_min{200};
    std::chrono::milliseconds reconnect_max{2000};
    // A GST report (the receiver's 1-sigma lat/lon error) this recent replaces the TPV's eph.
    std::chrono::milliseconds gst_max_age{300};
  };

  explicit GpsdClient(Options options);
  ~GpsdClient();
  GpsdClient(const GpsdClient&) = delete;
  GpsdClient& operator=(const GpsdClient&) = delete;

  // Waits up to timeout for the next TPV report; nullopt on timeout, or while disconnected (a
  // reconnect is tried when its back-off has passed). Never throws on gpsd loss.
  std::optional<GnssFix> poll(std::chrono::milliseconds timeout);

  bool connected() const;
  uint32_t connects() const { return connects_; }      // successful connects, the first included
  uint32_t disconnects() const { return disconnects_; }
  const std::string& last_error() const { return last_error_; }

 private:
  bool try_connect();
  void drop(const std::string& why);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  Options options_;
  uint32_t connects_ = 0, disconnects_ = 0;
  std::chrono::milliseconds backoff_;
  std::chrono::steady_clock::time_point next_try_{};
  std::string last_error_;
  double gst_eph_m_ = 0.0;
  std::chrono::steady_clock::time_point gst_at_{};
};

}  // namespace spray::gnss
