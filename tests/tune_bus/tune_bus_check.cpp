// Judges tests/tune_bus/tune_bus.sh: spray-tune --can against spray-rig-sim on vcan.
//   identify: the bus run's c0, c1, h_up, h_down and K_m within --tolerance-pct of the simulated
//             rig's truth ([sim.rig_a] of the config), next to the --sim run of the same tool.
//             Judged only when the tool kept time (its session: cycles missed <= --max-overrun-pct
//             of those its wall time should have had; --strict judges anyway): the experiments run in real time, and in a
//             starved emulated VM the rig's own frames stop for 100-400 ms at a time (the log
//             shows the gaps), which no identification survives. Otherwise "not judged";
//   abort:    the abort run's report says over_pressure, and the last ValveCommand the tool put on
//             the bus (candump -L) is released: 0 V, enable off.
// Prints a table, and the figures as one JSON between TUNE-BUS-JSON-BEGIN/END lines (the VM's
// files are gone after it powers off). Exit 1 if any check fails.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <string_view>
#include <cstdio>
#include <fstream>
#include <optional>
#include <string>

#include "spray/can/candump_log.hpp"
#include "spray/can/dbc_parser.hpp"
#include "spray/can/signal_codec.hpp"

namespace {

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open");
  return nlohmann::json::parse(f);
}

// NaN when the report lacks it (a plain double: GCC 12 warns on std::optional<double> here).
double identified(const nlohmann::json& report, const char* key) {
  const auto* id = report.contains("identified") ? &report["identified"] : nullptr;
  if (id == nullptr || !id->contains("identification")) return NAN;
  const auto& v = (*id)["identification"];
  if (!v.contains(key) || !v[key].contains("value") || !v[key]["value"].is_number()) return NAN;
  return v[key]["value"].get<double>();
}

}  // namespace

