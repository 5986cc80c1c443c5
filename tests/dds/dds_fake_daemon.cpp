// Test double of spray-rigd's DDS side, for the two-process DDS tests while (or when) the real
// daemon is not built: publishes Telemetry at the configured rate and Status at 2 Hz through
// DdsBridge, and answers Commands through CommandValidator. Not a simulator: values are dummies.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"  // g++ 12 false positive inside CLI11
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <thread>
#include <vector>

#include "spray/daemon/fault_ids.hpp"
#include "spray/dds/command_validator.hpp"
#include "spray/dds/dds_bridge.hpp"
#include "spray/dds/sample_conversion.hpp"

namespace {

using namespace spray::daemon;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

ShortName short_name(std::string_view s) {
  ShortName n{};
  s.copy(n.data(), std::min(s.size(), n.size() - 1));
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dds_fake_daemon: test double of spray-rigd's DDS topics"};
  DdsSettings settings;
  settings.enabled = true;
  settings.config_identity = "dds_fake_daemon";
  settings.version = "fake";
  double duration_s = 8;
  app.add_option("--duration", duration_s, "seconds to run");
  app.add_option("--domain", settings.domain_id, "DDS domain id");
  app.add_option("--interface", settings.network_interface, "network interface");
  app.add_option("--rate-hz", settings.telemetry_rate_hz, "telemetry rate");
  app.add_option("--rig", settings.rig_id, "rig id");
  app.add_flag("--commands", settings.commands_enabled, "accept commands");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  try {
    CommandLimits limits;
    limits.controllers = {"pi", "split_pi", "gain_schedule", "fuzzy_pid", "smc1", "smc2"};
    const CommandValidator validator(limits);
    DdsBridge bridge(settings);

    StatusSnapshot status;
    status.state = static_cast<uint8_t>(SupervisorState::Spraying);
    status.target_rate_lpha = 200;
    status.p_set_bar = 3.0;
    status.spray_on = true;
    status.controller = short_name("smc2");
    std::vector<OperatorCommand> commands;
    commands.reserve(64);

    const auto start = Clock::now();
    const auto end = start + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(duration_s));
    const auto period = std::chrono::nanoseconds(std::llround(1e9 / settings.telemetry_rate_hz));
    auto next = start;
    auto next_status = start;
    uint64_t tick = 0;
    Clock::duration max_late{}, max_late_at{};  // own wake-up lateness: tells stalls from DDS
    while (!g_stop && Clock::now() < end) {
      std::this_thread::sleep_until(next);
      const auto late = Clock::now() - next;
      if (late > max_late) {
        max_late = late;
        max_late_at = next - start;
      }
      next += period;
      const int64_t t_ns = static_cast<int64_t>(tick) * period.count();  // nominal loop time
      TelemetrySample t;
      t.t_ns = t_ns;
      t.p_set_bar = status.p_set_bar;
      t.p_filt_bar = t.p_raw_bar = status.p_set_bar;
      t.speed_mps = t.speed_filt_mps = 2.0;
      t.target_rate_lpha = t.applied_rate_lpha = status.target_rate_lpha;
      t.state = status.state;
      t.controller = status.controller;
      bridge.publish_telemetry(t);
      ++tick;

      bool changed = false;
      commands.clear();
      bridge.take_commands(commands);
      for (const auto& c : commands) {
        status.last_command = validator.validate(c);
        changed = true;
        if (!status.last_command.accepted) continue;
        using Kind = OperatorCommand::Kind;
        switch (c.kind) {
          case Kind::TargetRate: status.target_rate_lpha = c.value; break;
          case Kind::SprayOnOff: status.spray_on = c.value != 0; break;
          case Kind::SelectController: status.controller = c.controller; break;
          case Kind::ManualPressure:
            status.manual_pressure = true;
            status.p_set_bar = c.value;
            break;
          case Kind::AutoRate: status.manual_pressure = c.value == 0; break;
          case Kind::Sections: break;
          case Kind::SectionsAt: case Kind::TargetRateAt: break;  // field job
        }
      }
      if (changed || Clock::now() >= next_status) {
        status.t_ns = t_ns;
        status.cycles = tick;
        bridge.publish_status(status);
        next_status = Clock::now() + std::chrono::milliseconds(500);
      }
    }
    fmt::print(
        "dds_fake_daemon: telemetry written={} thinned={} failed={} status written={} "
        "max_wake_late_ms={:.2f} at_s={:.3f}\n",
        bridge.counters().telemetry_written, bridge.counters().telemetry_thinned,
        bridge.counters().telemetry_failed, bridge.counters().status_written,
        std::chrono::duration<double, std::milli>(max_late).count(),
        std::chrono::duration<double>(max_late_at).count());
  } catch (const std::exception& e) {
    fmt::print(stderr, "dds_fake_daemon: {}\n", e.what());
    return 1;
  }
  return 0;
}
