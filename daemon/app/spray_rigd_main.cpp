// spray-rigd: boom-pressure / dose-rate control daemon. main() only parses the command line;
// daemon_app.cpp wires the control library, the CAN drivers, the simulated rig or a recorded log,
// DDS and systemd together.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <cstdio>
#include <string>

#include "spray/can/dbc.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/config_reference.hpp"
#include "spray/daemon/daemon_app.hpp"
#include "spray/daemon/supervisor.hpp"

#ifndef SPRAY_VERSION
#define SPRAY_VERSION "0.0.0"
#endif
#ifndef SPRAY_DEFAULT_CONFIG
#define SPRAY_DEFAULT_CONFIG "/etc/spray-rig/rig-a.toml"
#endif

using namespace spray;
using namespace spray::daemon;

namespace {
// Where an installed daemon finds its configuration: <prefix>/sbin/spray-rigd reads
// <sysconfdir>/spray-rig/rig-a.toml, with GNUInstallDirs' rule (prefix /usr -> /etc), so the .deb
// (/usr) and a `cmake --install` to /usr/local each read their own. Anywhere else (the build
// tree) the configure-time default.
std::string default_config_path() {
  char buf[PATH_MAX] = {};
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  const std::string exe = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  const std::string suffix = "/sbin/spray-rigd";
  if (exe.size() > suffix.size() && exe.compare(exe.size() - suffix.size(), suffix.size(), suffix) == 0) {
    const std::string prefix = exe.substr(0, exe.size() - suffix.size());
    return (prefix == "/usr" ? std::string("/etc") : prefix + "/etc") + "/spray-rig/rig-a.toml";
  }
  return SPRAY_DEFAULT_CONFIG;
}
}  // namespace

