#pragma once
// systemd service notification (sd_notify over $NOTIFY_SOCKET) and a watchdog feeder that pings
// only while the real-time loop is alive. Not for the RT thread: every call is a syscall.
// Without $NOTIFY_SOCKET (not started by systemd, or Type != notify) everything is a no-op.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string_view>
#include <thread>

#include "spray/daemon/rt_setup.hpp"

namespace spray::daemon {

class SystemdNotifier {
 public:
  // true when $NOTIFY_SOCKET is set (read at each call, as sd_notify does).
  static bool enabled();
  // Each returns true when the message was delivered, false when it is a no-op or failed.
  bool ready();                          // READY=1
  bool status(std::string_view text);    // STATUS=<text> (shown by systemctl status)
  bool stopping();                       // STOPPING=1
  bool watchdog();                       // WATCHDOG=1
  bool watchdog_trigger();               // WATCHDOG=trigger: ask systemd to act now
  uint64_t sent() const { return sent_.load(std::memory_order_relaxed); }
  uint64_t failed() const { return failed_.load(std::memory_order_relaxed); }

  // The watchdog interval systemd expects (WatchdogSec=, via $WATCHDOG_USEC for this PID),
  // or nullopt when the watchdog is off.
  static std::optional<std::chrono::microseconds> watchdog_interval();

 private:
  bool send(const char* message);
  std::atomic<uint64_t> sent_{0};
  std::atomic<uint64_t> failed_{0};
};

// A non-RT thread that sends WATCHDOG=1 every interval/2, but only if `liveness` (incremented by
// the loop every cycle) advanced since the previous check. A stalled or dead loop therefore stops
// the pings and systemd restarts the service after WatchdogSec.
class WatchdogFeeder {
 public:
  // Whole stack of the feeder thread: a condition-variable wait and sd_notify's sendmsg.
  static constexpr std::size_t kStackBytes = 64 * 1024;
  WatchdogFeeder(SystemdNotifier& notifier, const std::atomic<uint64_t>& liveness,
                 std::chrono::microseconds watchdog_interval);
  // Interval from the environment; the feeder does nothing when the watchdog is off.
  WatchdogFeeder(SystemdNotifier& notifier, const std::atomic<uint64_t>& liveness);
  ~WatchdogFeeder();
  WatchdogFeeder(const WatchdogFeeder&) = delete;
  WatchdogFeeder& operator=(const WatchdogFeeder&) = delete;

  // Starts the thread; false (and no thread) when the interval is zero / watchdog off.
  bool start();
  void stop();
  bool running() const { return thread_.joinable(); }

  std::chrono::microseconds ping_period() const { return period_; }
  uint64_t pings_sent() const { return pings_.load(std::memory_order_relaxed); }
  uint64_t pings_withheld() const { return withheld_.load(std::memory_order_relaxed); }

 private:
  void run();
  SystemdNotifier& notifier_;
  const std::atomic<uint64_t>& liveness_;
  std::chrono::microseconds period_;
  SizedThread thread_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_requested_ = false;
  std::atomic<uint64_t> pings_{0};
  std::atomic<uint64_t> withheld_{0};
};

}  // namespace spray::daemon
