#include "spray/tune/tuned_config.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "spray/tune/signal_analysis.hpp"

#include <fmt/format.h>

namespace spray::tune {
namespace {

const char* dir_name(int d) { return d > 0 ? "up" : "down"; }
const char* valve_dir(int d) { return d > 0 ? "opening" : "closing"; }

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

FragmentEntry num(std::string key, double v, int digits, std::string comment) {
  return {std::move(key), toml_float(v, digits), std::move(comment)};
}

nlohmann::json figure_json(const Figure& f) { return {{"value", f.value}, {"how", f.how}}; }

nlohmann::json gains_json(const control::PidGains& g) {
  return {{"kp", g.kp}, {"ti_s", std::isfinite(g.ti_s) ? nlohmann::json(g.ti_s) : nlohmann::json(nullptr)}, {"td_s", g.td_s}};
}

nlohmann::json model_json(const control::FopdtModel& m) {
  return {{"k", m.k}, {"tau_s", m.tau_s}, {"delay_s", m.delay_s}};
}

}  // namespace

std::string toml_float(double v, int digits) {
  std::string s = fmt::format("{:.{}f}", v, digits);
  if (s.front() == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);  // no "-0.00"
  if (s.find('.') == std::string::npos) s += ".0";
  return s;
}

std::string to_toml(const Fragment& f) {
  std::ostringstream o;
  for (const auto& h : f.header) o << "# " << h << '\n';
  for (const auto& b : f.blocks) {
    o << '\n';
    for (const auto& c : b.comment) o << "# " << c << '\n';
    for (const auto& row : b.rows) {
      o << (b.array ? "[[" : "[") << b.path << (b.array ? "]]" : "]") << '\n';
      std::size_t w = 0;
      for (const auto& e : row) w = std::max(w, e.key.size() + 3 + e.value.size());
      for (const auto& e : row) {
        const std::string kv = e.key + " = " + e.value;
        o << kv;
        if (!e.comment.empty()) o << std::string(w - kv.size() + 2, ' ') << "# " << e.comment;
        o << '\n';
      }
    }
  }
  return o.str();
}

std::vector<std::string> to_overrides(const Fragment& f) {
  std::vector<std::string> out;
  for (const auto& b : f.blocks) {
    if (b.array) {
      std::vector<std::string> rows;
      for (const auto& row : b.rows) {
        std::vector<std::string> kv;
        for (const auto& e : row) kv.push_back(e.key + " = " + e.value);
        rows.push_back("{" + join(kv, ", ") + "}");
      }
      out.push_back(b.path + "=[" + join(rows, ", ") + "]");
    } else {
      for (const auto& row : b.rows)
        for (const auto& e : row) out.push_back(b.path + "." + e.key + "=" + e.value);
    }
  }
  return out;
}

Fragment rig_a_fragment(const RigAResults& r, const daemon::RigConfig& cfg, const Smc2DesignParams& dp) {
  const Smc2Design& d = r.smc2;
  const auto& id = r.id;
  Fragment f;
  f.header = {fmt::format("spray-tune: controller parameters identified on rig '{}' ({})", cfg.rig_name, cfg.identity),
              fmt::format("operating point {:.2f} bar, all {} sections open; the valve angle is not measured: it is",
                          r.operating_bar, cfg.loop.nozzles_per_section.size()),
              "recovered from the pressure through the config's map (002 eq. 1), as the law does.",
              "Apply on top of the config it was tuned for, as --set overrides (spray-tune --overrides FILE writes",
              "them) or by pasting these tables over the same tables of that file."};
  FragmentBlock smc;
  smc.path = "controller.smc2";
  smc.comment = {"Sliding-mode law 2 (002 eq. 16/19): the plant figures the observer models, and the gains that follow."};
  std::vector<FragmentEntry> e;
  e.push_back(num("k_m_deg_per_vs", d.k_m, 3, "K_m: " + id.k_m_deg_per_vs.how));
  e.push_back(num("c0_v", d.c0, 2, "c0: " + id.c0_v.how));
  e.push_back(num("c1_v", d.c1, 2, "c1: " + id.c1_v.how));
  e.push_back({"h_hat_follows_direction", "true", "the delay was measured per motor direction, and differs"});
  e.push_back(num("h_hat_up_s", d.h_up, 3, "delay while raising the pressure: " + id.h_up_s.how));
  e.push_back(num("h_hat_down_s", d.h_down, 3, "delay while lowering it: " + id.h_down_s.how));
  e.push_back(num("h_max_s", d.h_max, 3,
                  fmt::format("(1 + {:.0f} %)·max(h_hat): margin for the estimate, Theorem 1 holds for the true h",
                              dp.h_max_margin * 100.0)));
  e.push_back(num("E", d.e, 2,
                  fmt::format("{:.2f}·pi/(2 h_max) = {:.2f}·{:.2f} (002 Theorem 1 bound): gain margin {:.1f} on "
                              "x' = -E x(t-h), phase margin {:.0f} deg",
                              dp.e_fraction, dp.e_fraction, d.e_bound, 1.0 / dp.e_fraction,
                              90.0 * (1.0 - dp.e_fraction))));
  e.push_back(num("u_d_v", d.u_d, 2,
                  fmt::format("K_m·(c1 + {:.2f} V): u_d/K_m = {:.2f} V > c1 (002 §4), m1 = u_d - K_m c1 = {:.2f} > 0 "
                              "(eq. 17-18), u_d > K_m c0 = {:.2f} (Theorem 2)",
                              dp.ud_margin_v, d.u_d / d.k_m, d.m1, d.k_m * d.c0)));
  e.push_back({"dead_zone_compensation", "false",
               "u_d/K_m > c1: the switching term itself drives the motor past the dead zone (002 §4)"});
  smc.rows.push_back(std::move(e));
  f.blocks.push_back(std::move(smc));

  if (r.sections) {
    const SectionTimingResults& st = *r.sections;
    auto list = [&](bool opening) {
      std::vector<std::string> v;
      for (const auto& x : st.valves) v.push_back(toml_float(opening ? x.open_s : x.close_s, 3));
      return "[" + join(v, ", ") + "]";
    };
    double slowest = 0.0;
    for (const auto& x : st.valves) slowest = std::max({slowest, x.open_s, x.close_s});
    const std::size_t n = st.valves.empty() ? 0 : st.valves.front().close_samples_s.size();
    const std::string how = fmt::format(
        "mean of {} switches per section, command to the SectionFeedback edge less half its {:.0f} ms frame; "
        "section 1 first",
        n, st.feedback_period_s * 1e3);
    const bool dead = std::isfinite(st.dead_time_s);
    FragmentBlock sv;
    sv.path = "section_valves";
    sv.comment = {fmt::format("Section valves, each closed and reopened alone at {:.2f} bar with the return valve held: "
                              "the daemon starts from these times and keeps measuring.",
                              st.operating_bar)};
    std::vector<FragmentEntry> se;
    se.push_back({"close_s", list(false), "closing: " + how});
    se.push_back({"open_s", list(true), "opening: " + how});
    if (dead) {
      se.push_back(num("dead_time_s", st.dead_time_s, 3,
                      fmt::format("pressure onset after the command (zero-phase [filters], line fit back to rest): "
                                  "median closing {:.3f} s, opening {:.3f} s, averaged",
                                  st.dead_close_s, st.dead_open_s)));
    } else {
      se.push_back({"dead_time_s", "-1.0", "no pressure onset found: not told, taken within [0, dead_max_s]"});
    }
    // Each valve's own, where its onsets were found; else the one figure; neither: not written.
    for (const bool opening : {false, true}) {
      std::vector<std::string> each;
      int own = 0;
      for (const auto& x : st.valves) {
        const double own_s = opening ? x.open_dead_s : x.close_dead_s;
        own += std::isfinite(own_s) ? 1 : 0;
        const double told = std::isfinite(own_s) ? own_s : st.dead_time_s;
        if (std::isfinite(told)) each.push_back(toml_float(told, 3));
      }
      if (each.size() != st.valves.size() || each.empty()) continue;
      se.push_back({opening ? "open_dead_s" : "close_dead_s", "[" + join(each, ", ") + "]",
                    fmt::format("{}: median pressure onset of each valve's {} switches; {} of {} valves showed one "
                                "(the others: dead_time_s); section 1 first",
                                opening ? "opening" : "closing", n, own, st.valves.size())});
    }
    sv.rows.push_back(std::move(se));
    f.blocks.push_back(std::move(sv));
    FragmentBlock sc;
    sc.path = "section_compensation";
    sc.rows.push_back({dead ? num("section_switch_s", std::max(0.0, slowest - st.dead_time_s), 3,
                                  "the slowest valve less the dead time: where one figure is used "
                                  "([section_valves] learn = false, the valve monitor's hold-off)")
                            : FragmentEntry{"section_switch_s", "-1.0",
                                            "not told as one figure: section_valves.open_s/close_s are"}});
    f.blocks.push_back(std::move(sc));
  }

  if (r.pi_source) {
    const auto& q = *r.pi_source;
    const std::string how = fmt::format(
        "000 Table 1 on the reaction curve of a {:.2f} V step {} (the slower direction): R = {:.3f} bar/(V s) per volt "
        "beyond c0, L = {:.3f} s",
        q.u_v, dir_name(q.direction), q.r_bar_per_vs, q.apparent_delay_s);
    FragmentBlock pi;
    pi.path = "controller.pi";
    pi.comment = {"PI and PID (output in volts) by the reaction curve of the integrating valve: Table 1 with k/tau = R.",
                  "They count the drive beyond the dead zone: run them with actuator.dead_zone_compensation_v = c0",
                  fmt::format("(= {:.2f} V; not set here, as it applies to every law).", d.c0)};
    pi.rows.push_back({num("kp", q.pi.kp, 3, "0.9/(R L), V/bar; " + how), num("ti_s", q.pi.ti_s, 3, "3.33 L")});
    f.blocks.push_back(std::move(pi));
    FragmentBlock pid;
    pid.path = "controller.pid";
    pid.rows.push_back({num("kp", q.pid.kp, 3, "1.2/(R L), V/bar (000 Table 1, PID row)"),
                        num("ti_s", q.pid.ti_s, 3, "2 L"), num("td_s", q.pid.td_s, 3, "0.5 L")});
    f.blocks.push_back(std::move(pid));
  }
  return f;
}

Fragment rig_b_fragment(const RigBResults& r, const daemon::RigConfig& cfg) {
  Fragment f;
  f.header = {fmt::format("spray-tune: controller parameters identified on rig '{}' ({})", cfg.rig_name, cfg.identity),
              fmt::format("000's reaction-curve experiment: {} aperture steps, FOPDT per step (identify_fopdt, tangent "
                          "+ 63 %), 000 Table 1 PI{}.",
                          r.reaction.size(), r.detune != 1.0 ? fmt::format(", Kp x {:.2f} (detuned)", r.detune) : ""),
              "Apply on top of the config it was tuned for, as --set overrides (spray-tune --overrides FILE writes",
              "them) or by pasting these tables over the same tables of that file."};
  auto band_block = [&](const std::vector<BandTuning>& bands, const char* name) {
    FragmentBlock b;
    b.path = std::string("controller.gain_scheduled.") + name;
    b.array = true;
    b.comment = {fmt::format("{} bands (000 Table 3 layout, from the config): model = mean of the steps in the band", name)};
    for (const auto& band : bands) {
      std::vector<std::string> steps;
      for (std::size_t i : band.steps)
        steps.push_back(fmt::format("{:.0f}->{:.0f} %", r.reaction[i].aperture_from_pct, r.reaction[i].aperture_to_pct));
      const std::string src = fmt::format("{}{}", band.borrowed ? "no step in this band; nearest: " : "", join(steps, ", "));
      b.rows.push_back({num("p_from_bar", band.p_from_bar, 2, ""), num("p_to_bar", band.p_to_bar, 2, ""),
                        num("kp", band.pi.kp, 3, "0.9 tau/(k t_r), %/bar (000 Table 1)"),
                        num("ti_s", band.pi.ti_s, 3, "3.33 t_r"),
                        num("model_k", band.model.k, 4, "bar/%, mean of " + src),
                        num("model_tau_s", band.model.tau_s, 3, "tau from the tangent to the 63 % time"),
                        num("model_delay_s", band.model.delay_s, 3, "t_r where the steepest tangent leaves the start")});
    }
    return b;
  };
  f.blocks.push_back(band_block(r.opening, "opening"));
  f.blocks.push_back(band_block(r.closing, "closing"));
  auto model_txt = [](const control::FopdtModel& m) {
    return fmt::format("k {:.3f} bar/%, tau {:.2f} s, t_r {:.2f} s", m.k, m.tau_s, m.delay_s);
  };
  FragmentBlock pi;
  pi.path = "controller.pi";
  pi.comment = {"Fixed PI (000 'Individual PI control'): Table 1 on the mean model of every step."};
  pi.rows.push_back({num("kp", r.pi_all.kp, 3, "mean " + model_txt(r.mean_all)), num("ti_s", r.pi_all.ti_s, 3, "3.33 t_r")});
  f.blocks.push_back(std::move(pi));
  FragmentBlock po;
  po.path = "controller.pi_split.opening";
  po.comment = {"Opening/closing PIs (000): Table 1 on the mean model of each direction's steps."};
  po.rows.push_back({num("kp", r.pi_opening.kp, 3, "mean of the opening steps: " + model_txt(r.mean_opening)),
                     num("ti_s", r.pi_opening.ti_s, 3, "3.33 t_r")});
  f.blocks.push_back(std::move(po));
  FragmentBlock pc;
  pc.path = "controller.pi_split.closing";
  pc.rows.push_back({num("kp", r.pi_closing.kp, 3, "mean of the closing steps: " + model_txt(r.mean_closing)),
                     num("ti_s", r.pi_closing.ti_s, 3, "3.33 t_r")});
  f.blocks.push_back(std::move(pc));
  return f;
}

nlohmann::json rig_a_report(const RigAResults& r) {
  nlohmann::json j;
  j["rig_kind"] = "motor_voltage";
  j["operating_bar"] = r.operating_bar;
  j["log"] = r.log;
  for (const auto& b : r.breakaway)
    j["dead_zone"].push_back({{"direction", dir_name(b.direction)}, {"ramp_v_per_s", b.ramp_v_per_s},
                              {"breakaway_v", b.u_breakaway_v}, {"at_threshold_v", b.u_at_detect_v},
                              {"pressure_onset_s", b.t_onset_s}, {"delay_subtracted_s", b.delay_used_s},
                              {"threshold_deg", b.threshold_deg}});
  auto pulse = [](const PulseResult& q) {
    return nlohmann::json{{"direction", dir_name(q.direction)}, {"u_v", q.u_v}, {"duration_s", q.duration_s},
                          {"delay_s", q.delay_s}, {"velocity_deg_per_s", q.velocity_deg_per_s},
                          {"velocity_ramp_fit_deg_per_s", q.velocity_fit_deg_per_s},
                          {"dp_dt_bar_per_s", q.dp_dt_bar_per_s}, {"p_start_bar", q.p_start_bar},
                          {"p_end_bar", q.p_end_bar}, {"threshold_detection_lag_s", q.detect_lag_s}};
  };
  for (const auto& q : r.delay) j["delay_pulses"].push_back(pulse(q));
  for (std::size_t i = 0; i < r.gain.size() - std::min(r.gain.size(), r.delay.size()); ++i)
    j["gain_pulses"].push_back(pulse(r.gain[i]));
  for (const auto& g : r.valve_gain)
    j["valve_gain"].push_back({{"direction", dir_name(g.direction)}, {"k_m_deg_per_vs", g.k_m_deg_per_vs},
                               {"c0_v", g.c0_v}, {"points", g.points}, {"rms_deg_per_s", g.rms_deg_per_s}});
  for (const auto& q : r.reaction)
    j["reaction_curve"].push_back({{"direction", dir_name(q.direction)}, {"u_v", q.u_v}, {"c0_v", q.c0_v},
                                   {"slope_bar_per_s", q.slope_bar_per_s}, {"r_bar_per_vs", q.r_bar_per_vs},
                                   {"apparent_delay_s", q.apparent_delay_s}, {"p_start_bar", q.p_start_bar},
                                   {"pi", gains_json(q.pi)}, {"pid", gains_json(q.pid)}});
  j["identification"] = {{"c0_v", figure_json(r.id.c0_v)}, {"c1_v", figure_json(r.id.c1_v)},
                         {"k_m_deg_per_vs", figure_json(r.id.k_m_deg_per_vs)}, {"h_up_s", figure_json(r.id.h_up_s)},
                         {"h_down_s", figure_json(r.id.h_down_s)},
                         {"map_slope_bar_per_deg", r.map_slope_bar_per_deg},
                         {"k_m_times_map_slope_bar_per_vs", r.id.k_m_deg_per_vs.value * r.map_slope_bar_per_deg}};
  const Smc2Design& d = r.smc2;
  j["smc2"] = {{"k_m_deg_per_vs", d.k_m}, {"c0_v", d.c0},        {"c1_v", d.c1},
               {"h_hat_up_s", d.h_up},    {"h_hat_down_s", d.h_down}, {"h_max_s", d.h_max},
               {"E", d.e},                {"theorem1_bound", d.e_bound}, {"u_d_v", d.u_d},
               {"m1", d.m1},              {"switching_amplitude_v", d.check.switching_amplitude_v},
               {"warnings", d.check.warnings()}, {"notes", d.notes}};
  if (r.pi_source) j["pi"] = {{"from", dir_name(r.pi_source->direction)}, {"pi", gains_json(r.pi_source->pi)},
                              {"pid", gains_json(r.pi_source->pid)}};
  if (r.sections) {
    const SectionTimingResults& st = *r.sections;
    nlohmann::json v = nlohmann::json::array();
    auto nan_null = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
    for (const auto& x : st.valves)
      v.push_back({{"section", x.section + 1}, {"close_s", x.close_s}, {"open_s", x.open_s},
                   {"close_samples_s", x.close_samples_s}, {"open_samples_s", x.open_samples_s},
                   {"close_pressure_onset_s", x.close_onset_s}, {"open_pressure_onset_s", x.open_onset_s},
                   {"close_dead_s", nan_null(x.close_dead_s)}, {"open_dead_s", nan_null(x.open_dead_s)}});
    j["section_valves"] = {{"operating_bar", st.operating_bar}, {"feedback_period_s", st.feedback_period_s},
                           {"dead_time_s", nan_null(st.dead_time_s)}, {"dead_close_s", nan_null(st.dead_close_s)},
                           {"dead_open_s", nan_null(st.dead_open_s)}, {"valves", v}};
  }
  return j;
}

nlohmann::json rig_b_report(const RigBResults& r) {
  nlohmann::json j;
  j["rig_kind"] = "time_proportioning";
  j["log"] = r.log;
  j["detune"] = r.detune;
  for (const auto& q : r.reaction)
    j["steps"].push_back({{"direction", valve_dir(q.direction)},
                          {"aperture_from_pct", q.aperture_from_pct},
                          {"aperture_to_pct", q.aperture_to_pct},
                          {"p_from_bar", q.p_from_bar},
                          {"p_to_bar", q.p_to_bar},
                          {"model", model_json(q.fit.model)},
                          {"t_step_s", q.fit.t_step_s},
                          {"t28_s", q.fit.t28_s},
                          {"t63_s", q.fit.t63_s},
                          {"pi", gains_json(q.pi)}});
  auto bands = [&](const std::vector<BandTuning>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& b : v)
      a.push_back({{"p_from_bar", b.p_from_bar}, {"p_to_bar", b.p_to_bar}, {"steps", b.steps},
                   {"borrowed", b.borrowed}, {"model", model_json(b.model)}, {"pi", gains_json(b.pi)}});
    return a;
  };
  j["gain_schedule"] = {{"opening", bands(r.opening)}, {"closing", bands(r.closing)}};
  j["mean_model"] = {{"all", model_json(r.mean_all)}, {"opening", model_json(r.mean_opening)},
                     {"closing", model_json(r.mean_closing)}};
  j["pi"] = {{"all", gains_json(r.pi_all)}, {"opening", gains_json(r.pi_opening)}, {"closing", gains_json(r.pi_closing)}};
  return j;
}