int main(int argc, char** argv) {
  DaemonOptions o;
  CLI::App app{"spray-rigd: boom-pressure and dose-rate control daemon for agricultural sprayers"};
  o.config = default_config_path();
  app.add_option("--config,-c", o.config, "rig configuration (TOML)")->capture_default_str();
  app.add_flag("--sim", o.sim, "run against the simulated rig on an in-process CAN bus");
  app.add_option("--replay", o.replay, "replay a candump -L log in simulated time");
  app.add_option("--can", o.can, "CAN interface (overrides can.interface)");
  app.add_option("--time", o.time_mode, "simulated (as fast as possible) or real (1 kHz wall clock)")
      ->check(CLI::IsMember({"simulated", "real"}));
  app.add_option("--scenario", o.scenario, "scenario file (config/scenarios/*.toml)");
  app.add_option("--duration", o.duration_s, "seconds to run (default: the scenario's length)");
  app.add_option("--controller", o.controller, "pi, pi-split, gain-scheduled, fuzzy-pid, pid, smc1, smc2");
  app.add_option("--set", o.sets, "override a config value: dotted.key=value (repeatable)");
  app.add_flag("--check-config", o.check_config, "validate the configuration and exit");
  app.add_option("--telemetry-csv", o.telemetry_csv, "write telemetry (decimated) as CSV");
  app.add_option("--report", o.report, "write the run report as JSON");
  app.add_option("--wheel-calibration-out", o.wheel_calibration_out,
                 "after a run with a radar or GNSS speed (>= 100 m): write the learnt wheel "
                 "calibration as a [speed_fusion] TOML fragment");
  app.add_option("--plot", o.plot, "PNG of set point, pressure, valve command and speed (needs --telemetry-csv)");
  app.add_option("--record-can", o.record_can, "--sim: record the bus as a candump -L log");
  app.add_option("--replay-commands", o.replay_commands, "--replay: write the commands it would send");
  app.add_option("--status-period", o.status_period_s, "seconds between console status lines (0: none)");
  app.add_flag("--quiet,-q", o.quiet, "no periodic status lines");
  app.add_option("--job", o.job, "--sim: run this field job (TOML, docs/field-job.md) in simulated time");
  app.add_option("--record", o.record_gpkg, "--job: write the as-applied record to this GeoPackage (resumes the job if it holds it)");
  app.add_option("--field-map", o.field_map, "--job: write the field map with as-applied rate, overlap and skip (JSON)");
  app.add_flag("--reverse-route", o.reverse_route, "--job: drive the job's route backwards (a second rig from the other end)");
  app.add_option("--lockstep-peers", o.lockstep_peers,
                 "--job with [dds] enabled: keep simulated time in step with this many other rigs' shared coverage")
      ->check(CLI::Range(0, 8));
  app.add_option("--truth-out", o.truth_out, "--job: write the true track and coverage (JSON) for the two-sprayer figures");
  app.add_flag("--fault-table", o.fault_table, "print the supervisor's fault table (Markdown) and exit");
  std::string stall;
  app.add_option("--sim-stall-loop", stall,
                 "--sim fault injection AT:FOR (s): the loop thread hangs for FOR s at time AT");
  std::string reference_dir;
  app.add_option("--print-config-reference", reference_dir,
                 "print the configuration reference (Markdown) of the rig-*.toml in DIR and exit");
  app.set_version_flag("--version", SPRAY_VERSION);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %v");
  if (!stall.empty()) {
    const auto colon = stall.find(':');
    try {
      o.stall_at_s = std::stod(stall.substr(0, colon));
      o.stall_for_s = colon == std::string::npos ? 1.0 : std::stod(stall.substr(colon + 1));
    } catch (const std::exception&) {
      std::fprintf(stderr, "spray-rigd: --sim-stall-loop expects AT:FOR in seconds, got '%s'\n",
                   stall.c_str());
      return 2;
    }
  }
  if (!reference_dir.empty()) {
    try {
      const ConfigReference ref = collect_config_reference(reference_dir);
      std::fputs(config_reference_markdown(ref).c_str(), stdout);
      for (const auto& k : keys_without_meaning(ref))
        std::fprintf(stderr, "spray-rigd: %s has no meaning in daemon/src/config_key_meanings.cpp\n",
                     k.c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "spray-rigd: %s\n", e.what());
      return 2;
    }
    return 0;
  }
  if (o.fault_table) {
    std::fputs(supervisor_fault_table_markdown().c_str(), stdout);
    return 0;
  }
  if (o.sim && !o.replay.empty()) {
    std::fprintf(stderr, "spray-rigd: --sim and --replay exclude each other\n");
    return 2;
  }
#ifdef SPRAY_LEAN_DAEMON
  // The vehicle daemon does not load the field job's map and record libraries (GDAL, PROJ, GEOS,
  // SQLite: 100+ MB of shared objects, all locked by mlockall): --job and --record run the same
  // daemon built with them, spray-rigd-field, with the same arguments.
  if (!o.job.empty() || !o.record_gpkg.empty()) {
    std::string field_bin;
    if (const char* env = std::getenv("SPRAY_RIGD_FIELD"); env != nullptr && *env != '\0') {
      field_bin = env;
    } else if (::access(SPRAY_RIGD_FIELD_BUILD, X_OK) == 0) {
      field_bin = SPRAY_RIGD_FIELD_BUILD;  // a build tree
    } else {
      char self[PATH_MAX];
      const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
      std::string dir = n > 0 ? std::string(self, static_cast<std::size_t>(n)) : std::string();
      dir = dir.substr(0, dir.find_last_of('/') + 1);
      field_bin = dir + SPRAY_RIGD_FIELD_RELATIVE;  // installed: <prefix>/sbin -> <prefix>/libexec
    }
    ::execv(field_bin.c_str(), argv);
    std::fprintf(stderr, "spray-rigd: --job/--record run %s: %s (build it: cmake --build BUILD --target spray-rigd-field)\n",
                 field_bin.c_str(), std::strerror(errno));
    return 1;
  }
#endif
  try {
    return run_daemon(o).exit_code;
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "spray-rigd: configuration error: %s\n", e.what());
    return 2;
  } catch (const can::DbcError& e) {
    std::fprintf(stderr, "spray-rigd: DBC error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "spray-rigd: invalid setting: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spray-rigd: %s\n", e.what());
    return 1;
  }
}
