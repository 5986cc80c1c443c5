// spray-tune: identifies a rig through the daemon's own CAN path and writes a tuned controller
// config (docs/tuning.md).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>

#include "spray/can/dbc.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/tune/tune_app.hpp"

namespace {

constexpr const char* kFooter = R"(Experiments, by the config's actuator.kind:
  motor_voltage (Rig A, integrating valve; 002):
    deadzone  slow voltage ramp from 0 V in each direction until the pressure moves: breakaway c1
    delay     pulses from rest in each direction: command to the onset of the pressure change
    gain      pulses at several voltages: valve speed vs voltage through the config's map -> K_m, c0
    step      a small step just past the dead zone: reaction curve -> PI/PID by 000 Table 1
    sections  each section closed and reopened alone, 5 times, the valve held: command ->
              SectionFeedback per section and direction, dead time from the pressure's onset
    -> [controller.smc2] (K_m, c0, c1, h_hat_up/down, h_max, E < Theorem 1, u_d > K_m c1),
       [controller.pi], [controller.pid], [section_valves] close_s/open_s/dead_time_s,
       [section_compensation] section_switch_s
  time_proportioning (Rig B; 000):
    reaction  +-10 % aperture steps at several operating points (000 Table 2), FOPDT per step
    -> [[controller.gain_scheduled.opening/closing]] (000 Table 1 PI per band), [controller.pi],
       [controller.pi_split]

Safety: the sections are opened as the config's [nozzles] describes and stay so, but for one at a
time in 'sections' (also on an abort all are open: with a constant-flow pump, closing them sends
the pressure to the check valve). The
filtered pressure is watched against supervisor.soft_limit_bar (for supervisor.soft_limit_ms),
the pressure frame against can.pressure.stale_after_ms (and rejected frames), and the valve
node's heartbeat against supervisor.valve_heartbeat_timeout_ms. On any of them the experiment
aborts: valve released and motor stopped (0 V, output disabled), nothing written but the report,
exit status 4. On --can the tool sends as the daemon's DBC node: stop spray-rigd first.

Timing: --sim runs at the config's loop rate in simulated time (no sleeping); --can at the same
rate on absolute CLOCK_MONOTONIC deadlines, at normal priority (no SCHED_FIFO, no mlockall): the
analysis uses each sample's own timestamp, and a missed deadline is skipped and counted.

Use the result: mapfile -t T < tuned.args; spray-rigd --config FILE "${T[@]}" --check-config
Exit status: 0 done, 1 start-up failure (bus, files), 2 bad configuration or command line,
4 aborted by the safety watch, 5 an experiment did not show what it needed.)";

}  // namespace

int main(int argc, char** argv) {
  spray::tune::TuneOptions o;
  CLI::App app{"spray-tune: identify a rig (dead zone, delays, reaction curves) on the daemon's CAN path and "
               "write a tuned controller config"};
  app.footer(kFooter);
  app.add_option("--config,-c", o.config, "the rig's configuration (TOML), as spray-rigd reads it")->required();
  app.add_option("--set", o.sets, "override a config value: dotted.key=value (repeatable, as spray-rigd)");
  auto* sim = app.add_flag("--sim", o.sim, "the simulated rig of the config's [sim] on an in-process CAN bus");
  auto* can = app.add_option("--can", o.can, "SocketCAN interface of the rig");
  sim->excludes(can);
  app.add_option("--out,-o", o.out, "write the tuned controller sections here (TOML fragment)")->required();
  app.add_option("--report", o.report, "write every identified figure as JSON");
  app.add_option("--overrides", o.overrides, "write the tuned values as spray-rigd arguments, one --set=k=v a line");
  app.add_option("--experiments", o.experiments, "comma-separated subset (default: all of the actuator kind)")
      ->delimiter(',');
  app.add_option("--evaluate", o.evaluate,
                 "with --sim: run spray-rigd on this scenario with the shipped and the tuned values, print both");
  app.add_option("--operating-bar", o.rig_a.operating_bar, "Rig A: pressure the experiments start from "
                                                           "(default: middle of [nozzles] p_min..p_max)");
  app.add_option("--ramp-v-per-s", o.rig_a.ramp_v_per_s, "Rig A: dead-zone ramp rate")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--e-fraction", o.smc2.e_fraction, "Rig A: E as this fraction of Theorem 1's bound pi/(2 h_max)")
      ->capture_default_str()->check(CLI::Range(0.05, 0.95));
  app.add_option("--ud-margin-v", o.smc2.ud_margin_v, "Rig A: u_d = K_m (c1 + this)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--rig-b-points", o.rig_b.from_pct, "Rig B: apertures a; each [a, a+10 %] is stepped both ways")
      ->delimiter(',')->capture_default_str();
  app.add_option("--detune", o.detune, "Rig B: multiply Table 1's Kp by this (000 detunes by hand)")
      ->capture_default_str()->check(CLI::Range(0.05, 2.0));
  std::string method = "tangent";
  app.add_option("--fopdt-method", method, "Rig B: identify_fopdt method: tangent (000 Fig. 4) or two-point (Smith 28/63 %)")
      ->check(CLI::IsMember({"tangent", "two-point"}))->capture_default_str();
  app.add_option("--own-node", o.own_node, "DBC node the tool sends as (--can)")->capture_default_str();
  app.add_flag("--quiet,-q", o.quiet, "no summary on stdout");
  try {
    app.parse(argc, argv);
    if (!o.sim && o.can.empty()) throw CLI::RequiredError("--sim or --can IFACE");
    o.fopdt_method = method == "tangent" ? spray::control::FopdtMethod::TangentAnd63 : spray::control::FopdtMethod::TwoPoint28And63;
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints the help or the error
    return rc == 0 ? 0 : 2;
  }
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %v");
  try {
    const spray::tune::TuneOutcome out = spray::tune::run_tune(o);
    if (!o.quiet && !out.summary.empty()) std::printf("%s", out.summary.c_str());
    if (out.exit_code != 0) {
      std::fprintf(stderr, "spray-tune: %s\n", out.message.c_str());
      return out.exit_code;
    }
    if (!o.quiet) {
      std::printf("  wrote %s", o.out.c_str());
      if (!o.overrides.empty()) std::printf(", %s", o.overrides.c_str());
      if (!o.report.empty()) std::printf(", %s", o.report.c_str());
      std::printf(" (the config with the tuned values passes the daemon's config check)\n");
    }
    return 0;
  } catch (const spray::daemon::ConfigError& e) {
    std::fprintf(stderr, "spray-tune: configuration error: %s\n", e.what());
    return 2;
  } catch (const spray::can::DbcError& e) {
    std::fprintf(stderr, "spray-tune: DBC error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "spray-tune: invalid setting: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spray-tune: %s\n", e.what());
    return 1;
  }
}
