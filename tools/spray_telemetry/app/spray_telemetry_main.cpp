// spray-telemetry: watch, record and command a spray-rigd over DDS.
// Exit codes: 0 ok / command accepted, 1 error, 2 timeout (no Status / no answer),
// 3 command rejected.
#include <unistd.h>

// g++ 12 -O2 reports a false null dereference inside CLI11's own string splitting.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "spray/dds/dds_client.hpp"
#include "spray/dds/sample_conversion.hpp"
#include "spray/dds/telemetry_csv.hpp"
#include "spray/telemetry_tool/arrival_stats.hpp"
#include "spray/telemetry_tool/command_parse.hpp"
#include "spray/telemetry_tool/console_line.hpp"
#include "spray/telemetry_tool/status_json.hpp"

namespace {

using namespace spray::daemon;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

struct Args {
  uint32_t domain = 0;
  std::string interface;
  std::string rig;
  double duration_s = 0;  // 0: until signal / count
  uint64_t count = 0;     // 0: unlimited
  double timeout_s = 10;
  bool stats = false, status_once = false, quiet = false;
  std::string csv;
  std::vector<std::string> send;
};

// Waits for a Status satisfying pred; nullopt on timeout or signal.
template <typename Pred>
std::optional<spray_rig_Status> wait_status(DdsClient& client, double timeout_s, Pred pred) {
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(timeout_s));
  while (!g_stop && Clock::now() < end) {
    client.wait_for_data(100ms);
    if (auto s = client.take_status(); s && pred(*s)) return s;
  }
  return std::nullopt;
}

int run_status_once(const Args& a) {
  DdsClient client({a.domain, a.interface, a.rig, false, true, false});
  const auto s = wait_status(client, a.timeout_s, [](const spray_rig_Status&) { return true; });
  if (!s) {
    fmt::print(stderr, "spray-telemetry: no Status within {} s\n", a.timeout_s);
    return 2;
  }
  std::cout << status_to_json(*s).dump(2) << std::endl;
  return 0;
}

int run_send(const Args& a) {
  OperatorCommand cmd = parse_command(a.send[0], a.send[1]);
  std::random_device rd;
  do cmd.sequence = rd(); while (cmd.sequence == 0);  // 0 means "no command yet" in Status
  DdsClient client({a.domain, a.interface, a.rig, false, true, true});
  spray_rig_Command sample{};
  to_dds(cmd, a.rig, sample);
  if (!client.send_command(sample)) {
    fmt::print(stderr, "spray-telemetry: cannot write the Command\n");
    return 1;
  }
  const auto s = wait_status(client, a.timeout_s, [&](const spray_rig_Status& st) {
    return st.last_command.sequence_no == cmd.sequence;
  });
  if (!s) {
    fmt::print(stderr, "spray-telemetry: no answer to command {} within {} s (readers: {})\n",
               cmd.sequence, a.timeout_s, client.command_readers());
    return 2;
  }
  const bool ok = s->last_command.accepted;
  fmt::print("{} sequence={} reason=\"{}\" target_rate_lpha={:g} controller={}\n",
             ok ? "accepted" : "rejected", cmd.sequence,
             bounded_view(s->last_command.reason, sizeof s->last_command.reason),
             s->target_rate_lpha, bounded_view(s->controller, sizeof s->controller));
  return ok ? 0 : 3;
}