std::string rig_a_summary(const RigAResults& r) {
  std::string s = fmt::format("Rig A (motor voltage, integrating valve), operating point {:.2f} bar\n", r.operating_bar);
  if (!r.breakaway.empty()) {
    s += "  dead zone (ramp from 0 V):";
    for (const auto& b : r.breakaway)
      s += fmt::format("  {} breakaway {:.3f} V (threshold crossed at {:.3f} V)", dir_name(b.direction), b.u_breakaway_v,
                       b.u_at_detect_v);
    s += "\n";
  }
  if (!r.delay.empty()) {
    for (int dir : {1, -1}) {
      std::string all;
      std::vector<double> lag;
      for (const auto& q : r.delay)
        if (q.direction == dir) {
          all += fmt::format(" {:.3f}", q.delay_s);
          lag.push_back(q.detect_lag_s);
        }
      s += fmt::format("  delay {:4s} (pulses at {:.2f} V):{} s  (a bare 0.05 bar threshold on the causal filter: "
                       "{:+.0f} ms later)\n",
                       dir_name(dir), r.delay.front().u_v, all, 1e3 * median(lag));
    }
  }
  for (const auto& g : r.valve_gain)
    s += fmt::format("  valve speed {:4s}: K_m {:.3f} deg/(V s), c0 {:.3f} V  ({} pulses, rms {:.3f} deg/s)\n",
                     dir_name(g.direction), g.k_m_deg_per_vs, g.c0_v, g.points, g.rms_deg_per_s);
  s += fmt::format("  identified: c0 {:.3f} V, c1 {:.3f} V, K_m {:.3f} deg/(V s), h up {:.3f} s, h down {:.3f} s\n",
                   r.id.c0_v.value, r.id.c1_v.value, r.id.k_m_deg_per_vs.value, r.id.h_up_s.value, r.id.h_down_s.value);
  s += fmt::format("  map slope at {:.2f} bar {:.3f} bar/deg (config map): K_m·S = {:.3f} bar/(V s)\n", r.operating_bar,
                   r.map_slope_bar_per_deg, r.id.k_m_deg_per_vs.value * r.map_slope_bar_per_deg);
  for (const auto& q : r.reaction)
    s += fmt::format("  reaction curve {:4s} ({:.2f} V step): R {:.3f} bar/(V s), L {:.3f} s -> PI {:.2f} V/bar, Ti {:.3f} s\n",
                     dir_name(q.direction), q.u_v, q.r_bar_per_vs, q.apparent_delay_s, q.pi.kp, q.pi.ti_s);
  const Smc2Design& d = r.smc2;
  s += fmt::format("  smc2: u_d {:.2f} V (u_d/K_m {:.2f} V > c1, m1 {:.2f}), h_hat {:.3f}/{:.3f} s, h_max {:.3f} s, "
                   "E {:.2f} (Theorem 1: < {:.2f})\n",
                   d.u_d, d.u_d / d.k_m, d.m1, d.h_up, d.h_down, d.h_max, d.e, d.e_bound);
  if (r.pi_source)
    s += fmt::format("  pi (from the {} step): kp {:.3f} V/bar, ti {:.3f} s; pid: kp {:.3f}, ti {:.3f} s, td {:.3f} s\n",
                     dir_name(r.pi_source->direction), r.pi_source->pi.kp, r.pi_source->pi.ti_s, r.pi_source->pid.kp,
                     r.pi_source->pid.ti_s, r.pi_source->pid.td_s);
  if (r.sections) {
    const SectionTimingResults& st = *r.sections;
    s += fmt::format("  section valves ({:.2f} bar, valve held), command -> end position:", st.operating_bar);
    for (const auto& x : st.valves)
      s += fmt::format("  {} close {:.3f} s open {:.3f} s (dead {:.3f}/{:.3f} s);", x.section + 1, x.close_s, x.open_s,
                       x.close_dead_s, x.open_dead_s);
    s += fmt::format("  dead time {:.3f} s (pressure onset: closing {:.3f}, opening {:.3f} s)\n", st.dead_time_s,
                     st.dead_close_s, st.dead_open_s);
  }
  for (const auto& w : d.check.warnings()) s += "  warning: " + w + "\n";
  for (const auto& n : d.notes) s += "  note: " + n + "\n";
  return s;
}

