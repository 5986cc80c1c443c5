#include "spray/daemon/io_worker.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <pthread.h>
#include <sched.h>

#include <cerrno>
#include <ctime>
#include <algorithm>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "spray/daemon/drain_pacer.hpp"
#include "spray/daemon/fault_ids.hpp"
#include "spray/daemon/systemd_notifier.hpp"
#include "spray/dds/telemetry_csv.hpp"

namespace spray::daemon {
namespace {

std::string fault_list(uint32_t mask) {
  std::string out;
  for (std::size_t i = 0; i < kFaultCount; ++i) {
    if ((mask & (1u << i)) == 0u) continue;
    if (!out.empty()) out += ',';
    out += to_string(static_cast<FaultId>(i));
  }
  return out.empty() ? "-" : out;
}

// The loop's clock in real time (MonotonicClock).
int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until_ns(int64_t t_ns) noexcept {
  const timespec ts{static_cast<time_t>(t_ns / 1'000'000'000), static_cast<long>(t_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace

IoWorker::IoWorker(LoopChannels& channels, const IoWorkerConfig& config, DdsBridge* dds,
                   const CommandValidator* validator, SystemdNotifier* notifier)
    : ch_(channels), cfg_(config), dds_(dds), validator_(validator), notifier_(notifier) {
  if (!cfg_.telemetry_csv.empty()) {
    csv_ = std::fopen(cfg_.telemetry_csv.c_str(), "w");
    if (csv_ == nullptr)
      throw std::runtime_error(fmt::format("{}: cannot write telemetry CSV: {}",
                                           cfg_.telemetry_csv, std::strerror(errno)));
    std::fwrite(kTelemetryCsvHeader.data(), 1, kTelemetryCsvHeader.size(), csv_);
    std::fputc('\n', csv_);
  }
  commands_in_.reserve(64);
}

IoWorker::~IoWorker() {
  stop();
  if (csv_ != nullptr) std::fclose(csv_);
}

void IoWorker::start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = SizedThread("spray-io", cfg_.stack_bytes, [this] { run(); });
}

void IoWorker::stop() {
  if (!thread_.joinable()) return;
  stop_ = true;
  thread_.join();
  while (drain_once()) {
  }
  if (csv_ != nullptr) std::fflush(csv_);
}

std::vector<SupervisorEvent> IoWorker::events() const {
  std::lock_guard<std::mutex> lock(status_mutex_);
  return event_log_;
}

std::optional<StatusSnapshot> IoWorker::last_status() const {
  std::lock_guard<std::mutex> lock(status_mutex_);
  return last_status_;
}

void IoWorker::publish_final_status(const StatusSnapshot& s) {
  if (dds_ != nullptr) dds_->publish_status(s);
  std::lock_guard<std::mutex> lock(status_mutex_);
  last_status_ = s;
}

bool IoWorker::drain_once() {
  bool any = false;
  newest_telemetry_ns_ = -1;
  TelemetrySample t{};
  std::array<char, kTelemetryCsvRowMax> row;
  while (ch_.telemetry.try_dequeue(t)) {
    any = true;
    newest_telemetry_ns_ = t.t_ns;
    // The CSV, the console and the log count time from the first sample (0 s).
    if (t0_ns_ < 0) t0_ns_ = t.t_ns;
    if (csv_ != nullptr) {
      TelemetrySample rel = t;
      rel.t_ns -= t0_ns_;
      const std::size_t n = format_telemetry_csv_row(rel, row);
      std::fwrite(row.data(), 1, n, csv_);
      rows_.fetch_add(1, std::memory_order_relaxed);
    }
    if (dds_ != nullptr) dds_->publish_telemetry(t);
    last_telemetry_ = t;
  }
  StatusSnapshot& s = status_in_;
  while (ch_.status.try_dequeue(s)) {
    any = true;
    if (dds_ != nullptr) dds_->publish_status(s);
    std::lock_guard<std::mutex> lock(status_mutex_);
    last_status_ = s;
  }
  SupervisorEvent e{};
  while (ch_.events.try_dequeue(e)) {
    any = true;
    events_.fetch_add(1, std::memory_order_relaxed);
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      if (event_log_.size() < 100000) event_log_.push_back(e);
    }
    const double ts = static_cast<double>(e.t_ns - (t0_ns_ < 0 ? e.t_ns : t0_ns_)) * 1e-9;
    switch (e.kind) {
      case SupervisorEvent::Kind::StateChange:
        spdlog::info("supervisor t={:.3f}s: {} -> {} (cause: {}; active: {})", ts,
                     to_string(e.from), to_string(e.to),
                     e.fault == FaultId::Count ? "-" : to_string(e.fault),
                     fault_list(e.active_faults));
        break;
      case SupervisorEvent::Kind::FaultRaised:
        spdlog::warn("supervisor t={:.3f}s: fault raised: {}", ts, to_string(e.fault));
        break;
      case SupervisorEvent::Kind::FaultCleared:
        spdlog::info("supervisor t={:.3f}s: fault cleared: {}", ts, to_string(e.fault));
        break;
    }
  }
  CommandResult r{};
  while (ch_.results.try_dequeue(r)) {
    any = true;
    if (r.sequence < 0x10000000u)  // not the scenario's own
      spdlog::info("command {}: {} ({})", r.sequence, r.accepted ? "accepted" : "rejected",
                   r.reason.data());
  }
  if (dds_ != nullptr) {
    commands_in_.clear();
    dds_->take_commands(commands_in_);
    for (OperatorCommand& c : commands_in_) {
      any = true;
      if (cfg_.timed_commands_from_realtime &&
          (c.kind == OperatorCommand::Kind::SectionsAt || c.kind == OperatorCommand::Kind::TargetRateAt)) {
        timespec rt{}, mono{};
        clock_gettime(CLOCK_REALTIME, &rt);
        clock_gettime(CLOCK_MONOTONIC, &mono);
        const auto ns = [](const timespec& ts) { return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec; };
        c.at_ns += ns(mono) - ns(rt);  // field job: the sender's T on the loop's clock
      }
      const CommandResult v = validator_ != nullptr ? validator_->validate(c) : CommandResult{};
      if (validator_ != nullptr && !v.accepted) {
        spdlog::warn("command {} rejected: {}", c.sequence, v.reason.data());
        ch_.rejected.try_enqueue(v);
        continue;
      }
      if (ch_.commands.try_enqueue(c)) {
        commands_.fetch_add(1, std::memory_order_relaxed);
      } else {
        CommandResult busy{};
        busy.sequence = c.sequence;
        std::snprintf(busy.reason.data(), busy.reason.size(), "loop command queue full");
        ch_.rejected.try_enqueue(busy);
      }
    }
  }
  return any;
}

void IoWorker::print_console(const StatusSnapshot& s, const TelemetrySample* t) {
  const std::string line = fmt::format(
      "[{:8.2f}s] {:<9} p={:5.2f} bar set={:5.2f} v={:4.2f} m/s rate={:6.1f}/{:5.1f} L/ha "
      "u={:+6.2f} V {} | cycles={} overruns={} lat p99={:.0f}us allocs={} faults={}",
      static_cast<double>(t != nullptr ? t->t_ns - (t0_ns_ < 0 ? t->t_ns : t0_ns_) : 0) * 1e-9,
      to_string(static_cast<SupervisorState>(s.state)), t ? t->p_filt_bar : 0.0, s.p_set_bar,
      t ? t->speed_filt_mps : 0.0, t ? t->applied_rate_lpha : 0.0, s.target_rate_lpha,
      t ? t->valve_cmd_v : 0.0, s.controller.data(), s.cycles, s.overruns, s.latency_p99_us,
      s.loop_heap_allocations, fault_list(s.active_faults));
  std::fputs(line.c_str(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

void IoWorker::run() {
  if (cfg_.fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = cfg_.fifo_priority;
    if (const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); err != 0)
      spdlog::warn("io thread: SCHED_FIFO {} not permitted ({}); running at normal priority",
                   cfg_.fifo_priority, std::strerror(err));
  }
  using clock = std::chrono::steady_clock;
  auto next_console = clock::now();
  auto next_sd = clock::now();
  std::optional<DrainPacer> pacer;
  if (cfg_.drain_period_s > 0) {
    DrainPacerParams pp{};
    pp.period_ns = static_cast<int64_t>(cfg_.drain_period_s * 1e9);
    pp.margin_ns = std::min<int64_t>(pp.margin_ns, pp.period_ns / 4);
    pacer.emplace(pp);
  }
  while (!stop_.load(std::memory_order_relaxed)) {
    wakeups_.fetch_add(1, std::memory_order_relaxed);
    const bool any = drain_once();
    const auto now = clock::now();
    if (cfg_.console_period_s > 0 && now >= next_console) {
      next_console = now + std::chrono::duration_cast<clock::duration>(
                               std::chrono::duration<double>(cfg_.console_period_s));
      if (const auto s = last_status())
        print_console(*s, last_telemetry_ ? &*last_telemetry_ : nullptr);
    }
    if (notifier_ != nullptr && now >= next_sd) {
      next_sd = now + std::chrono::duration_cast<clock::duration>(
                          std::chrono::duration<double>(cfg_.systemd_status_period_s));
      if (const auto s = last_status())
        notifier_->status(fmt::format("{}: p_set {:.2f} bar, faults {}",
                                      to_string(static_cast<SupervisorState>(s->state)),
                                      s->p_set_bar, fault_list(s->active_faults)));
    }
    if (pacer) {
      const int64_t now_ns = monotonic_ns();
      const int64_t wake_ns = pacer->next_wake_ns(now_ns, newest_telemetry_ns_);
      if (dds_ == nullptr || !dds_->wait_for_commands(wake_ns - now_ns)) sleep_until_ns(wake_ns);
    } else if (!any) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
}

}  // namespace spray::daemon
