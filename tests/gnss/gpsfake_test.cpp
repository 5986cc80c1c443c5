// The GNSS driver against a real gpsd: the simulator's NMEA writer scripts RTK fixed, a fix loss,
// a restored fix and a degraded (RTK float, 30 cm) fix; gpsfake replays it at 10 Hz into a private
// gpsd on a free loopback port. The assertions are on what the driver and the monitor saw, in
// order, never on how long anything took.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "spray/gnss/gnss_monitor.hpp"
#include "spray/gnss/gpsd_client.hpp"
#include "spray/sim/nmea_writer.hpp"

using namespace spray;
using namespace std::chrono_literals;

namespace {

int free_port() {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  close(s);
  return ntohs(a.sin_port);
}

// gpsfake in its own process group, so that its gpsd goes with it.
struct Gpsfake {
  pid_t pid = -1;
  Gpsfake(const std::string& file, int port, double cycle_s) {
    pid = fork();
    if (pid == 0) {
      setpgid(0, 0);
      const std::string path = std::string(SPRAY_GPSD_DIR) + ":" + (getenv("PATH") ? getenv("PATH") : "");
      setenv("PATH", path.c_str(), 1);
      const std::string c = std::to_string(cycle_s), p = std::to_string(port);
      execl(SPRAY_GPSFAKE, "gpsfake", "-q", "-1", "-c", c.c_str(), "-P", p.c_str(), file.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    setpgid(pid, pid);
  }
  void stop() {
    if (pid > 0) {
      kill(-pid, SIGTERM);
      waitpid(pid, nullptr, 0);
      pid = -1;
    }
  }
  ~Gpsfake() { stop(); }
};

constexpr double kLat = 52.1, kLon = 5.2, kSpeed = 2.8;

std::string write_nmea(const std::filesystem::path& dir) {
  sim::NmeaConfig c;
  c.script = {{4.0, sim::NmeaQuality::kNone, -1.0},        // fix lost for 2 s (5.6 m)
              {6.0, sim::NmeaQuality::kRtkFixed, -1.0},    // restored
              {9.0, sim::NmeaQuality::kRtkFloat, 0.30},    // degraded
              {11.0, sim::NmeaQuality::kRtkFixed, -1.0}};
  sim::NmeaWriter w{c};
  const auto file = dir / "pass.nmea";
  std::ofstream out(file, std::ios::binary);
  for (int i = 0; i <= 130; ++i) {  // 13 s at 10 Hz, heading east
    const double t = i * 0.1;
    const double east_m = kSpeed * t;
    const double lon = kLon + east_m / (6378137.0 * std::cos(kLat * std::numbers::pi / 180.0)) * 180.0 / std::numbers::pi;
    out << w.update(sim::TruePose{t, kLat, lon, kSpeed, 90.0});
  }
  return file.string();
}

double host_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

TEST(GnssGpsfake, DriverAndMonitorSeeFixLossRestoreAndDegradedFix) {
  const auto dir = std::filesystem::temp_directory_path() / ("spray-gnss-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string file = write_nmea(dir);
  const int port = free_port();
  // 4 sentences per epoch (3 without a fix): a 25 ms sentence cycle is about 10 Hz.
  Gpsfake fake(file, port, 0.025);

  gnss::GpsdClient client{{"127.0.0.1", std::to_string(port), 100ms, 500ms}};
  gnss::MonitorConfig mc;
  mc.required = gnss::FixQuality::kRtkFloat;
  mc.hold_distance_m = 2.0;
  gnss::GnssMonitor monitor{mc};

  std::vector<gnss::GnssState> phases;  // distinct monitor states, in order
  int rtk_fixed = 0, rtk_float = 0, no_fix = 0;
  double max_err_m = 0.0, max_eph_float = 0.0;
  int fixed_small_eph = 0;
  double odo = 0.0, last_t = host_s();
  bool closed_within_hold = true, seen_last = false;
  const int64_t kLastEpochNs = (sim::NmeaConfig{}.start_utc_s + 13) * 1'000'000'000LL;
  const auto give_up = std::chrono::steady_clock::now() + 90s;  // a guard, not the assertion
  while (std::chrono::steady_clock::now() < give_up) {
    auto fix = client.poll(200ms);
    const double t = host_s();
    odo += kSpeed * (t - last_t);  // the daemon's ground speed would drive this
    last_t = t;
    if (fix) {
      if (fix->time_ns >= kLastEpochNs) seen_last = true;
      monitor.on_fix(t, odo, *fix);
      if (fix->has_position()) {
        const double north_m = (fix->lat_deg - kLat) * std::numbers::pi / 180.0 * 6378137.0;
        max_err_m = std::max(max_err_m, std::fabs(north_m));
        if (fix->quality == gnss::FixQuality::kRtkFixed) {
          ++rtk_fixed;
          if (std::isfinite(fix->eph_m) && fix->eph_m < 0.05) ++fixed_small_eph;
        }
        if (fix->quality == gnss::FixQuality::kRtkFloat) {
          ++rtk_float;
          if (std::isfinite(fix->eph_m)) max_eph_float = std::max(max_eph_float, fix->eph_m);
        }
      } else if (fix->mode == gnss::FixMode::kNoFix) {
        ++no_fix;
      }
    } else {
      monitor.tick(t, odo);
    }
    if (monitor.state() == gnss::GnssState::kHolding && monitor.hold_left_m() <= 0.0) closed_within_hold = false;
    if (phases.empty() || phases.back() != monitor.state()) phases.push_back(monitor.state());
    if (seen_last) break;  // the log's last epoch
    if (!client.connected() && client.connects() > 0) break;  // gpsfake ended
    if (waitpid(fake.pid, nullptr, WNOHANG) == fake.pid) {
      fake.pid = -1;
      break;
    }
  }
  std::filesystem::remove_all(dir);

  EXPECT_GE(client.connects(), 1u) << client.last_error();
  EXPECT_TRUE(seen_last);
  EXPECT_GT(rtk_fixed, 50);  // 110 epochs, less gpsd's start
  EXPECT_GT(rtk_float, 10);  // 20 epochs
  EXPECT_GT(no_fix, 10);     // 20 epochs
  // GST's 2 cm per axis; gpsd's first report, before any GST, has its HDOP-based eph.
  EXPECT_GE(fixed_small_eph, rtk_fixed - 2);
  EXPECT_GT(max_eph_float, 0.3);
  EXPECT_LT(max_err_m, 1.5);  // RTK at 2 cm and float at 30 cm, 5 sigma
  EXPECT_TRUE(closed_within_hold);
  // start closed -> ok -> holding (loss) -> closed (5.6 m > 2 m) -> ok (restored) -> warning
  // (float, required float) -> ok.
  using S = gnss::GnssState;
  const std::vector<S> want{S::kClosed, S::kOk, S::kHolding, S::kClosed, S::kOk, S::kWarning, S::kOk};
  std::string seen;
  for (auto p : phases) seen += std::string(gnss::gnss_state_name(p)) + " ";
  EXPECT_EQ(phases, want) << seen;
  EXPECT_EQ(monitor.faults(), 1u);
  std::printf("fixes: rtk_fixed %d rtk_float %d no_fix %d, max |north error| %.3f m, %d RTK fixes with eph < 5 cm, eph float %.3f m\n",
              rtk_fixed, rtk_float, no_fix, max_err_m, fixed_small_eph, max_eph_float);
}

TEST(GnssGpsfake, ReconnectsWhenGpsdComesBack) {
  const auto dir = std::filesystem::temp_directory_path() / ("spray-gnss-rc-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string file = write_nmea(dir);
  const int port = free_port();
  gnss::GpsdClient client{{"127.0.0.1", std::to_string(port), 100ms, 300ms}};
  EXPECT_FALSE(client.connected());  // nothing listens yet: no throw, just not connected
  EXPECT_FALSE(client.poll(50ms).has_value());

  auto fixes_from = [&](Gpsfake& fake, int want) {
    int n = 0;
    const auto give_up = std::chrono::steady_clock::now() + 60s;
    while (n < want && std::chrono::steady_clock::now() < give_up) {
      if (auto f = client.poll(200ms); f && f->has_position()) ++n;
      if (waitpid(fake.pid, nullptr, WNOHANG) == fake.pid) {
        fake.pid = -1;
        break;
      }
    }
    return n;
  };
  {
    Gpsfake fake(file, port, 0.025);
    EXPECT_EQ(fixes_from(fake, 10), 10);
  }  // gpsd gone
  EXPECT_FALSE(client.poll(500ms).has_value());
  {
    Gpsfake fake(file, port, 0.025);
    EXPECT_EQ(fixes_from(fake, 10), 10);
  }
  EXPECT_GE(client.connects(), 2u);
  EXPECT_GE(client.disconnects(), 1u);
  std::filesystem::remove_all(dir);
}