std::string rig_b_summary(const RigBResults& r) {
  std::string s = "Rig B (time-proportioning valve), 000's reaction-curve experiment\n";
  s += "  step            p from -> to bar   k bar/%   t_r s   tau s   t_r+tau s   PI kp %/bar  Ti s\n";
  for (const auto& q : r.reaction)
    s += fmt::format("  {:7s} {:3.0f}->{:3.0f} %  {:6.2f} -> {:6.2f}   {:7.4f}   {:5.2f}   {:5.2f}   {:9.2f}   {:11.2f}  {:4.2f}\n",
                     valve_dir(q.direction), q.aperture_from_pct, q.aperture_to_pct, q.p_from_bar, q.p_to_bar,
                     q.fit.model.k, q.fit.model.delay_s, q.fit.model.tau_s, q.fit.model.delay_s + q.fit.model.tau_s,
                     q.pi.kp, q.pi.ti_s);
  for (const auto* v : {&r.opening, &r.closing})
    for (const auto& b : *v)
      s += fmt::format("  band {} {:.1f}-{:.1f} bar: k {:.4f}, tau {:.2f} s, t_r {:.2f} s -> kp {:.2f} %/bar, Ti {:.2f} s{}\n",
                       valve_dir(b.direction), b.p_from_bar, b.p_to_bar, b.model.k, b.model.tau_s, b.model.delay_s,
                       b.pi.kp, b.pi.ti_s, b.borrowed ? " (borrowed)" : "");
  s += fmt::format("  pi (all steps) kp {:.2f} Ti {:.2f}; pi_split opening kp {:.2f} Ti {:.2f}, closing kp {:.2f} Ti {:.2f}\n",
                   r.pi_all.kp, r.pi_all.ti_s, r.pi_opening.kp, r.pi_opening.ti_s, r.pi_closing.kp, r.pi_closing.ti_s);
  return s;
}

}  // namespace spray::tune
