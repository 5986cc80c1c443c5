#pragma once
// The daemon's non-real-time side of the loop: drains the loop's queues into the telemetry CSV,
// DDS, the console and the log (spdlog), and hands range-checked DDS commands to the loop.
// Everything the loop thread must not do happens here.
#include <atomic>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "spray/daemon/loop_channels.hpp"
#include "spray/daemon/rt_setup.hpp"
#include "spray/dds/command_validator.hpp"
#include "spray/dds/dds_bridge.hpp"

namespace spray::daemon {

class SystemdNotifier;

struct IoWorkerConfig {
  std::string telemetry_csv;       // empty: none
  double console_period_s = 0.0;   // 0: no periodic status lines
  double systemd_status_period_s = 1.0;
  // SCHED_FIFO priority for this thread (below the loop's), so telemetry leaves on time on a
  // loaded machine; 0 = normal scheduling. Failure to get it is logged, not fatal.
  int fifo_priority = 0;
  // Whole stack (locked by mlockall): spdlog/fmt formatting and Cyclone's write path run here.
  std::size_t stack_bytes = 256 * 1024;
  // field job: SectionsAt / TargetRateAt from DDS carry CLOCK_REALTIME ns; convert them to the
  // loop's CLOCK_MONOTONIC on receipt (real time only: a simulated loop has no such relation).
  bool timed_commands_from_realtime = false;
  // Real time: drain once per telemetry period, just after the loop queued its sample
  // (drain_pacer.hpp), and sleep in between; a DDS command wakes the thread at once.
  // 0: drain, and poll every 2 ms while idle (simulated time: the loop runs ahead of the clock).
  double drain_period_s = 0.0;
};

class IoWorker {
 public:
  // dds, validator and notifier may be null.
  IoWorker(LoopChannels& channels, const IoWorkerConfig& config, DdsBridge* dds,
           const CommandValidator* validator, SystemdNotifier* notifier);
  ~IoWorker();
  IoWorker(const IoWorker&) = delete;
  IoWorker& operator=(const IoWorker&) = delete;

  void start();
  void stop();  // drains what is queued, then joins

  std::optional<StatusSnapshot> last_status() const;
  // Every supervisor event seen so far (for reports and tests; bounded).
  std::vector<SupervisorEvent> events() const;
  uint64_t telemetry_rows() const noexcept { return rows_.load(); }
  uint64_t events_logged() const noexcept { return events_.load(); }
  uint64_t commands_forwarded() const noexcept { return commands_.load(); }
  // Times the thread woke to drain (the report: what the pacing saves).
  uint64_t wakeups() const noexcept { return wakeups_.load(); }

  // Publishes (and remembers) a status snapshot from the main thread after the loop stopped.
  void publish_final_status(const StatusSnapshot& s);

 private:
  void run();
  bool drain_once();
  void print_console(const StatusSnapshot& s, const TelemetrySample* t);

  LoopChannels& ch_;
  IoWorkerConfig cfg_;
  DdsBridge* dds_;
  const CommandValidator* validator_;
  SystemdNotifier* notifier_;
  std::FILE* csv_ = nullptr;
  SizedThread thread_;
  std::atomic<bool> stop_{false};
  mutable std::mutex status_mutex_;  // non-RT threads only (io worker and main)
  std::optional<StatusSnapshot> last_status_;
  std::optional<TelemetrySample> last_telemetry_;
  std::vector<SupervisorEvent> event_log_;  // guarded by status_mutex_
  std::vector<OperatorCommand> commands_in_;
  std::atomic<uint64_t> rows_{0}, events_{0}, commands_{0}, wakeups_{0};
  int64_t t0_ns_ = -1;
  int64_t newest_telemetry_ns_ = -1;  // of the last drain_once(); -1: it drained none
  // drain_once() scratch, not rebuilt on every drain (the Status block is kilobytes)
  StatusSnapshot status_in_{};
};

}  // namespace spray::daemon
