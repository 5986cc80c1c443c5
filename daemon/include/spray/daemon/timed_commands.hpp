#pragma once
// Time-tagged commands: "these sections at time T" and "this target rate from time T". The loop
// holds each until T − lead, then applies it as the plain command, so that the section valves
// pass half travel at T (the section-change compensation pre-positioning the return valve before
// that), and the pressure move is centred on T. Time base: the loop's clock in ns (CLOCK_MONOTONIC
// on the vehicle, simulated time in --sim); a task controller on another host sends
// CLOCK_REALTIME ns, synchronised by chrony/PTP, converted on receipt (docs/field-job.md).
// Pure and allocation-free: a fixed-capacity queue sorted by release time.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "spray/control/setpoint.hpp"
#include "spray/control/valve_map.hpp"
#include "spray/daemon/section_mask.hpp"

namespace spray::daemon {

// How long before T the loop must act: for sections, from the request to the valves' half
// travel; for the rate, from the request until the pressure is half-way. The valves branch's
// ControlLoop query (section_lead_open_s / section_lead_close_s) implements this for sections;
// until then ConfigLeadProvider estimates it from the configuration.
class LeadProvider {
 public:
  virtual ~LeadProvider() = default;
  virtual double section_lead_s(SectionMask from, SectionMask to) const noexcept = 0;
  virtual double rate_lead_s(double rate_from, double rate_to, double speed_mps,
                             double open_nozzles) const noexcept = 0;
};

struct ConfigLeadParams {
  bool compensation = true;
  double max_lead_s = 0.4;        // [section_compensation] max_lead_s: the longest hold-back
  double section_switch_s = 0.0;  // the section valves' travel (half of it to half open)
  double delay_raise_s = 0.1, delay_lower_s = 0.2;  // the valve's dead time each way
  double command_latency_s = 0.0;  // the section command's way to the node (sent at once: 0)
  double dds_latency_s = 0.01;     // budget for a command's way over DDS (added to what Status says)
  // The rate's valve move on the model: angle map + balance, full-drive speed.
  bool has_angle_map = false;
  control::ValveMapParams map{};
  control::SectionBalanceParams balance{};
  double full_drive_deg_per_s = 15.9;
};

class ConfigLeadProvider final : public LeadProvider {
 public:
  ConfigLeadProvider(const ConfigLeadParams& p, const control::SetpointCalculator& setpoint)
      : p_(p), setpoint_(setpoint), map_(p.map), balance_(p.balance) {}
  // Compensation's longest hold-back (it may hold less: then the switch lands early by the
  // difference) + half the valves' travel + the command latency.
  double section_lead_s(SectionMask, SectionMask) const noexcept override {
    return (p_.compensation ? p_.max_lead_s : 0.0) + 0.5 * std::max(0.0, p_.section_switch_s) +
           p_.command_latency_s;
  }
  // Dead time + half the full-drive travel between the two pressures (on the model).
  double rate_lead_s(double rate_from, double rate_to, double speed, double n) const noexcept override {
    const double p0 = setpoint_.compute(rate_from, speed).p_set_bar;
    const double p1 = setpoint_.compute(rate_to, speed).p_set_bar;
    const double delay = p1 >= p0 ? p_.delay_raise_s : p_.delay_lower_s;
    return delay + 0.5 * travel_s(p0, p1, n);
  }
  // The hydraulic floor of a rate change: dead time + the whole full-drive travel (on the model).
  double hydraulic_floor_s(double rate_from, double rate_to, double speed, double n) const noexcept {
    const double p0 = setpoint_.compute(rate_from, speed).p_set_bar;
    const double p1 = setpoint_.compute(rate_to, speed).p_set_bar;
    return (p1 >= p0 ? p_.delay_raise_s : p_.delay_lower_s) + travel_s(p0, p1, n);
  }
  // field job: the full-drive travel alone (no dead time) between the pressures of two rates.
  double rate_travel_s(double rate_from, double rate_to, double speed, double n) const noexcept {
    return travel_s(setpoint_.compute(rate_from, speed).p_set_bar, setpoint_.compute(rate_to, speed).p_set_bar, n);
  }
  // Full-drive valve travel between two pressures with n nozzles open, s (0 without a map).
  double travel_s(double p0, double p1, double n) const noexcept {
    if (!p_.has_angle_map || !(p_.full_drive_deg_per_s > 0.0)) return 0.0;
    const double x0 = map_.angle_deg(balance_.nominal_pressure_bar(p0, n));
    const double x1 = map_.angle_deg(balance_.nominal_pressure_bar(p1, n));
    const double t = std::abs(x1 - x0) / p_.full_drive_deg_per_s;
    return std::isfinite(t) ? t : 0.0;
  }
  const ConfigLeadParams& params() const noexcept { return p_; }

