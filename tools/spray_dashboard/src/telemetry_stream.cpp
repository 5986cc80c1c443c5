#include "spray/dashboard/telemetry_stream.hpp"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <iterator>
#include <stdexcept>

#include "spray/dds/sample_conversion.hpp"

namespace spray::dashboard {
namespace {

constexpr int64_t kJumpNs = 1'000'000'000;

void num(std::string& out, const char* key, double v) {
  if (std::isfinite(v))
    fmt::format_to(std::back_inserter(out), "\"{}\":{:.6g},", key, v);
  else
    fmt::format_to(std::back_inserter(out), "\"{}\":null,", key);
}

}  // namespace

StreamDecimator::StreamDecimator(double rate_hz) : rate_hz_(rate_hz) {
  if (!(rate_hz > 0.0 && rate_hz <= 1000.0))
    throw std::invalid_argument(fmt::format("stream rate {} Hz: must be in (0, 1000]", rate_hz));
  period_ns_ = static_cast<int64_t>(std::llround(1e9 / rate_hz));
}

bool StreamDecimator::pass(int64_t t_ns) noexcept {
  // Half a daemon period of slack: at 100 Hz in, 50 Hz out, every other sample passes even when
  // the sample times jitter by a few microseconds.
  const int64_t slack = period_ns_ / 4;
  if (!started_ || t_ns < due_ns_ - period_ns_ - kJumpNs || t_ns > due_ns_ + kJumpNs) {
    started_ = true;
    due_ns_ = t_ns + period_ns_;
    return true;
  }
  if (t_ns + slack < due_ns_) return false;
  due_ns_ += period_ns_;
  if (due_ns_ + slack <= t_ns) due_ns_ = t_ns + period_ns_;  // fell behind: no burst
  return true;
}

void DoseTracker::add(const spray_rig_Telemetry& t) noexcept {
  if (!started_ || t.t_ns <= last_t_ns_ || t.t_ns - last_t_ns_ > kJumpNs) {
    started_ = true;  // first sample, or a gap: nothing to integrate across it
    last_t_ns_ = t.t_ns;
    return;
  }
  const double dt = static_cast<double>(t.t_ns - last_t_ns_) * 1e-9;
  last_t_ns_ = t.t_ns;
  const int open = std::popcount(t.sections_cmd_mask);
  const double v = t.speed_mps;
  if (open == 0 || !(t.target_rate_lpha > 0.0) || !std::isfinite(t.applied_rate_lpha) ||
      !std::isfinite(v) || v <= 0.0)
    return;
  applied_ += t.applied_rate_lpha * v * open * dt;
  target_ += t.target_rate_lpha * v * open * dt;
  sprayed_m_ += v * dt;
}

double DoseTracker::error_pct() const noexcept {
  return valid() ? (applied_ - target_) / target_ * 100.0 : 0.0;
}

std::string telemetry_frame_json(const spray_rig_Telemetry& t, const DoseTracker& dose) {
  std::string out;
  out.reserve(448);
  out += '{';
  fmt::format_to(std::back_inserter(out), "\"t\":{:.6f},", static_cast<double>(t.t_ns) * 1e-9);
  num(out, "p", t.p_filt_bar);
  num(out, "p_raw", t.p_raw_bar);
  num(out, "p_set", t.p_set_bar);
  num(out, "v", t.speed_mps);
  num(out, "rate", t.applied_rate_lpha);
  num(out, "rate_target", t.target_rate_lpha);
  num(out, "u", t.valve_cmd_v);
  if (dose.valid())
    num(out, "dose_err_pct", dose.error_pct());
  else
    out += "\"dose_err_pct\":null,";
  fmt::format_to(std::back_inserter(out),
                 "\"sections\":\"{:#x}\",\"sections_fb\":\"{:#x}\",\"faults\":{},\"state\":{},\"sp_status\":{},",
                 t.sections_cmd_mask, t.sections_fb_mask, t.active_faults, unsigned{t.state},
                 unsigned{t.setpoint_status});
  // Controller names are identifiers from the config (letters, digits, '-', '_'): no escaping
  // needed, but anything else is dropped rather than trusted into JSON.
  out += "\"ctl\":\"";
  for (char c : daemon::bounded_view(t.controller, sizeof t.controller))
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
        c == '_')
      out += c;
  out += "\"}";
  return out;
}

}  // namespace spray::dashboard
