#include "spray/daemon/systemd_notifier.hpp"

#include <systemd/sd-daemon.h>

#include <cstdlib>
#include <string>

namespace spray::daemon {

bool SystemdNotifier::enabled() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  return socket != nullptr && socket[0] != '\0';
}

bool SystemdNotifier::send(const char* message) {
  // sd_notify: > 0 delivered, 0 no $NOTIFY_SOCKET, < 0 -errno.
  const int r = sd_notify(0, message);
  if (r > 0) {
    sent_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  if (r < 0) failed_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

bool SystemdNotifier::ready() { return send("READY=1"); }

bool SystemdNotifier::status(std::string_view text) {
  std::string msg = "STATUS=";
  // A newline would start a new (unintended) assignment in the protocol.
  for (const char c : text) msg.push_back(c == '\n' ? ' ' : c);
  return send(msg.c_str());
}

bool SystemdNotifier::stopping() { return send("STOPPING=1"); }
bool SystemdNotifier::watchdog() { return send("WATCHDOG=1"); }
bool SystemdNotifier::watchdog_trigger() { return send("WATCHDOG=trigger"); }

std::optional<std::chrono::microseconds> SystemdNotifier::watchdog_interval() {
  uint64_t usec = 0;
  // Checks $WATCHDOG_PID against getpid(), so a child never feeds its parent's watchdog.
  if (sd_watchdog_enabled(0, &usec) <= 0 || usec == 0) return std::nullopt;
  return std::chrono::microseconds(static_cast<std::chrono::microseconds::rep>(usec));
}

WatchdogFeeder::WatchdogFeeder(SystemdNotifier& notifier, const std::atomic<uint64_t>& liveness,
                               std::chrono::microseconds watchdog_interval)
    : notifier_(notifier), liveness_(liveness), period_(watchdog_interval / 2) {}

WatchdogFeeder::WatchdogFeeder(SystemdNotifier& notifier, const std::atomic<uint64_t>& liveness)
    : WatchdogFeeder(notifier, liveness,
                     SystemdNotifier::watchdog_interval().value_or(std::chrono::microseconds{0})) {}

WatchdogFeeder::~WatchdogFeeder() { stop(); }

bool WatchdogFeeder::start() {
  if (period_.count() <= 0 || thread_.joinable()) return false;
  {
    std::lock_guard lock(mutex_);
    stop_requested_ = false;
  }
  thread_ = SizedThread("spray-watchdog", kStackBytes, [this] { run(); });
  return true;
}

void WatchdogFeeder::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_requested_ = true;
  }
  wake_.notify_all();
  thread_.join();  // no-op when not started
}

void WatchdogFeeder::run() {
  uint64_t last = liveness_.load(std::memory_order_relaxed);
  std::unique_lock lock(mutex_);
  for (;;) {
    if (wake_.wait_for(lock, period_, [this] { return stop_requested_; })) return;
    const uint64_t now = liveness_.load(std::memory_order_relaxed);
    if (now != last) {
      last = now;
      notifier_.watchdog();
      pings_.fetch_add(1, std::memory_order_relaxed);
    } else {
      withheld_.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

}  // namespace spray::daemon