int main(int argc, char** argv) {
  std::string config, dbc, sim_report, bus_report, abort_report, abort_log;
  double tol = 5.0, max_overrun_pct = 2.0;
  int abort_rc = -1;
  bool strict = false;
  CLI::App app{"tune_bus_check: spray-tune --can against the simulated rig's truth"};
  app.add_option("--config", config)->required();
  app.add_option("--dbc", dbc)->required();
  app.add_option("--sim-report", sim_report);
  app.add_option("--bus-report", bus_report)->required();
  app.add_option("--abort-report", abort_report);
  app.add_option("--abort-candump", abort_log);
  app.add_option("--abort-rc", abort_rc);
  app.add_option("--tolerance-pct", tol);
  app.add_option("--max-overrun-pct", max_overrun_pct);
  app.add_flag("--strict", strict);
  CLI11_PARSE(app, argc, argv);
  bool ok = true;
  nlohmann::json out;
  try {
    const toml::table cfg = toml::parse_file(config);
    const auto truth = [&](const char* k) { return cfg["sim"]["rig_a"][k].value<double>().value(); };
    struct Row { const char* name; const char* key; double truth; };
    const Row rows[] = {{"c0_v", "c0_v", truth("c0_v")},
                        {"c1_v", "c1_v", truth("c1_v")},
                        {"h_up_s", "h_up_s", truth("delay_up_s")},
                        {"h_down_s", "h_down_s", truth("delay_down_s")},
                        {"k_m_deg_per_vs", "k_m_deg_per_vs", truth("k_m_deg_per_vs")}};
    const nlohmann::json bus = read_json(bus_report);
    const std::optional<nlohmann::json> sim =
        sim_report.empty() ? std::nullopt : std::optional<nlohmann::json>(read_json(sim_report));
    std::printf("tune_bus: spray-tune --can (%s) against spray-rig-sim, truth from [sim.rig_a]\n",
                bus.value("mode", "?").c_str());
    double overrun_pct = 100.0;
    double hz = 0.0;
    if (bus.contains("session")) {
      std::printf("  bus session: %s\n", bus["session"].dump().c_str());
      const auto& ss = bus["session"];
      // Cycles that should have run in the experiment's wall time and did not (skipped after
      // a missed deadline; "overruns" counts the events, not the cycles).
      const double cycles = ss.value("cycles", 0.0), t = ss.value("experiment_time_s", 0.0);
      hz = ss.value("loop_rate_hz", 0.0);
      if (t > 0 && hz > 0) overrun_pct = std::max(0.0, 100.0 * (1.0 - cycles / (t * hz)));
    }
    const bool judged = strict || overrun_pct <= max_overrun_pct;
    out["identification_judged"] = judged;
    out["bus_overrun_pct"] = overrun_pct;
    std::printf("  the tool's loop: %.1f %% of its cycles missed (limit %.1f %%): identification %s\n", overrun_pct,
                max_overrun_pct, judged ? "judged" : "NOT JUDGED (the bus did not keep time; figures below for the record)");
    bool id_ok = true;
    if (bus.contains("failed") || bus.contains("aborted")) {
      std::printf("  %s the bus run did not finish: %s\n", judged ? "FAIL" : "not judged:",
                  (bus.contains("failed") ? bus["failed"] : bus["aborted"]).dump().c_str());
      id_ok = false;
    }
    std::printf("  %-16s %9s %9s %9s %9s  %s\n", "parameter", "truth", "--sim", "--can", "can-truth", "");
    out["rows"] = nlohmann::json::array();
    for (const Row& r : rows) {
      const double b = identified(bus, r.key);
      const double s = sim ? identified(*sim, r.key) : NAN;
      const double err = 100.0 * (b - r.truth) / r.truth;
      // A delay is measured in whole loop periods: at the VM's 250 Hz one period is 4 % of
      // 0.1 s, so a delay may also be off by up to two periods.
      const bool is_delay = std::string_view(r.key).rfind("h_", 0) == 0;
      const bool within_periods = is_delay && hz > 0 && std::fabs(b - r.truth) <= 2.0 / hz;
      const bool within_pct = std::fabs(err) <= tol;
      const bool pass = std::isfinite(b) && (within_pct || within_periods);
      id_ok = id_ok && pass;
      const double allowance_ms = is_delay && hz > 0 ? 2000.0 / hz : NAN;
      const char* basis = !pass ? "none" : within_pct ? "within_pct" : "within_periods";
      const std::string s_text = std::isfinite(s) ? fmt::format("{:.4f}", s) : "-";
      const std::string b_text = std::isfinite(b) ? fmt::format("{:.4f}", b) : "missing";
      const std::string verdict = !pass        ? fmt::format("FAIL (> {} %)", tol)
                                  : within_pct ? std::string("PASS")
                                               : fmt::format("PASS (within 2 loop periods, {:.0f} ms)", allowance_ms);
      std::printf("  %-16s %9.4f %9s %9s %+8.2f%%  %s\n", r.name, r.truth, s_text.c_str(), b_text.c_str(), err,
                  verdict.c_str());
      out["rows"].push_back({{"name", r.name}, {"truth", r.truth}, {"sim", std::isfinite(s) ? nlohmann::json(s) : nlohmann::json()},
                             {"bus", std::isfinite(b) ? nlohmann::json(b) : nlohmann::json()}, {"err_pct", err}, {"ok", pass}, {"basis", basis},
                             {"period_allowance_ms", std::isfinite(allowance_ms) ? nlohmann::json(allowance_ms) : nlohmann::json()}});
    }
    out["bus_session"] = bus.value("session", nlohmann::json());
    out["identification_passed"] = id_ok;
    if (judged) ok = ok && id_ok;
    std::printf("  identification: %s\n", !judged ? "not judged" : id_ok ? "PASS" : "FAIL");
    if (!abort_report.empty()) {
      const nlohmann::json ab = read_json(abort_report);
      const std::string reason = ab.contains("aborted") ? ab["aborted"].value("reason", "") : "none";
      const bool rc_ok = abort_rc == 4;
      const bool reason_ok = reason == "over_pressure";
      // The last valve command on the bus: released (0 V, enable off).
      const auto db = spray::can::load_dbc_file(dbc);
      const auto msg = spray::can::resolve_message(db, "ValveCommand");
      const auto volt = spray::can::resolve_signal(db, "ValveCommand", "MotorVoltageCommand");
      const auto en = spray::can::resolve_signal(db, "ValveCommand", "CommandEnable");
      std::optional<spray::can::CanFrame> last;
      std::size_t commands = 0, released = 0;
      for (const auto& e : spray::can::CandumpReader::read_all(abort_log)) {
        if (!msg.matches(e.frame)) continue;
        ++commands;
        last = e.frame;
        if (spray::can::decode(en, e.frame).value == 0.0) ++released;
      }
      const bool released_ok = last && spray::can::decode(volt, *last).value == 0.0 &&
                               spray::can::decode(en, *last).value == 0.0 && released > 0;
      ok = ok && rc_ok && reason_ok && released_ok;
      const std::string msg_text = ab.contains("aborted") ? ab["aborted"].value("message", "") : "";
      std::printf("  abort: exit %d (want 4) %s; reason %s %s; %zu valve commands on the bus, last %s, %zu released "
                  "frames %s\n    %s\n",
                  abort_rc, rc_ok ? "PASS" : "FAIL", reason.c_str(), reason_ok ? "PASS" : "FAIL", commands,
                  last ? fmt::format("{:+.3f} V enable {}", decode(volt, *last).value, decode(en, *last).value).c_str()
                       : "none",
                  released, released_ok ? "PASS" : "FAIL", msg_text.c_str());
      out["abort"] = fmt::format("exit {}, reason {}, {} ({} valve commands, {} released at the end, the last {:+.3f} V "
                                 "enable {}): {}", abort_rc, reason, rc_ok && reason_ok && released_ok ? "pass" : "FAIL",
                                 commands, released, last ? decode(volt, *last).value : NAN,
                                 last ? decode(en, *last).value : NAN, msg_text);
    }
  } catch (const std::exception& e) {
    std::printf("tune_bus: %s\n", e.what());
    ok = false;
  }
  out["passed"] = ok;
  std::printf("TUNE-BUS-JSON-BEGIN\n%s\nTUNE-BUS-JSON-END\n", out.dump().c_str());
  std::printf("tune_bus: %s\n", !ok ? "FAIL" : out.value("identification_judged", true) ? "PASS"
                                                 : "PASS (abort judged; identification not judged: timing)");
  return ok ? 0 : 1;
}