 private:
  ConfigLeadParams p_;
  const control::SetpointCalculator& setpoint_;
  control::ValveMap map_;
  control::SectionBalance balance_;
};

struct TimedCommand {
  enum class Kind : uint8_t { Sections, TargetRate };
  Kind kind = Kind::Sections;
  int64_t at_ns = 0;       // T, loop time
  int64_t release_ns = 0;  // T − lead, set by the queue
  SectionMask mask = 0;
  double rate_lpha = 0.0;
  uint32_t sequence = 0;
  bool timed = false;      // the loop has set its exact release (ControlLoop's probe)
  bool direct = false;     // too late for its compensation plan: switched at once on release
};

template <std::size_t N = 64>
class TimedCommandQueue {
 public:
  // False when full (the command is refused). A release time already past is released next.
  bool push(TimedCommand c, int64_t lead_ns) noexcept {
    if (n_ == N) return false;
    c.release_ns = c.at_ns - lead_ns;
    std::size_t i = n_;
    while (i > 0 && q_[i - 1].release_ns > c.release_ns) {
      q_[i] = q_[i - 1];
      --i;
    }
    q_[i] = c;
    ++n_;
    return true;
  }
  // The next command due at now_ns, if any (earliest release first).
  bool pop_due(int64_t now_ns, TimedCommand& out) noexcept {
    if (n_ == 0 || q_[0].release_ns > now_ns) return false;
    out = q_[0];
    std::copy(q_.begin() + 1, q_.begin() + static_cast<std::ptrdiff_t>(n_), q_.begin());
    --n_;
    return true;
  }
  // Latest release among queued commands of `kind` due before at_ns (INT64_MIN: none): a full
  // section mask must not overtake an earlier one.
  int64_t latest_release_before(TimedCommand::Kind kind, int64_t at_ns) const noexcept {
    int64_t r = INT64_MIN;
    for (std::size_t i = 0; i < n_; ++i)
      if (q_[i].kind == kind && q_[i].at_ns < at_ns) r = std::max(r, q_[i].release_ns);
    return r;
  }
  // Earliest release among queued commands of `kind` due before at_ns (INT64_MAX: none): what a
  // command whose own release came first must wait for, to keep the masks in the order of T.
  int64_t earliest_release_before(TimedCommand::Kind kind, int64_t at_ns) const noexcept {
    int64_t r = INT64_MAX;
    for (std::size_t i = 0; i < n_; ++i)
      if (q_[i].kind == kind && q_[i].at_ns < at_ns) r = std::min(r, q_[i].release_ns);
    return r;
  }
  // The mask of the queued command of `kind` due last before at_ns (`otherwise`: none).
  SectionMask latest_mask_before(TimedCommand::Kind kind, int64_t at_ns, SectionMask otherwise) const noexcept {
    int64_t best = INT64_MIN;
    for (std::size_t i = 0; i < n_; ++i)
      if (q_[i].kind == kind && q_[i].at_ns < at_ns && q_[i].at_ns > best) best = q_[i].at_ns, otherwise = q_[i].mask;
    return otherwise;
  }
  // A task controller corrects a mask it sent by sending another for the same T (within
  // tolerance_ns): the queued ones of `kind` for that T go. Returns how many.
  std::size_t erase_at(TimedCommand::Kind kind, int64_t at_ns, int64_t tolerance_ns) noexcept {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      const int64_t d = q_[i].at_ns - at_ns;
      if (q_[i].kind == kind && d <= tolerance_ns && d >= -tolerance_ns) continue;
      q_[kept++] = q_[i];
    }
    const std::size_t erased = n_ - kept;
    n_ = kept;
    return erased;
  }
  // The operator wins: sections switched off by a plain command stay off in the queued section
  // masks (a task controller's next command knows it; these were sent before it did).
  void switch_off_sections(SectionMask off) noexcept {
    for (std::size_t i = 0; i < n_; ++i)
      if (q_[i].kind == TimedCommand::Kind::Sections) q_[i].mask &= ~off;
  }
  std::size_t size() const noexcept { return n_; }
  void clear() noexcept { n_ = 0; }

 private:
  std::array<TimedCommand, N> q_{};
  std::size_t n_ = 0;
};

}  // namespace spray::daemon