int run_watch(const Args& a) {
  DdsClient client({a.domain, a.interface, a.rig, true, true, false});
  std::ofstream csv;
  if (!a.csv.empty()) {
    csv.open(a.csv, std::ios::out | std::ios::trunc);
    if (!csv) {
      fmt::print(stderr, "spray-telemetry: --csv {}: cannot open for writing\n", a.csv);
      return 1;
    }
    csv << kTelemetryCsvHeader << '\n';
  }
  const bool tty = isatty(STDOUT_FILENO) == 1;
  const auto start = Clock::now();
  const auto end =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(a.duration_s));
  auto next_line = start + 500ms;
  ArrivalStats stats;
  ArrivalStats window;  // for the live view's rate
  ArrivalStats source;  // writer timestamps: tells publisher stalls from transport delays
  int64_t max_latency_ns = 0;
  std::vector<int64_t> source_ns;
  std::vector<spray_rig_Telemetry> batch;
  std::optional<spray_rig_Telemetry> last_t;
  std::optional<spray_rig_Status> last_s;
  std::array<char, kTelemetryCsvRowMax> row{};
  int64_t csv_t0_ns = -1;
  bool done = false;
  while (!g_stop && !done) {
    const auto now = Clock::now();
    if (a.duration_s > 0 && now >= end) break;
    auto wait = std::min<Clock::duration>(next_line - now, 100ms);
    if (a.duration_s > 0) wait = std::min<Clock::duration>(wait, end - now);
    client.wait_for_data(std::max<Clock::duration>(wait, 0ns));
    const int64_t arrival = now_ns();
    const int64_t arrival_wall_ns = dds_time();
    client.take_telemetry(batch, &source_ns);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      const auto& t = batch[i];
      stats.on_arrival(arrival);
      window.on_arrival(arrival);
      source.on_arrival(source_ns[i]);
      max_latency_ns = std::max(max_latency_ns, arrival_wall_ns - source_ns[i]);
      if (csv.is_open()) {
        TelemetrySample plain;
        from_dds(t, plain);
        if (csv_t0_ns < 0) csv_t0_ns = plain.t_ns;  // time axis from 0, as spray-rigd's CSV
        plain.t_ns -= csv_t0_ns;
        const std::size_t n = format_telemetry_csv_row(plain, row);
        csv.write(row.data(), static_cast<std::streamsize>(n));
      }
      last_t = t;
      if (a.count > 0 && stats.count() >= a.count) {
        done = true;
        break;
      }
    }
    if (auto s = client.take_status()) last_s = s;
    if (!a.quiet && Clock::now() >= next_line) {
      const std::string line = format_console_line(last_t, last_s, window.mean_rate_hz());
      if (tty)
        fmt::print("\r{}\033[K", line);
      else
        fmt::print("{}\n", line);
      std::fflush(stdout);
      window = ArrivalStats{};
      next_line += 500ms;
    }
  }
  if (!a.quiet && tty) fmt::print("\n");
  if (a.stats)
    fmt::print(
        "received={} mean_rate_hz={:.2f} max_gap_ms={:.2f} max_gap_at_s={:.3f} "
        "max_source_gap_ms={:.2f} max_latency_ms={:.2f}\n",
        stats.count(), stats.mean_rate_hz(), stats.max_gap_ms(), stats.max_gap_at_s(),
        source.max_gap_ms(), static_cast<double>(max_latency_ns) * 1e-6);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spray-telemetry: watch, record and command spray-rigd over DDS"};
  Args a;
  app.add_option("--domain", a.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--interface", a.interface,
                 "network interface (default: CYCLONEDDS_URI / Cyclone's default)");
  app.add_option("--rig", a.rig, "rig id to watch / command (default: any)");
  app.add_option("--duration", a.duration_s, "stop after S seconds (0: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--count", a.count, "stop after N Telemetry samples");
  app.add_flag("--stats", a.stats, "print received count, mean rate and largest gap at exit");
  app.add_option("--csv", a.csv, "record Telemetry to FILE (spray-rigd --telemetry-csv columns)");
  auto* once = app.add_flag("--status-once", a.status_once,
                            "print the current Status as JSON and exit (2 on timeout)");
  app.add_option("--send", a.send,
                 "send KIND VALUE: target-rate L/ha | spray on|off | controller NAME | "
                 "manual-pressure bar | auto-rate on|off | sections MASK; exit 0 accepted, "
                 "3 rejected, 2 no answer")
      ->expected(2)
      ->excludes(once);
  app.add_option("--timeout", a.timeout_s, "seconds to wait for a Status (--status-once, --send)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--quiet", a.quiet, "no live status line");
  CLI11_PARSE(app, argc, argv);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    if (a.status_once) return run_status_once(a);
    if (!a.send.empty()) return run_send(a);
    return run_watch(a);
  } catch (const std::exception& e) {
    fmt::print(stderr, "spray-telemetry: {}\n", e.what());
    return 1;
  }
}
