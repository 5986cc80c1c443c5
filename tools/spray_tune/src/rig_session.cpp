#include "spray/tune/rig_session.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "spray/can/socketcan_bus.hpp"
#include "spray/can/virtual_can_bus.hpp"
#include "spray/daemon/clock.hpp"
#include "spray/sim/sim_world.hpp"

namespace spray::tune {

const char* to_string(AbortReason r) noexcept {
  switch (r) {
    case AbortReason::None: return "none";
    case AbortReason::NoPressure: return "no_pressure";
    case AbortReason::PressureStale: return "pressure_stale";
    case AbortReason::PressureInvalid: return "pressure_invalid";
    case AbortReason::OverPressure: return "over_pressure";
    case AbortReason::ValveHeartbeatLost: return "valve_heartbeat_lost";
  }
  return "?";
}

SafetyLimits safety_limits(const daemon::RigConfig& cfg) {
  SafetyLimits l;
  l.soft_limit_bar = cfg.supervisor.soft_limit_bar;
  l.soft_limit_ns = cfg.supervisor.soft_limit_ns;
  l.pressure_stale_ns = int64_t{cfg.io.pressure.stale_after_ms} * 1'000'000;
  l.valve_heartbeat_ns = cfg.supervisor.valve_heartbeat_timeout_ns;
  l.startup_ns = cfg.supervisor.startup_grace_ns;
  return l;
}

AbortReason SafetyMonitor::check(int64_t now_ns, const daemon::RigInputs& in, bool have_pressure,
                                 double p_filt_bar) noexcept {
  if (t0_ns_ < 0) t0_ns_ = now_ns;
  const bool starting = now_ns - t0_ns_ < lim_.startup_ns;
  if (!have_pressure) return starting ? AbortReason::None : AbortReason::NoPressure;
  if (in.pressure_age_ns > lim_.pressure_stale_ns) return AbortReason::PressureStale;
  if (!in.pressure_valid) {
    if (invalid_since_ns_ < 0) invalid_since_ns_ = now_ns;
    if (now_ns - invalid_since_ns_ >= lim_.pressure_stale_ns) return AbortReason::PressureInvalid;
  } else {
    invalid_since_ns_ = -1;
  }
  if (p_filt_bar > lim_.soft_limit_bar) {
    if (over_since_ns_ < 0) over_since_ns_ = now_ns;
    if (now_ns - over_since_ns_ >= lim_.soft_limit_ns) return AbortReason::OverPressure;
  } else {
    over_since_ns_ = -1;
  }
  const bool heartbeat_never = in.valve_heartbeat_age_ns == can::kNeverNs;
  if (!(heartbeat_never && starting) && in.valve_heartbeat_age_ns > lim_.valve_heartbeat_ns)
    return AbortReason::ValveHeartbeatLost;
  return AbortReason::None;
}

struct RigSession::Backend {
  std::unique_ptr<can::VirtualCanBus> hub;
  std::unique_ptr<sim::SimWorld> world;
  std::unique_ptr<can::CanBus> bus_owner;
  can::CanBus* bus = nullptr;
  std::unique_ptr<daemon::Clock> clock;
  std::function<void(double, sim::SimWorld&)> script;
};

namespace {

daemon::RigIoConfig tool_io(const daemon::RigConfig& cfg) {
  daemon::RigIoConfig io = cfg.io;
  io.send_status = false;  // the RigStatus broadcast is the daemon's, not the tool's
  return io;
}

uint32_t all_sections(const std::vector<int>& per_section) {
  const auto n = per_section.size();
  return n >= 32 ? 0xFFFFFFFFu : (1u << n) - 1u;
}

}  // namespace

std::unique_ptr<RigSession> RigSession::simulated(const daemon::RigConfig& cfg, const can::DbcDatabase& db,
                                                  bool wall_clock) {
  auto b = std::make_unique<Backend>();
  b->hub = std::make_unique<can::VirtualCanBus>(4096);
  b->bus = &b->hub->endpoint("spray-tune");
  // The world never records metrics here; 1 s sizes its (unused) trace.
  b->world = std::make_unique<sim::SimWorld>(cfg.sim, db, b->hub->endpoint("rig-sim"), nullptr, 1.0,
                                             1.0 / cfg.loop_rate_hz);
  b->world->set_hub(b->hub.get());
  if (wall_clock)
    b->clock = std::make_unique<daemon::MonotonicClock>();
  else
    b->clock = std::make_unique<daemon::SimulatedClock>(0);
  return std::unique_ptr<RigSession>(new RigSession(cfg, db, std::move(b)));
}

std::unique_ptr<RigSession> RigSession::socketcan(const daemon::RigConfig& cfg, const can::DbcDatabase& db,
                                                  const std::string& interface, const std::string& own_node) {
  auto b = std::make_unique<Backend>();
  can::SocketCanConfig sc{};
  sc.interface = interface.empty() ? cfg.can_interface : interface;
  sc.filters = can::receive_filters(db, own_node);  // the daemon's kernel filters
  sc.rcvbuf_bytes = cfg.can_receive_buffer_kib * 1024;
  b->bus_owner = std::make_unique<can::SocketCanBus>(sc);
  b->bus = b->bus_owner.get();
  b->clock = std::make_unique<daemon::MonotonicClock>();
  return std::unique_ptr<RigSession>(new RigSession(cfg, db, std::move(b)));
}

RigSession::RigSession(const daemon::RigConfig& cfg, const can::DbcDatabase& db, std::unique_ptr<Backend> backend)
    : b_(std::move(backend)),
      io_(db, tool_io(cfg), *b_->bus),
      filter_(cfg.loop.filters),
      safety_(safety_limits(cfg)),
      dt_s_(1.0 / cfg.loop_rate_hz),
      period_ns_(static_cast<int64_t>(std::llround(1e9 / cfg.loop_rate_hz))),
      u_max_v_(cfg.loop.motor.u_max_v),
      all_sections_(all_sections(cfg.loop.nozzles_per_section)),
      sections_mask_(all_sections_) {
  if (cfg.loop.actuator == daemon::ActuatorKind::TimeProportioning) tp_.emplace(cfg.loop.time_proportioning);
  next_ns_ = b_->clock->now_ns() + (b_->clock->simulated() ? 0 : period_ns_);
}

RigSession::~RigSession() = default;

bool RigSession::is_simulated() const noexcept { return b_->world != nullptr; }
sim::SimWorld* RigSession::world() noexcept { return b_->world.get(); }
void RigSession::set_script(std::function<void(double, sim::SimWorld&)> script) { b_->script = std::move(script); }
void RigSession::reset_aperture_estimate(double pct) noexcept {
  if (tp_) tp_->reset(pct);
}
double RigSession::aperture_estimate() const noexcept {
  return tp_ ? tp_->aperture_estimate_pct() : std::numeric_limits<double>::quiet_NaN();
}

const CycleSample& RigSession::cycle(double command, Record* rec) { return run_cycle(command, false, rec); }
const CycleSample& RigSession::cycle_volts(double volts, Record* rec) { return run_cycle(volts, true, rec); }

double RigSession::hold(double seconds, double command, Record* rec) {
  const auto n = static_cast<long>(std::llround(seconds / dt_s_));
  const auto tail = std::max(1L, static_cast<long>(std::llround(0.2 / dt_s_)));
  double sum = 0.0;
  long count = 0;
  for (long i = 0; i < n; ++i) {
    const CycleSample& s = cycle(command, rec);
    if (i >= n - tail) {
      sum += s.p_filt_bar;
      ++count;
    }
  }
  return count > 0 ? sum / static_cast<double>(count) : last_.p_filt_bar;
}

const CycleSample& RigSession::run_cycle(double command, bool volts_direct, Record* rec) {
  int64_t now = b_->clock->sleep_until(next_ns_);
  if (!b_->clock->simulated()) {
    const double late_ms = static_cast<double>(now - next_ns_) * 1e-6;
    stats_.max_lateness_ms = std::max(stats_.max_lateness_ms, late_ms);
    if (now - next_ns_ >= period_ns_) {  // missed deadlines are skipped, not run back to back
      ++stats_.overruns;
      next_ns_ += ((now - next_ns_) / period_ns_) * period_ns_;
    }
  }
  next_ns_ += period_ns_;
  if (t0_ns_ < 0) t0_ns_ = now;
  if (b_->world) {
    b_->hub->set_time_ns(now);
    if (b_->script) b_->script(b_->world->time_s(now), *b_->world);
    b_->world->step(now);
  }
  const daemon::RigInputs& in = io_.poll(now);
  if (in.pressure_new) {
    if (!have_pressure_) filter_.reset(in.pressure_bar);
    p_raw_ = in.pressure_bar;
    have_pressure_ = true;
  }
  const double p_filt = have_pressure_ ? filter_.step(p_raw_) : std::numeric_limits<double>::quiet_NaN();
  last_.t_s = static_cast<double>(now - t0_ns_) * 1e-9;
  last_.p_raw_bar = have_pressure_ ? p_raw_ : std::numeric_limits<double>::quiet_NaN();
  last_.p_filt_bar = p_filt;
  last_.pressure_new = in.pressure_new;
  last_.sections_fb = static_cast<uint32_t>(in.sections_fb_mask);
  ++stats_.cycles;
  if (const AbortReason r = safety_.check(now, in, have_pressure_, p_filt); r != AbortReason::None) abort(r);

  double v = 0.0;
  if (volts_direct || !tp_) {
    v = std::clamp(std::isfinite(command) ? command : 0.0, -u_max_v_, u_max_v_);
  } else {
    v = tp_->shape(command, dt_s_).voltage_v;
  }
  io_.send_valve(v, true);
  io_.send_sections(sections_mask_, now);
  last_.command = command;
  last_.valve_v = v;
  if (rec != nullptr) rec->push(last_.t_s, command, v, last_.p_raw_bar, last_.p_filt_bar);
  return last_;
}

void RigSession::release(double seconds) noexcept {
  const auto n = std::max(1L, static_cast<long>(std::llround(seconds / dt_s_)));
  for (long i = 0; i < n; ++i) {
    const int64_t now = b_->clock->sleep_until(next_ns_);
    next_ns_ = std::max(next_ns_ + period_ns_, now + (b_->clock->simulated() ? period_ns_ : 0));
    if (b_->world) {
      b_->hub->set_time_ns(now);
      if (b_->script) b_->script(b_->world->time_s(now), *b_->world);
      b_->world->step(now);
    }
    (void)io_.poll(now);
    io_.send_valve(0.0, false);  // released: motor stopped, output disabled
    io_.send_sections(all_sections_, now);  // sections as configured (see --help)
    last_.t_s = static_cast<double>(now - t0_ns_) * 1e-9;
    last_.command = 0.0;
    last_.valve_v = 0.0;
  }
  sections_mask_ = all_sections_;
  if (tp_) tp_->reset(tp_->aperture_estimate_pct());  // a pulse under way is lost
}

void RigSession::abort(AbortReason reason) {
  const double t = last_.t_s, p = last_.p_filt_bar;
  release(0.1);  // the node also stops by itself after command_timeout_ms; say it explicitly
  std::string what;
  switch (reason) {
    case AbortReason::OverPressure:
      what = fmt::format("filtered pressure {:.2f} bar above supervisor.soft_limit_bar = {:.2f} bar for {} ms", p,
                         safety_.limits().soft_limit_bar, safety_.limits().soft_limit_ns / 1'000'000);
      break;
    case AbortReason::PressureStale:
      what = fmt::format("no pressure frame for more than {} ms (can.pressure.stale_after_ms)",
                         safety_.limits().pressure_stale_ns / 1'000'000);
      break;
    case AbortReason::PressureInvalid:
      what = "pressure frames rejected (NaN, out of range or error code)";
      break;
    case AbortReason::NoPressure:
      what = fmt::format("no pressure frame within {} ms of the start", safety_.limits().startup_ns / 1'000'000);
      break;
    case AbortReason::ValveHeartbeatLost:
      what = "valve node heartbeat lost";
      break;
    case AbortReason::None: break;
  }
  throw ExperimentAborted(reason, t, p,
                          fmt::format("experiment aborted at t = {:.3f} s ({}): {}; valve released, motor stopped",
                                      t, to_string(reason), what));
}

}  // namespace spray::tune
