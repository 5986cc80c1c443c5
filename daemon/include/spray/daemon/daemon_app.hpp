#pragma once
// spray-rigd as a library call: the whole daemon (configuration, bus, loop thread, io thread,
// DDS, systemd notification, report) for one run. main() parses the command line into
// DaemonOptions; tests and benchmarks call run_daemon() in-process.
#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "spray/daemon/supervisor.hpp"
#include "spray/sim/sim_world.hpp"

namespace spray::daemon {

struct DaemonOptions {
  std::string config;
  bool sim = false;
  std::string replay;
  std::string can;
  std::string time_mode;  // "", simulated, real
  std::string scenario;
  double duration_s = -1;
  std::string controller;
  std::vector<std::string> sets;
  bool check_config = false;
  std::string telemetry_csv, report, plot, record_can, replay_commands;
  std::string wheel_calibration_out;  // speed fusion: write the learnt wheel calibration (TOML)
  double status_period_s = -1;
  bool quiet = false;
  bool fault_table = false;
  std::string own_node = "SprayRigD";  // DBC node name of this daemon
  // In-process use (tests, benchmarks): called in the loop thread before every simulated cycle,
  // to inject faults into the simulated rig at given times. Must not allocate.
  std::function<void(double t_s, sim::SimWorld& world)> sim_script;
  std::atomic<bool>* stop = nullptr;    // external stop flag; null: SIGINT/SIGTERM
  // --sim fault injection: the loop thread stalls (sleeps) for stall_for_s once the simulated
  // time passes stall_at_s (< 0: never). Exercises the overrun policy and the systemd watchdog.
  double stall_at_s = -1.0, stall_for_s = 0.0;
  bool print_summary = true;
  // field job: --sim --job FILE drives the simulated rig over the job's field; --field-map
  // writes the map the plot is drawn from (local frame JSON).
  std::string job, field_map;
  // --job: the as-applied record (GeoPackage); an existing file of the same job is resumed.
  std::string record_gpkg;
  // --job, two sprayers one field: drive the route backwards (last leg first); keep simulated
  // time in step with this many other rigs' coverage on the DDS domain ([dds] enabled); write
  // the true track and coverage (JSON) for the two-sprayer figures.
  bool reverse_route = false;
  int lockstep_peers = 0;
  std::string truth_out;
};

struct DaemonOutcome {
  int exit_code = 0;       // 0 ok, 3 real-time setup refused
  nlohmann::json report;   // what --report writes
  std::vector<SupervisorEvent> events;  // every supervisor transition and fault change, in order
};

// Throws ConfigError, can::DbcError, std::invalid_argument (bad settings) or
// std::runtime_error (bus, files) before the loop starts.
DaemonOutcome run_daemon(const DaemonOptions& options);

struct RigConfig;
class ControllerBank;
struct CommandLimits;
// The limits every DDS operator command is checked against: the [operator] and supervisor
// limits, the section count and the laws the bank built.
CommandLimits command_limits(const RigConfig& config, const ControllerBank& bank);

}  // namespace spray::daemon
