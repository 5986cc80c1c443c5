// spray-rig-sim: the simulated rig (plant, tractor, CAN nodes) on a real CAN interface, as the
// other end of spray-rigd in hardware-in-the-loop runs (tests/hil, tools/vcan_vm/README.md).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>

#include "spray/can/dbc.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/rig_sim/rig_sim.hpp"

int main(int argc, char** argv) {
  spray::rigsim::RigSimOptions o;
  CLI::App app{"spray-rig-sim: the simulated sprayer rig on a SocketCAN interface"};
  app.add_option("--config,-c", o.config, "rig configuration (TOML), the daemon's")->required();
  app.add_option("--can", o.can, "CAN interface (default: the config's can.interface)");
  app.add_option("--scenario", o.scenario, "scenario file: speed profile, operator intent");
  app.add_option("--duration", o.duration_s, "seconds to run (default: the scenario's length)");
  app.add_option("--report", o.report, "write the plant-truth report as JSON");
  app.add_option("--set", o.sets, "override a config value: dotted.key=value (repeatable)");
  app.add_option("--daemon-node", o.daemon_node, "DBC node whose messages are received")
      ->capture_default_str();
  app.add_option("--priority", o.priority, "SCHED_FIFO priority (default: loop.priority - 1)")
      ->check(CLI::Range(1, 99));
  app.add_option("--wait-for-daemon", o.wait_for_daemon_s,
                 "hold the scenario until the daemon's first frame, at most S seconds")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--fault", o.faults,
                 "inject a device fault KIND@AT[:FOR] on the scenario clock (repeatable): "
                 "pressure_silent, pressure_nan, pressure_range, pressure_dlc, speed_silent, "
                 "speed_not_available, speed_error, speed_wrong_source, valve_heartbeat_lost, "
                 "valve_stuck, section_mismatch; a marker frame 0x7F0 [kind+1, on] dates each");
  bool no_rt = false;
  app.add_flag("--no-rt", no_rt, "do not try SCHED_FIFO / mlockall");
  app.add_flag("--quiet,-q", o.quiet, "no summary on stdout");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  o.realtime = !no_rt;
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %v");
  try {
    return spray::rigsim::run_rig_sim(o).exit_code;
  } catch (const spray::daemon::ConfigError& e) {
    std::fprintf(stderr, "spray-rig-sim: configuration error: %s\n", e.what());
    return 2;
  } catch (const spray::can::DbcError& e) {
    std::fprintf(stderr, "spray-rig-sim: DBC error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "spray-rig-sim: invalid setting: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spray-rig-sim: %s\n", e.what());
    return 1;
  }
}
