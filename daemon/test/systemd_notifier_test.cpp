// Talks the real NOTIFY_SOCKET protocol: the test plays systemd on a unix datagram socket.
#include "spray/daemon/systemd_notifier.hpp"

#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>

using namespace std::chrono_literals;
using spray::daemon::SystemdNotifier;
using spray::daemon::WatchdogFeeder;

namespace {

class FakeSystemd {
 public:
  FakeSystemd() {
    path_ = "/tmp/spray-notify-" + std::to_string(getpid()) + ".sock";
    unlink(path_.c_str());
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    path_.copy(addr.sun_path, sizeof(addr.sun_path) - 1);
    bound_ = fd_ >= 0 && bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    setenv("NOTIFY_SOCKET", path_.c_str(), 1);
  }
  ~FakeSystemd() {
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    unsetenv("WATCHDOG_PID");
    if (fd_ >= 0) close(fd_);
    unlink(path_.c_str());
  }
  bool bound() const { return bound_; }

  // One datagram, or "" after timeout.
  std::string receive(std::chrono::milliseconds timeout) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return {};
    char buf[4096];
    const ssize_t n = recv(fd_, buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string{};
  }
  // Count messages equal to `what` arriving within `window`.
  int count(const std::string& what, std::chrono::milliseconds window) {
    const auto end = std::chrono::steady_clock::now() + window;
    int n = 0;
    for (auto now = std::chrono::steady_clock::now(); now < end; now = std::chrono::steady_clock::now()) {
      if (receive(std::chrono::duration_cast<std::chrono::milliseconds>(end - now)) == what) ++n;
    }
    return n;
  }
  // Wait (up to `limit`) until `n` messages equal to `what` arrived.
  bool wait_for(const std::string& what, int n, std::chrono::milliseconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (n > 0 && std::chrono::steady_clock::now() < end) {
      if (receive(100ms) == what) --n;
    }
    return n == 0;
  }
  void drain() {
    while (!receive(0ms).empty()) {
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool bound_ = false;
};

template <typename Pred>
bool eventually(Pred pred, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return pred();
}

}  // namespace

TEST(SystemdNotifier, NoOpWithoutNotifySocket) {
  unsetenv("NOTIFY_SOCKET");
  SystemdNotifier n;
  EXPECT_FALSE(SystemdNotifier::enabled());
  EXPECT_FALSE(n.ready());
  EXPECT_FALSE(n.watchdog());
  EXPECT_EQ(n.sent(), 0u);
  EXPECT_EQ(n.failed(), 0u);
}

TEST(SystemdNotifier, SendsReadyStatusAndStopping) {
  FakeSystemd systemd;
  ASSERT_TRUE(systemd.bound());
  SystemdNotifier n;
  EXPECT_TRUE(SystemdNotifier::enabled());
  EXPECT_TRUE(n.ready());
  EXPECT_EQ(systemd.receive(2s), "READY=1");
  EXPECT_TRUE(n.status("spraying 150 L/ha\nat 3.1 bar"));
  EXPECT_EQ(systemd.receive(2s), "STATUS=spraying 150 L/ha at 3.1 bar");
  EXPECT_TRUE(n.stopping());
  EXPECT_EQ(systemd.receive(2s), "STOPPING=1");
  EXPECT_EQ(n.sent(), 3u);
}

TEST(SystemdNotifier, WatchdogIntervalComesFromTheEnvironmentForThisPidOnly) {
  unsetenv("WATCHDOG_USEC");
  EXPECT_FALSE(SystemdNotifier::watchdog_interval().has_value());
  setenv("WATCHDOG_USEC", "2000000", 1);
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  ASSERT_TRUE(SystemdNotifier::watchdog_interval().has_value());
  EXPECT_EQ(*SystemdNotifier::watchdog_interval(), 2s);
  setenv("WATCHDOG_PID", std::to_string(getpid() + 1).c_str(), 1);  // meant for another process
  EXPECT_FALSE(SystemdNotifier::watchdog_interval().has_value());
  unsetenv("WATCHDOG_USEC");
  unsetenv("WATCHDOG_PID");
}

TEST(WatchdogFeeder, DoesNothingWhenTheWatchdogIsOff) {
  unsetenv("WATCHDOG_USEC");
  SystemdNotifier n;
  std::atomic<uint64_t> liveness{0};
  WatchdogFeeder feeder(n, liveness);
  EXPECT_FALSE(feeder.start());
  EXPECT_FALSE(feeder.running());
}

TEST(WatchdogFeeder, PingsOnlyWhileTheLoopAdvances) {
  FakeSystemd systemd;
  ASSERT_TRUE(systemd.bound());
  setenv("WATCHDOG_USEC", "200000", 1);  // 200 ms: pings every 100 ms
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);

  SystemdNotifier notifier;
  std::atomic<uint64_t> liveness{0};
  std::atomic<bool> stalled{false}, quit{false};
  std::thread fake_loop([&] {
    while (!quit.load()) {
      if (!stalled.load()) liveness.fetch_add(1);
      std::this_thread::sleep_for(1ms);
    }
  });

  WatchdogFeeder feeder(notifier, liveness);
  EXPECT_EQ(feeder.ping_period(), 100ms);
  ASSERT_TRUE(notifier.ready());
  EXPECT_EQ(systemd.receive(5s), "READY=1");
  ASSERT_TRUE(feeder.start());

  // Alive: pings arrive.
  EXPECT_TRUE(systemd.wait_for("WATCHDOG=1", 3, 10s));

  // Stalled: once the feeder has seen the counter stand still, no more pings.
  stalled = true;
  const uint64_t withheld_before = feeder.pings_withheld();
  ASSERT_TRUE(eventually([&] { return feeder.pings_withheld() > withheld_before; }, 10s));
  systemd.drain();  // at most one ping for the last advance can be in flight
  const uint64_t sent_before = feeder.pings_sent();
  EXPECT_EQ(systemd.count("WATCHDOG=1", 600ms), 0);
  EXPECT_EQ(feeder.pings_sent(), sent_before);
  EXPECT_GT(feeder.pings_withheld(), withheld_before);

  // Alive again: pings resume.
  stalled = false;
  EXPECT_TRUE(systemd.wait_for("WATCHDOG=1", 2, 10s));

  feeder.stop();
  EXPECT_FALSE(feeder.running());
  quit = true;
  fake_loop.join();
}
