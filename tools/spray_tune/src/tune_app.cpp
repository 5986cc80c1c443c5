#include "spray/tune/tune_app.hpp"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "spray/can/dbc_parser.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/controller_bank.hpp"
#include "spray/daemon/daemon_app.hpp"
#include "spray/daemon/rig_config.hpp"

namespace spray::tune {
namespace {

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot write: " + std::strerror(errno));
  f << text;
  if (!f) throw std::runtime_error(path + ": write failed");
}

daemon::RigConfig load(const std::string& config, const std::vector<std::string>& sets,
                       const std::vector<std::string>& more = {}) {
  daemon::ConfigDocument doc = daemon::ConfigDocument::load_file(config);
  for (const auto& s : sets) doc.apply_override(s);
  for (const auto& s : more) doc.apply_override(s);
  return daemon::load_rig_config(doc);
}

std::set<std::string> chosen(const std::vector<std::string>& asked, const std::vector<std::string>& known,
                             const char* kind) {
  if (asked.empty()) return {known.begin(), known.end()};
  std::set<std::string> s;
  for (const auto& a : asked) {
    if (std::find(known.begin(), known.end(), a) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw std::invalid_argument(fmt::format("--experiments: '{}' is not an experiment of a {} rig (known: {})", a,
                                              kind, list));
    }
    s.insert(a);
  }
  return s;
}

nlohmann::json steps_json(const std::vector<StepFigures>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& s : v)
    a.push_back({{"t_s", s.t_s}, {"from_bar", s.from_bar}, {"to_bar", s.to_bar},
                 {"settling_s", s.settling_s ? nlohmann::json(*s.settling_s) : nlohmann::json(nullptr)},
                 {"overshoot_pct", s.overshoot_pct}, {"steady_state_error_pct", s.sse_pct}});
  return a;
}

}  // namespace

Evaluation evaluate_on_scenario(const std::string& config, const std::vector<std::string>& sets,
                                const std::vector<std::string>& overrides, const std::string& scenario) {
  Evaluation e;
  e.scenario = scenario;
  auto run = [&](const std::vector<std::string>& extra, std::vector<StepFigures>& steps, double& iae, double& l2) {
    daemon::DaemonOptions d;
    d.config = config;
    d.sim = true;
    d.scenario = scenario;
    d.sets = sets;
    d.sets.insert(d.sets.end(), extra.begin(), extra.end());
    d.quiet = true;
    d.print_summary = false;
    std::atomic<bool> stop{false};
    d.stop = &stop;
    const auto level = spdlog::get_level();
    spdlog::set_level(spdlog::level::warn);
    const daemon::DaemonOutcome out = daemon::run_daemon(d);
    spdlog::set_level(level);
    const auto& c = out.report.at("control");
    iae = c.at("iae_bar_s").get<double>();
    l2 = c.at("l2_bar").get<double>();
    for (const auto& s : c.at("steps")) {
      StepFigures f;
      f.t_s = s.at("t_s").get<double>();
      f.from_bar = s.at("from_bar").get<double>();
      f.to_bar = s.at("to_bar").get<double>();
      if (!s.at("settling_s").is_null()) f.settling_s = s.at("settling_s").get<double>();
      f.overshoot_pct = s.at("overshoot_pct").get<double>();
      f.sse_pct = s.at("steady_state_error_pct").get<double>();
      steps.push_back(f);
    }
  };
  run({}, e.shipped, e.iae_shipped, e.l2_shipped);
  run(overrides, e.tuned, e.iae_tuned, e.l2_tuned);
  return e;
}

std::string evaluation_table(const Evaluation& e) {
  auto cell = [](const StepFigures& s) {
    return fmt::format("{:>7s} / {:5.1f} / {:5.2f}", s.settling_s ? fmt::format("{:.3f}", *s.settling_s) : "never",
                       s.overshoot_pct, s.sse_pct);
  };
  std::string t = fmt::format("spray-rigd --sim on {} (settling s / overshoot % / steady-state error %):\n", e.scenario);
  t += fmt::format("  {:16s}  {:27s}  {:27s}\n", "step", "shipped config", "tuned");
  for (std::size_t i = 0; i < std::max(e.shipped.size(), e.tuned.size()); ++i) {
    const StepFigures& a = i < e.shipped.size() ? e.shipped[i] : e.tuned[i];
    t += fmt::format("  {:5.2f} -> {:5.2f} bar  {:27s}  {:27s}\n", a.from_bar, a.to_bar,
                     i < e.shipped.size() ? cell(e.shipped[i]) : "", i < e.tuned.size() ? cell(e.tuned[i]) : "");
  }
  t += fmt::format("  IAE bar·s / L2 bar   {:.3f} / {:.4f}          {:.3f} / {:.4f}\n", e.iae_shipped, e.l2_shipped,
                   e.iae_tuned, e.l2_tuned);
  return t;
}

