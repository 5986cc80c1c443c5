#pragma once
// Everything one rig's TOML file configures, bound into the plain parameter structs of the
// libraries (control, drivers, sim, daemon). Every key of config/rig-*.toml is read here, and
// only here; the shipped files document each key. Configuration time only.
#include <string>

#include "spray/daemon/config_document.hpp"
#include "spray/daemon/control_loop.hpp"
#include "spray/daemon/controller_bank.hpp"
#include "spray/daemon/cycle_scheduler.hpp"
#include "spray/daemon/rig_io.hpp"
#include "spray/daemon/rt_setup.hpp"
#include "spray/sim/sim_world.hpp"
#include "spray/daemon/supervisor.hpp"
#include "spray/dds/dds_settings.hpp"

namespace spray::daemon {

struct RigConfig {
  std::string source;          // the file it came from
  std::string identity;        // name#hash, for the Status topic
  std::string rig_name;
  std::string dbc_path;        // resolved against the config file's directory
  std::string can_interface;
  int can_receive_buffer_kib = 1024;
  double loop_rate_hz = 1000.0;
  RtSettings rt{};
  int io_fifo_priority = 20;   // the telemetry/DDS thread, below the loop; 0 = normal
  OverrunPolicy overrun{};
  ControlLoopConfig loop{};
  ControllersConfig controllers{};
  bool fuzzy_preload = false;
  RigIoConfig io{};
  SupervisorConfig supervisor{};
  DdsSettings dds{};
  sim::SimConfig sim{};
};

// Reads every key; throws ConfigError (file:line:column: key: message) on the first problem,
// including keys nobody reads. `doc` must already carry the --set overrides.
RigConfig load_rig_config(const ConfigDocument& doc);

}  // namespace spray::daemon
