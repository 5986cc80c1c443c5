#pragma once
// What the dashboard derives from the Telemetry topic, on its DDS thread: the browser's decimated
// stream, an estimate of the dose error so far, and the JSON of one stream frame. Pure: sample
// times are given, nothing here knows about DDS entities, HTTP or threads.
#include <cstdint>
#include <string>

#include "spray_rig.h"

namespace spray::dashboard {

// Passes one sample per period, judged by the sample's own t_ns (the daemon publishes ~100 Hz;
// a browser needs 25-50). A jump backwards or forwards by more than a second (another daemon run,
// a long outage) restarts the grid instead of bursting or starving.
class StreamDecimator {
 public:
  explicit StreamDecimator(double rate_hz);  // throws std::invalid_argument outside (0, 1000]
  bool pass(int64_t t_ns) noexcept;
  double rate_hz() const noexcept { return rate_hz_; }

 private:
  double rate_hz_;
  int64_t period_ns_;
  int64_t due_ns_ = 0;
  bool started_ = false;
};

// Dose error so far, (applied - target) / target, as the daemon's metrics define it but
// estimated from what Telemetry carries: the applied rate (from the filtered pressure) and the
// target rate, each times speed and open boom width, integrated over sample time. The width is
// the count of commanded sections (Rig A's and Rig B's sections are equal); the daemon's own
// figure uses the simulator's true flow, so this is the operator's estimate, not the benchmark.
class DoseTracker {
 public:
  void add(const spray_rig_Telemetry& t) noexcept;
  void reset() noexcept { *this = DoseTracker{}; }
  bool valid() const noexcept { return target_ > 0.0; }
  double error_pct() const noexcept;  // 0 until valid()
  double sprayed_m() const noexcept { return sprayed_m_; }

 private:
  int64_t last_t_ns_ = 0;
  bool started_ = false;
  double applied_ = 0, target_ = 0, sprayed_m_ = 0;
};

// One SSE frame's data: a compact JSON object of the fields the page draws (names in
// web/app.js). Non-finite numbers become null (JSON has no NaN).
std::string telemetry_frame_json(const spray_rig_Telemetry& t, const DoseTracker& dose);

}  // namespace spray::dashboard