TuneOutcome run_tune(const TuneOptions& o) {
  const daemon::RigConfig cfg = load(o.config, o.sets);
  const can::DbcDatabase db = can::load_dbc_file(cfg.dbc_path);
  const bool volts = cfg.loop.actuator == daemon::ActuatorKind::MotorVoltage;
  const std::set<std::string> which =
      volts ? chosen(o.experiments, kRigAExperiments, "motor_voltage") : chosen(o.experiments, kRigBExperiments, "time_proportioning");
  if (!o.evaluate.empty() && !o.sim) throw std::invalid_argument("--evaluate runs the simulated rig: it needs --sim");

  std::unique_ptr<RigSession> session =
      o.sim ? RigSession::simulated(cfg, db) : RigSession::socketcan(cfg, db, o.can, o.own_node);
  if (o.sim_script && session->world() != nullptr) session->set_script(o.sim_script);

  TuneOutcome out;
  out.report["tool"] = "spray-tune";
  out.report["config"] = cfg.identity;
  out.report["rig"] = cfg.rig_name;
  out.report["mode"] = o.sim ? "sim" : "can " + (o.can.empty() ? cfg.can_interface : o.can);
  out.report["experiments"] = std::vector<std::string>(which.begin(), which.end());
  auto finish_report = [&] {
    const SessionStats& st = session->stats();
    out.report["session"] = {{"cycles", st.cycles}, {"loop_rate_hz", cfg.loop_rate_hz},
                             {"experiment_time_s", session->now_s()}, {"overruns", st.overruns},
                             {"max_lateness_ms", st.max_lateness_ms}};
    if (!o.report.empty()) write_text(o.report, out.report.dump(2) + "\n");
  };
  try {
    if (volts) {
      out.rig_a = run_rig_a(*session, cfg, which, o.rig_a, o.smc2);
      out.fragment = rig_a_fragment(*out.rig_a, cfg, o.smc2);
      out.report["identified"] = rig_a_report(*out.rig_a);
      out.summary = rig_a_summary(*out.rig_a);
    } else {
      out.rig_b = run_rig_b(*session, cfg, which, o.rig_b, rig_b_analysis_params(cfg, o.fopdt_method, o.detune));
      out.fragment = rig_b_fragment(*out.rig_b, cfg);
      out.report["identified"] = rig_b_report(*out.rig_b);
      out.summary = rig_b_summary(*out.rig_b);
    }
  } catch (const ExperimentAborted& e) {
    out.exit_code = kExitAborted;
    out.abort = e.reason();
    out.message = e.what();
    out.report["aborted"] = {{"reason", to_string(e.reason())}, {"t_s", e.t_s()}, {"p_filt_bar", e.p_filt_bar()},
                             {"message", e.what()}};
    finish_report();
    return out;
  } catch (const ExperimentFailed& e) {
    out.exit_code = kExitFailed;
    out.message = e.what();
    out.report["failed"] = e.what();
    finish_report();
    return out;
  }
  out.overrides = to_overrides(out.fragment);
  out.report["overrides"] = out.overrides;
  // The same check spray-rigd --check-config makes, on the config with the tuned values.
  try {
    const daemon::RigConfig tuned = load(o.config, o.sets, out.overrides);
    daemon::ControllerBank bank(tuned.controllers,
                                volts ? control::OutputKind::MotorVoltage : control::OutputKind::AperturePercent,
                                false);
    out.report["check_config"] = "OK";
  } catch (const std::exception& e) {
    out.exit_code = kExitFailed;
    out.message = std::string("the tuned values do not pass the config check: ") + e.what();
    out.report["check_config"] = e.what();
  }
  if (!o.out.empty()) write_text(o.out, to_toml(out.fragment));
  if (!o.overrides.empty()) {
    std::string lines;
    for (const auto& s : out.overrides) lines += "--set=" + s + "\n";
    write_text(o.overrides, lines);
  }
  if (out.exit_code == 0 && !o.evaluate.empty()) {
    out.evaluation = evaluate_on_scenario(o.config, o.sets, out.overrides, o.evaluate);
    out.report["evaluation"] = {{"scenario", o.evaluate},
                                {"shipped", {{"iae_bar_s", out.evaluation->iae_shipped}, {"l2_bar", out.evaluation->l2_shipped},
                                             {"steps", steps_json(out.evaluation->shipped)}}},
                                {"tuned", {{"iae_bar_s", out.evaluation->iae_tuned}, {"l2_bar", out.evaluation->l2_tuned},
                                           {"steps", steps_json(out.evaluation->tuned)}}}};
    out.summary += evaluation_table(*out.evaluation);
  }
  finish_report();
  return out;
}

}  // namespace spray::tune
