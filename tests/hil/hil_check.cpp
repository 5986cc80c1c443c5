// Checks what tests/hil/hil.sh left behind (spray-rigd and spray-rig-sim as two processes on
// vcan0): the rig's plant-truth dose error, the daemon's counters for the injected frames, error
// frames and the interface down/up, and the candump capture's ids and rates against the DBC.
// Functional checks only: the VM's clocks are emulated (platform.md), so rates get wide bands.
// Prints every figure; exits 1 when a check fails.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "spray/can/candump_log.hpp"
#include "spray/can/dbc_parser.hpp"

namespace {

int g_failures = 0;

void check(bool ok, const std::string& what) {
  std::printf("hil_check: %s %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok) ++g_failures;
}

nlohmann::json load_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open (did the process write its report?)");
  return nlohmann::json::parse(in);
}

double num(const nlohmann::json& j, const char* a, const char* b) {
  if (!j.contains(a) || !j[a].contains(b) || !j[a][b].is_number()) return std::nan("");
  return j[a][b].get<double>();
}


}  // namespace

int main(int argc, char** argv) {
  std::string dir = ".", dbc_path = "rig-a.dbc", scenario_name;
  double scenario_s = 0, tolerance_pct = 3.0, loop_hz = 1000.0;
  int injected_rejects = 0, injected_errors = 0;
  bool link_cycle = false, strict = false;
  double max_late_pct = 2.0;
  CLI::App app{"hil_check: assertions on a spray-rigd + spray-rig-sim run on vcan"};
  app.add_option("--dir", dir, "directory with sim.json, daemon.json, daemon.log, candump.log");
  app.add_option("--dbc", dbc_path, "the DBC both ran with");
  app.add_option("--scenario", scenario_name, "scenario name both reports must carry")->required();
  app.add_option("--scenario-duration", scenario_s, "seconds")->required();
  app.add_option("--dose-tolerance", tolerance_pct, "allowed |dose error| in %");
  app.add_option("--loop-rate-hz", loop_hz, "loop rate both ran at (caps the 1 ms messages)")
      ->check(CLI::PositiveNumber);
  app.add_option("--injected-rejects", injected_rejects, "wrong-source frames cansend injected");
  app.add_option("--injected-errors", injected_errors, "error frames cansend injected");
  app.add_flag("--link-cycle", link_cycle, "the interface was taken down and up");
  app.add_option("--max-overrun-pct", max_late_pct,
                 "judge the dose only when the daemon overran at most this % of its cycles "
                 "(the rig: twice that)");
  app.add_flag("--strict", strict, "judge the dose error whatever the timing");
  CLI11_PARSE(app, argc, argv);

  try {
    const nlohmann::json sim = load_json(dir + "/sim.json");
    const nlohmann::json d = load_json(dir + "/daemon.json");

    // --- the rig's plant truth -------------------------------------------------------------
    check(sim.value("scenario", "") == scenario_name && d.value("scenario", "") == scenario_name,
          "both ran scenario " + scenario_name);
    check(d.value("mode", "") == "can" && d.value("time", "") == "real",
          "daemon ran on SocketCAN in real time (mode " + d.value("mode", "?") + ")");
    const double metrics_s = sim.value("metrics_s", 0.0);
    check(metrics_s >= 0.99 * scenario_s, fmt::format("rig recorded {:.3f} s of the scenario", metrics_s));
    const auto& dose = sim["control"]["dose_error_pct"];
    const std::string dose_what =
        (dose.is_number() ? fmt::format("dose error {:+.2f} %", dose.get<double>())
                          : std::string("dose error n/a")) +
        fmt::format(" within +/-{:.1f} %", tolerance_pct);
    // The dose follows the loop's timing: a starved VM (overruns skip cycles, late wake-ups trip
    // the 5 ms pressure_stale hold) moves it by several %. Judged only when both kept time.
    const double overrun_pct = 100.0 * num(d, "loop", "overruns") / num(d, "loop", "cycles");
    const double late_pct = 100.0 * num(sim, "loop", "late_cycles") / num(sim, "loop", "cycles");
    if (strict || (overrun_pct <= max_late_pct && late_pct <= 2 * max_late_pct)) {
      check(dose.is_number() && std::fabs(dose.get<double>()) <= tolerance_pct, dose_what);
    } else {
      check(dose.is_number(), "dose error computed");
      std::printf("hil_check: SKIP %s not judged: daemon overruns %.1f %% of cycles (limit %.0f %%), "
                  "rig late %.1f %% (limit %.0f %%): the VM did not keep time (--strict judges "
                  "anyway)\n",
                  dose_what.c_str(), overrun_pct, max_late_pct, late_pct, 2 * max_late_pct);
    }
    std::printf("hil_check: figures: IAE %.3f bar*s, L2 %.4f bar, on-rate distance %.1f %%, "
                "applied %.3f L of %.3f L\n",
                num(sim, "control", "iae_bar_s"), num(sim, "control", "l2_bar"),
                num(sim, "control", "on_rate_distance_pct"), num(sim, "control", "applied_volume_l"),
                num(sim, "control", "target_volume_l"));
    const double status = num(sim, "daemon_status", "frames");
    check(status >= 0.5 * 10.0 * scenario_s,
          fmt::format("rig decoded {:.0f} RigStatus frames (10 Hz)", status));
    const double cmds = num(sim, "nodes", "valve_commands");
    check(cmds >= 0.2 * loop_hz * scenario_s,
          fmt::format("rig took {:.0f} valve commands (one per daemon cycle)", cmds));
    std::printf("hil_check: rig loop: %.0f cycles, %.0f late (caught up), wake-up p99 %.0f us, "
                "max %.0f us; daemon loop: %.0f cycles, %.0f overruns, wake-up p99 %.0f us, max "
                "%.0f us\n",
                num(sim, "loop", "cycles"), num(sim, "loop", "late_cycles"),
                sim["loop"]["wakeup_latency_us"].value("p99", 0.0),
                sim["loop"]["wakeup_latency_us"].value("max", 0.0), num(d, "loop", "cycles"),
                num(d, "loop", "overruns"), d["loop"]["wakeup_latency_us"].value("p99", 0.0),
                d["loop"]["wakeup_latency_us"].value("max", 0.0));
    // One machine-readable line for tools/vcan_vm/measure-harnesses.sh.
    std::printf("HIL-LOOP-FIGURES daemon_cycles=%.0f daemon_overruns=%.0f daemon_p50_us=%.0f "
                "daemon_p99_us=%.0f daemon_max_us=%.0f rig_cycles=%.0f rig_late=%.0f "
                "rig_p99_us=%.0f dose_error_pct=%.2f\n",
                num(d, "loop", "cycles"), num(d, "loop", "overruns"),
                d["loop"]["wakeup_latency_us"].value("p50", 0.0),
                d["loop"]["wakeup_latency_us"].value("p99", 0.0),
                d["loop"]["wakeup_latency_us"].value("max", 0.0), num(sim, "loop", "cycles"),
                num(sim, "loop", "late_cycles"), sim["loop"]["wakeup_latency_us"].value("p99", 0.0),
                num(sim, "control", "dose_error_pct"));

    // --- what the daemon counted -------------------------------------------------------------
    const double rejects = num(d, "can", "decode_rejects");
    check(rejects >= injected_rejects,
          fmt::format("daemon counted {:.0f} decode rejects", rejects) +
              " (injected " + std::to_string(injected_rejects) + " wrong-source speed frames)");
    const double errs = num(d, "can", "error_frames");
    check(errs >= injected_errors, fmt::format("daemon counted {:.0f} error frames", errs) + " (injected " +
                                       std::to_string(injected_errors) + ")");
    if (injected_errors > 0)
      check(num(d, "can", "protocol_errors") >= 1, fmt::format("daemon counted {:.0f} protocol errors",
                                                       num(d, "can", "protocol_errors")));
    if (link_cycle) {
      check(num(d, "can", "reopens") >= 1,
            fmt::format("daemon reopened its socket {:.0f} time(s) after link down/up", num(d, "can", "reopens")));
      const double off = d["supervisor"]["fault_counts"].value("can_bus_off", 0.0);
      check(off >= 1, fmt::format("supervisor raised can_bus_off {:.0f} time(s)", off));
      check(num(sim, "can", "reopens") >= 1, "the rig reopened its socket too");
      std::ifstream log(dir + "/daemon.log");
      std::stringstream ss;
      ss << log.rdbuf();
      check(ss.str().find("fault raised: can_bus_off") != std::string::npos,
            "daemon log has the supervisor event 'fault raised: can_bus_off'");
    }
  } catch (const std::exception& e) {
    check(false, std::string("reports: ") + e.what());
  }

  // --- the capture: every periodic DBC message at about its cycle time ---------------------
  try {
    const spray::can::DbcDatabase db = spray::can::load_dbc_file(dbc_path);
    const auto entries = spray::can::CandumpReader::read_all(dir + "/candump.log");
    struct Seen {
      std::size_t n = 0;
      int64_t first = 0, last = 0;
    };
    std::map<std::pair<uint32_t, bool>, Seen> seen;
    for (const auto& e : entries) {
      Seen& s = seen[{e.frame.id, e.frame.extended}];
      if (s.n++ == 0) s.first = e.frame.timestamp_ns;
      s.last = e.frame.timestamp_ns;
    }
    check(!entries.empty(), "candump captured " + std::to_string(entries.size()) + " frames");
    std::size_t expected = 0;
    for (const auto& m : db.messages) {
      if (!m.cycle_time_ms) continue;
      const auto it = seen.find({m.id, m.extended});
      // Speed: the simulated tractor sends one of the three PGNs (sim.speed_source).
      if (it == seen.end() && m.transmitter == "TractorECU") continue;
      ++expected;
      if (it == seen.end()) {
        check(false, "candump has " + m.name);
        continue;
      }
      const Seen& s = it->second;
      const double span = static_cast<double>(s.last - s.first) * 1e-9;
      const double hz = span > 0 ? static_cast<double>(s.n - 1) / span : 0.0;
      // Both step at the loop rate: a 1 ms message goes out once per cycle.
      const double nominal = std::min(1000.0 / *m.cycle_time_ms, loop_hz);
      char what[200];
      std::snprintf(what, sizeof what, "%-28s 0x%08X %7zu frames, %7.1f Hz (nominal %.0f Hz, %s)",
                    m.name.c_str(), m.id, s.n, hz, nominal, m.transmitter.c_str());
      // Wide: in the VM a 1 kHz loop manages ~500 cycles/s; a wrong period or a dead sender is
      // still caught.
      check(hz >= 0.2 * nominal && hz <= 1.5 * nominal, what);
    }
    check(expected >= 10, std::to_string(expected) + " periodic messages checked");
    std::size_t foreign = 0;
    for (const auto& [key, s] : seen)
      if (db.find_message(key.first, key.second) == nullptr) foreign += s.n;
    check(static_cast<int>(foreign) >= injected_rejects,
          std::to_string(foreign) + " frames outside the DBC (the injected ones)");
  } catch (const std::exception& e) {
    check(false, std::string("candump: ") + e.what());
  }
  return g_failures == 0 ? 0 : 1;
}
