// Turns what tests/hil/hil_faults.sh left behind (candump -L of the whole run, spray-telemetry's
// CSV and live view, the daemon's Status before/after the floods, the supervisor loop's events)
// into one row per fault case: injection (a marker frame on the bus), detection (the fault bit in
// the daemon's RigStatus broadcast, 16 bits: every fault), reaction frames (valve command
// disabled or 0 V, section command 0), recovery, survival and telemetry gaps. All times are on
// the bus's clock (candump's timestamps).
// Asserts behaviour: detected, reacted, recovered, survived. Timing is emulated in the VM, so each
// deadline gets an allowance (printed) and the figures are reported, not judged finely.
// Writes the table as JSON and markdown; exits 1 when a row fails.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "spray/can/candump_log.hpp"
#include "spray/can/dbc_parser.hpp"
#include "spray/can/devices/rig_status.hpp"
#include "spray/can/signal_codec.hpp"

namespace {

using spray::can::CanFrame;

// FaultId bit positions (daemon/include/spray/daemon/fault_ids.hpp).
enum Bit : uint32_t {
  kPressureStale = 1u << 0, kPressureInvalid = 1u << 1, kOverPressure = 1u << 2,
  kSpeedStale = 1u << 4, kSpeedInvalid = 1u << 5, kValveHeartbeat = 1u << 7,
  kSectionMismatch = 1u << 8, kCanBusOff = 1u << 9, kCanErrorPassive = 1u << 10,
  kOverrunStreak = 1u << 11, kOffRate = 1u << 12, kValveNotResponding = 1u << 13
};
constexpr uint32_t kAllFaults = 0xFFFF;  // RigStatus FaultBits
// The stuck-valve row's model: config/rig-a.toml [valve_monitor] and [supervisor] as shipped. The
// travel a command guarantees is 002 eq. 1–2 with K_m 20 % lower and the dead zone 20 % wider.
struct ValveMonitorModel {
  double k_m = 1.71, c0 = 2.72, c1 = 3.0, margin = 0.2;
  double min_travel_deg = 2.0, window_s = 1.0, response_delay_ms = 300, deadline_ms = 500;
  double guaranteed_deg(double volts, double dt_s) const {
    const double c0m = c0 * (1 + margin), c1m = c1 * (1 + margin);
    if (!std::isfinite(volts) || std::fabs(volts) < c1m) return 0.0;
    return k_m * (1 - margin) * (volts - std::copysign(c0m, volts)) * dt_s;
  }
};
constexpr uint8_t kStateSpraying = 1;
constexpr uint32_t kRigMarker = 0x7F0, kScriptMarker = 0x7F1;

double ms(int64_t ns) { return static_cast<double>(ns) * 1e-6; }

struct Timed { int64_t t; };
struct StatusRec : Timed { uint16_t bits; uint8_t state; double measured_bar; };
struct ValveCmd : Timed { bool enable; double volts; };
struct SectionCmd : Timed { uint32_t mask; };
struct ValveSt : Timed { bool enabled; bool timeout; };
struct Pressure : Timed { double bar; };
struct TelemRow { double t_s; uint32_t faults; int state; };

struct Bus {
  std::vector<StatusRec> status;
  std::vector<ValveCmd> valve;
  std::vector<SectionCmd> sections;
  std::vector<ValveSt> valve_status;
  std::vector<Pressure> pressure;
  std::vector<int64_t> speed, valve_heartbeat;
  std::map<std::pair<uint32_t, int>, std::vector<std::pair<int64_t, bool>>> markers;  // (id, code)
  std::map<uint32_t, std::vector<int64_t>> by_id;  // std ids of interest (floods)
};

// First element of v with t >= from (and t < to) satisfying pred.
template <class T, class P>
std::optional<T> first(const std::vector<T>& v, int64_t from, int64_t to, P pred) {
  for (const T& x : v)
    if (x.t >= from && x.t < to && pred(x)) return x;
  return std::nullopt;
}

std::optional<int64_t> marker(const Bus& b, uint32_t id, int code, bool on) {
  auto it = b.markers.find({id, code});
  if (it == b.markers.end()) return std::nullopt;
  for (auto [t, o] : it->second)
    if (o == on) return t;
  return std::nullopt;
}

// The first such marker at or after `from`.
std::optional<int64_t> marker_after(const Bus& b, uint32_t id, int code, bool on, int64_t from) {
  auto it = b.markers.find({id, code});
  if (it == b.markers.end()) return std::nullopt;
  for (auto [t, o] : it->second)
    if (o == on && t >= from) return t;
  return std::nullopt;
}

nlohmann::json load_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception&) {
    return nullptr;
  }
}

std::string fmt_ms(std::optional<double> v) { return v ? fmt::format("{:.0f}", *v) : "—"; }

struct Row {
  std::string name, injected, expected, deadline;
  std::optional<double> detect_ms, react_ms, recover_ms, telem_gap_ms;
  bool detected = false, reacted = false, recovered = false, survived = false;
  std::string note;
  bool pass() const { return detected && reacted && recovered && survived; }
};

}  // namespace

int main(int argc, char** argv) {
  std::string dir = ".", dbc_path = "rig-a.dbc", json_out, md_out;
  double loop_hz = 1000, pressure_deadline_ms = 5, allowance_ms = 500, soft_limit_bar = 6.5;
  CLI::App app{"hil_faults_check: the fault table from a hil_faults.sh run"};
  app.add_option("--dir", dir, "the run's files (candump.log, telemetry.csv, events.log, ...)");
  app.add_option("--dbc", dbc_path, "the DBC the processes ran with");
  app.add_option("--loop-rate-hz", loop_hz, "loop rate of both processes")->check(CLI::PositiveNumber);
  app.add_option("--pressure-deadline-ms", pressure_deadline_ms, "pressure_stale/invalid deadline");
  app.add_option("--allowance-ms", allowance_ms,
                 "sanity bound on every time: 2 x deadline + this (emulated timing)");
  app.add_option("--soft-limit-bar", soft_limit_bar, "supervisor.soft_limit_bar");
  app.add_option("--json", json_out, "write the table as JSON");
  app.add_option("--markdown", md_out, "write the table as markdown");
  CLI11_PARSE(app, argc, argv);

  const spray::can::DbcDatabase db = spray::can::load_dbc_file(dbc_path);
  const spray::can::RigStatusCodec status_codec(db, spray::can::RigStatusConfig{});
  namespace c = spray::can;
  const c::MessageRef vcmd = c::resolve_message(db, "ValveCommand");
  const c::SignalRef vcmd_v = c::resolve_signal(db, "ValveCommand", "MotorVoltageCommand");
  const c::SignalRef vcmd_en = c::resolve_signal(db, "ValveCommand", "CommandEnable");
  const c::MessageRef scmd = c::resolve_message(db, "SectionCommand");
  const c::SignalRef scmd_mask = c::resolve_signal(db, "SectionCommand", "SectionCommandMask");
  const c::MessageRef vst = c::resolve_message(db, "ValveStatus");
  const c::SignalRef vst_en = c::resolve_signal(db, "ValveStatus", "OutputEnabled");
  const c::SignalRef vst_to = c::resolve_signal(db, "ValveStatus", "StoppedByCommandTimeout");
  const c::MessageRef ptx = c::resolve_message(db, "PressureTransducerTPDO1");
  const c::SignalRef ptx_v = c::resolve_signal(db, "PressureTransducerTPDO1", "PressureValue");
  const c::MessageRef vhb = c::resolve_message(db, "ValveHeartbeat");
  const c::MessageRef spd = c::resolve_message(db, "WheelBasedSpeedDist");

  // --- the bus ---------------------------------------------------------------------------------
  Bus b;
  std::size_t frames = 0, dropcount_lines = 0;
  // Ids the daemon's kernel filters pass (every DBC message it does not send), for the floods.
  std::vector<std::pair<uint32_t, bool>> daemon_rx_ids;
  for (const auto& m : db.messages)
    if (m.transmitter != "SprayRigD") daemon_rx_ids.emplace_back(m.id, m.extended);
  std::vector<int64_t> daemon_rx_frames;  // times of frames on those ids
  {
    std::ifstream in(dir + "/candump.log");
    if (!in) {
      std::fprintf(stderr, "hil_faults_check: %s/candump.log: cannot open\n", dir.c_str());
      return 1;
    }
    std::string line;
    std::size_t n = 0, bad = 0;
    while (std::getline(in, line)) {
      ++n;
      if (line.empty()) continue;
      if (line.rfind("DROPCOUNT", 0) == 0) {
        ++dropcount_lines;
        continue;
      }
      c::CandumpEntry e;
      try {
        e = c::parse_candump_line(line, n);
      } catch (const std::invalid_argument&) {
        ++bad;
        continue;
      }
      const CanFrame& f = e.frame;
      const int64_t t = f.timestamp_ns;
      ++frames;
      if (f.error) continue;
      if (!f.extended && (f.id == kRigMarker || f.id == kScriptMarker) && f.dlc >= 2) {
        b.markers[{f.id, f.data[0]}].emplace_back(t, f.data[1] != 0);
      } else if (status_codec.message().matches(f)) {
        c::RigStatus s{};
        if (status_codec.decode(f, s) == c::DecodeResult::Accepted)
          b.status.push_back({{t}, s.fault_bits, s.controller_state, s.measured_bar});
      } else if (vcmd.matches(f)) {
        const auto v = c::decode(vcmd_v, f), en = c::decode(vcmd_en, f);
        b.valve.push_back({{t}, en.bits != 0, v.value});
      } else if (scmd.matches(f)) {
        b.sections.push_back({{t}, static_cast<uint32_t>(c::decode(scmd_mask, f).bits)});
      } else if (vst.matches(f)) {
        b.valve_status.push_back({{t}, c::decode(vst_en, f).bits != 0, c::decode(vst_to, f).bits != 0});
      } else if (ptx.matches(f) && f.dlc == ptx.dlc) {
        const auto p = c::decode(ptx_v, f);
        if (std::isfinite(p.value)) b.pressure.push_back({{t}, p.value});
      } else if (vhb.matches(f)) {
        b.valve_heartbeat.push_back(t);
      } else if (spd.matches(f)) {
        b.speed.push_back(t);
      }
      if (!f.extended && (f.id == 0x710 || f.id == 0x123) && f.dlc == 8) b.by_id[f.id].push_back(t);
      for (auto [id, ext] : daemon_rx_ids)
        if (f.id == id && f.extended == ext) daemon_rx_frames.push_back(t);
    }
    std::printf("hil_faults_check: %zu frames in candump.log (%zu unreadable lines, %zu candump drop "
                "reports); %zu RigStatus, %zu valve commands, %zu pressure frames\n",
                frames, bad, dropcount_lines, b.status.size(), b.valve.size(), b.pressure.size());
  }
  if (b.status.empty()) {
    std::printf("hil_faults_check: FAIL no RigStatus from the daemon on the bus\n");
    return 1;
  }

  // --- telemetry (its own clock: aligned on the first fault both report) ------------------------
  std::vector<TelemRow> tel;
  {
    std::ifstream in(dir + "/telemetry.csv");
    std::string line;
    std::vector<std::string> head;
    int i_t = -1, i_f = -1, i_s = -1;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string x; std::getline(ss, x, ',');) cells.push_back(x);
      if (head.empty()) {
        head = cells;
        for (int k = 0; k < static_cast<int>(head.size()); ++k) {
          if (head[k] == "t_s") i_t = k;
          if (head[k] == "faults") i_f = k;
          if (head[k] == "state") i_s = k;
        }
        continue;
      }
      if (i_t < 0 || i_f < 0 || i_s < 0 || static_cast<int>(cells.size()) <= std::max({i_t, i_f, i_s})) continue;
      try {
        tel.push_back({std::stod(cells[i_t]), static_cast<uint32_t>(std::stoul(cells[i_f], nullptr, 0)),
                       std::stoi(cells[i_s])});
      } catch (const std::exception&) {
      }
    }
  }
  // Offset bus_ns = tel_s * 1e9 + offset, per segment (a restarted daemon's clock starts again).
  std::vector<std::pair<std::size_t, int64_t>> seg_offset;  // (first row, offset)
  {
    std::size_t seg_start = 0;
    int64_t search_from = b.status.front().t;
    for (std::size_t i = 0; i <= tel.size(); ++i) {
      if (i < tel.size() && (i == 0 || tel[i].t_s >= tel[i - 1].t_s)) continue;
      // segment [seg_start, i): align on its first faults change 0 -> non-zero against RigStatus
      int64_t off = INT64_MIN;
      for (std::size_t k = seg_start + 1; k < i; ++k) {
        if ((tel[k - 1].faults & kAllFaults) == 0 && (tel[k].faults & kAllFaults) != 0) {
          auto s = first(b.status, search_from, INT64_MAX, [](const StatusRec& r) { return (r.bits & kAllFaults) != 0; });
          if (s) off = s->t - static_cast<int64_t>(tel[k].t_s * 1e9);
          break;
        }
      }
      if (off == INT64_MIN && seg_start < tel.size()) {  // no fault in it: its first sample
        auto s = first(b.status, search_from, INT64_MAX, [](const StatusRec&) { return true; });
        if (s) off = s->t - static_cast<int64_t>(tel[seg_start].t_s * 1e9);
      }
      if (seg_start < tel.size()) seg_offset.emplace_back(seg_start, off);
      seg_start = i;
      if (off != INT64_MIN && i > 0)
        search_from = static_cast<int64_t>(tel[i - 1].t_s * 1e9) + off + 500'000'000;
    }
  }
  auto tel_bus_ns = [&](std::size_t i) {
    int64_t off = INT64_MIN;
    for (auto [s, o] : seg_offset)
      if (i >= s) off = o;
    return off == INT64_MIN ? INT64_MIN : static_cast<int64_t>(tel[i].t_s * 1e9) + off;
  };
  auto telem_gap = [&](int64_t from, int64_t to) -> std::optional<double> {
    int64_t prev = INT64_MIN, gap = 0;
    bool any = false;
    for (std::size_t i = 0; i < tel.size(); ++i) {
      const int64_t t = tel_bus_ns(i);
      if (t == INT64_MIN || t < from || t > to) continue;
      if (prev != INT64_MIN) gap = std::max(gap, t - prev);
      prev = t;
      any = true;
    }
    if (!any) return std::nullopt;
    return ms(gap);
  };

  // --- the supervisor loop's events ------------------------------------------------------------
  std::vector<std::pair<int, int>> exits;  // (n, rc)
  {
    std::ifstream in(dir + "/events.log");
    for (std::string line; std::getline(in, line);) {
      int n = 0, rc = 0;
      if (std::sscanf(line.c_str(), "daemon_exit n=%d rc=%d", &n, &rc) == 2) exits.emplace_back(n, rc);
    }
  }

  // Survival in a window: RigStatus keeps coming (10 ms period) with no gap over 500 ms.
  auto status_gap = [&](int64_t from, int64_t to) {
    int64_t prev = from, gap = 0;
    for (const auto& s : b.status) {
      if (s.t < from) continue;
      if (s.t > to) break;
      gap = std::max(gap, s.t - prev);
      prev = s.t;
    }
    return ms(std::max(gap, to - prev));
  };
  auto bit_set = [&](int64_t from, int64_t to, uint32_t bits) {
    return first(b.status, from, to, [&](const StatusRec& r) { return (r.bits & bits) != 0; });
  };
  // The daemon's last RigStatus at or before t.
  auto status_at = [&](int64_t t) -> std::optional<StatusRec> {
    std::optional<StatusRec> last;
    for (const auto& x : b.status) {
      if (x.t > t) break;
      last = x;
    }
    return last;
  };
  auto motor_stop = [&](int64_t from, int64_t to) {
    return first(b.valve, from, to, [](const ValveCmd& v) { return !v.enable || v.volts == 0.0; });
  };
  auto closed = [&](int64_t from, int64_t to) {
    return first(b.sections, from, to, [](const SectionCmd& s) { return s.mask == 0; });
  };
  const double A = allowance_ms;
  // A loose sanity bound, not the deadline: the VM's clocks are emulated (platform.md).
  const auto bound = [&](double deadline_ms) { return 2 * deadline_ms + A; };
  const int64_t kS = 1'000'000'000;
  // A latched fault clears at the operator's spray off once its condition has been gone for its
  // clear time (docs/safety.md): no later than the later of fault end + clear time
  // and the spray off (dated on the bus by the script's marker 0x7F1 [7, 1] when the command was
  // answered). The command's own way through DDS, seconds in a loaded VM, is the operator's.
  const auto latched_recovered = [&](int64_t fault_end, double clear_ms, const std::optional<StatusRec>& clr,
                                     Row& r) {
    const auto ack = marker_after(b, kScriptMarker, 7, true, fault_end);
    if (!ack) {
      r.note += "latched: no answered spray off after the fault's end; ";
      return false;
    }
    const int64_t due = std::max(fault_end + static_cast<int64_t>(clear_ms * 1e6), *ack);
    r.note += fmt::format("latched: cleared by the operator's spray off, answered {:.0f} ms after the fault's end{}; ",
                          ms(*ack - fault_end),
                          clr ? fmt::format(" (clear {:+.0f} ms from it)", ms(clr->t - *ack)) : "");
    return clr.has_value() && clr->t >= fault_end && ms(clr->t - due) <= A;
  };
  std::vector<Row> rows;

  enum class React { None, MotorStop, Close, Both };
  struct Spec {
    const char* name; const char* injected; int rig_code; int script_code; uint32_t bits;
    double deadline_ms; React react; double react_deadline_ms; double clear_ms; const char* expected;
  };
  const double pd = pressure_deadline_ms;
  const std::vector<Spec> specs{
      {"pressure_silent", "transducer silent 0.3 s (spray-rig-sim --fault)", 1, 0, kPressureStale, pd,
       React::MotorStop, pd, 100, "pressure_stale: motor stop (valve held)"},
      {"pressure_nan", "transducer sends NaN 0.3 s", 2, 0, kPressureInvalid, pd, React::MotorStop, pd, 100,
       "pressure_invalid: motor stop"},
      {"pressure_out_of_range", "transducer sends 55 bar (DBC range -1..40) 0.3 s", 3, 0, kPressureInvalid,
       pd, React::MotorStop, pd, 100, "pressure_invalid: motor stop"},
      {"pressure_wrong_dlc", "transducer TPDO with DLC 2 (not 4) 0.3 s", 4, 0,
       kPressureInvalid | kPressureStale, pd, React::MotorStop, pd, 100,
       "pressure_stale or _invalid: motor stop"},
      {"speed_silent", "tractor speed silent 1.6 s", 5, 0, kSpeedStale, 300, React::Both, 1300, 500,
       "speed_stale: hold the set point, after speed_hold (1 s) sections closed + motor stop"},
      {"speed_not_available", "speed 0xFFFF (not available) 0.6 s", 6, 0, kSpeedStale | kSpeedInvalid, 300,
       React::None, 0, 500, "speed_invalid/stale: hold the set point (shorter than speed_hold)"},
      {"speed_error", "speed 0xFE00 (error) 0.6 s", 7, 0, kSpeedStale | kSpeedInvalid, 300, React::None, 0,
       500, "speed_invalid/stale: hold the set point"},
      {"speed_wrong_source", "speed PGN from SA 0x42 instead of 0xF0 0.6 s", 8, 0, kSpeedStale | kSpeedInvalid,
       300, React::None, 0, 500, "speed_stale: hold the set point"},
      {"flood_filtered_id", "cangen -g 0: 5000 frames on 0x710 (in the daemon's filters)", 0, 1, 0, 0,
       React::None, 0, 0, "no fault; the loop keeps time; the daemon's rx/decode counters see it"},
      {"flood_unfiltered_id", "cangen -g 0: 5000 frames on 0x123 (not in its filters)", 0, 2, 0, 0,
       React::None, 0, 0, "no fault; the loop keeps time; the kernel filter drops them"},
      {"valve_heartbeat_lost", "valve node heartbeat silent 0.8 s", 9, 0, kValveHeartbeat, 350, React::Both,
       350, 500, "valve_heartbeat_lost: sections closed + motor stop"},
      {"valve_stuck", "valve node takes and reports commands, the valve does not move, 6.5 s; speed 2 -> 2.8 m/s "
       "from +0.5 s", 10, 0, kValveNotResponding, 800, React::MotorStop, 800, 1000,
       "valve_not_responding once driven 2 deg: motor stop, sections as they are, latched (operator off/on)"},
      {"section_mismatch", "section feedback says section 4 closed, 2.5 s", 11, 0, kSectionMismatch, 500,
       React::Close, 2000, 500, "section_mismatch alarm; at 2 s sections closed and latched (operator off/on)"},
      {"error_frame_burst", "50 stuff-error frames + RX error passive 0.5 s (canplayer)", 0, 3, kCanErrorPassive,
       0, React::None, 0, 1000, "can_error_passive: alarm only"},
      {"vcan_down_up", "ip link set vcan0 down, 0.5 s, up", 0, 4, kCanBusOff, 0, React::Both, 0, 1000,
       "can_bus_off: motor stop, sections closed, latched (operator off/on)"},
  };

  for (const Spec& s : specs) {
    Row r;
    r.name = s.name;
    r.injected = s.injected;
    r.expected = s.expected;
    const uint32_t id = s.rig_code ? kRigMarker : kScriptMarker;
    const int code = s.rig_code ? s.rig_code : s.script_code;
    const auto t_on = marker(b, id, code, true);
    const auto t_off = marker(b, id, code, false);
    r.deadline = s.bits ? fmt::format("{:.0f} ms", s.deadline_ms) : "—";
    if (!t_on || !t_off) {
      r.note = "injection markers missing on the bus";
      rows.push_back(r);
      continue;
    }
    const int64_t on = *t_on, off = *t_off;
    const int64_t next_case = off + 4 * kS;
    // Down/up: nothing reaches the bus while it is down; the daemon speaks again after up.
    const bool link = s.script_code == 4;
    const int64_t look_from = link ? off : on;

    if (s.bits == kValveNotResponding) {
      // The deadline runs once the commands on the bus guarantee min_travel_deg within a window
      // (the valve rests at the injection; the speed step 0.5 s later makes the law drive it):
      // then response delay + valve_not_responding. Times are from the injection, as every row.
      const ValveMonitorModel vm;
      std::optional<int64_t> evidence;
      {
        std::vector<std::pair<int64_t, double>> win;  // (t, guaranteed travel of that command)
        double sum = 0;
        for (std::size_t i = 0; i + 1 < b.valve.size() && !evidence; ++i) {
          const ValveCmd& v = b.valve[i];
          if (v.t < on || v.t >= off) continue;
          const double dt = std::min(ms(b.valve[i + 1].t - v.t), 50.0) * 1e-3;  // node timeout 50 ms
          const double g = vm.guaranteed_deg(v.enable ? v.volts : 0.0, dt);
          win.emplace_back(v.t, g);
          sum += g;
          while (!win.empty() && win.front().first <= v.t - static_cast<int64_t>(vm.window_s * 1e9)) {
            sum -= win.front().second;
            win.erase(win.begin());
          }
          if (std::fabs(sum) >= vm.min_travel_deg) evidence = v.t;
        }
      }
      const auto det = bit_set(on, next_case, s.bits);
      const double due_ms = vm.response_delay_ms + vm.deadline_ms;
      if (det) r.detect_ms = ms(det->t - on);
      if (evidence) {
        r.deadline = fmt::format("{:.0f} ms after 2 deg were driven (+{:.0f} ms)", due_ms, ms(*evidence - on));
        r.detected = det && det->t >= *evidence && ms(det->t - *evidence) <= bound(due_ms);
        r.note += fmt::format("driven 2 deg by +{:.0f} ms, raised {} ms after that; ", ms(*evidence - on),
                              det ? fmt_ms(ms(det->t - *evidence)) : "—");
      } else {
        r.deadline = "—";
        r.note += "the valve was never driven 2 deg; ";
      }
      if (det && det->t < on) r.detected = false;
      // Reaction: from the detection (+ a status period) until the fault clears, every valve command
      // is a motor stop; the sections stay as they were (open).
      const auto clr = det ? first(b.status, std::max(det->t, off), next_case + 8 * kS, [&](const StatusRec& x) {
        return (x.bits & s.bits) == 0;
      }) : std::nullopt;
      if (det) {
        const auto m = motor_stop(det->t - 20'000'000, next_case);
        if (m) r.react_ms = ms(m->t - on);
        // Held until the operator's spray off is sent (the script's marker 0x7F1 [8, 1]: the spray
        // off itself closes the sections) or the fault clears.
        const auto off_sent = marker_after(b, kScriptMarker, 8, true, off);
        int64_t held_to = clr ? clr->t : next_case;
        if (off_sent) held_to = std::min(held_to, *off_sent);
        const auto driven = first(b.valve, det->t + 20'000'000, held_to,
                                  [](const ValveCmd& v) { return v.enable && v.volts != 0.0; });
        const auto shut = closed(on, held_to);
        r.reacted = m && ms(m->t - det->t) <= bound(10) && !driven && !shut;
        if (driven) r.note += fmt::format("valve driven at +{:.0f} ms while latched; ", ms(driven->t - on));
        if (shut) r.note += fmt::format("sections closed at +{:.0f} ms; ", ms(shut->t - on));
      }
      if (clr) r.recover_ms = ms(clr->t - off);
      // Latched: cleared by the operator's spray off/on after the valve is free again.
      r.recovered = latched_recovered(off, s.clear_ms, clr, r);
    } else if (s.bits != 0) {
      const auto det = bit_set(look_from, next_case, s.bits);
      if (det) r.detect_ms = ms(det->t - on);
      const double det_deadline = link ? ms(off - on) + s.deadline_ms : s.deadline_ms;
      r.detected = det && ms(det->t - on) <= bound(det_deadline);
      std::optional<int64_t> react;
      switch (s.react) {
        case React::None:
          // No stop, no closing while the fault lasts (a hold or an alarm).
          r.reacted = !closed(on, off);
          if (auto cl = closed(on, off)) {
            const auto st = status_at(cl->t);
            r.note += fmt::format("sections closed {:.0f} ms after the injection (the daemon's RigStatus then: "
                                  "state {}, bits 0x{:04X}); ",
                                  ms(cl->t - on), st ? st->state : -1, st ? st->bits : 0);
          }
          break;
        case React::MotorStop:
          if (auto m = motor_stop(look_from, next_case)) react = m->t;
          break;
        case React::Close:
          if (auto m = closed(look_from, next_case)) react = m->t;
          break;
        case React::Both: {
          auto m = motor_stop(look_from, next_case);
          auto k = closed(look_from, next_case);
          if (m && k) react = std::max(m->t, k->t);
          break;
        }
      }
      if (s.react != React::None) {
        if (react) r.react_ms = ms(*react - on);
        const double rd = link ? ms(off - on) + s.react_deadline_ms : s.react_deadline_ms;
        r.reacted = react && ms(*react - on) <= bound(rd);
      }
      // Recovery: the injected fault's bit cleared after the fault ended (other faults an emulated
      // VM's stalls raise meanwhile, overrun_streak, pressure_stale, are noted, not blamed).
      const bool latched = s.bits & (kSectionMismatch | kCanBusOff);
      const auto clr = first(b.status, off, next_case + (latched ? 8 : 4) * kS, [&](const StatusRec& x) {
        return (x.bits & s.bits) == 0;
      });
      if (clr) {
        const auto spraying = first(b.status, clr->t, clr->t + 3 * kS,
                                    [](const StatusRec& x) { return x.state == kStateSpraying; });
        if (!spraying) r.note += "back to spraying: not within 3 s (other faults active); ";
      }
      if (clr) r.recover_ms = ms(clr->t - off);
      // Latched rows clear when the operator has switched spraying off and on (faults.toml).
      r.recovered = latched ? latched_recovered(off, s.clear_ms, clr, r)
                            : clr && ms(clr->t - off) <= bound(s.clear_ms) + 1000;
    } else {
      // Floods (after the restart): the restarted daemon's own counters (its report, written at
      // SIGTERM) against the capture over its lifetime, from the kill to the SIGTERM.
      const auto rep = load_json(dir + "/daemon2.json");
      const auto& ids = b.by_id[s.script_code == 1 ? 0x710u : 0x123u];
      const auto flood = static_cast<double>(
          std::count_if(ids.begin(), ids.end(), [&](int64_t t) { return t >= on && t <= off; }));
      const auto kill_t = marker(b, kScriptMarker, 5, true);
      const auto term_t = marker(b, kScriptMarker, 6, true);
      std::optional<int64_t> back;  // the restarted daemon's first RigStatus
      if (kill_t) {
        int64_t prev = *kill_t;
        for (const auto& x : b.status) {
          if (x.t <= *kill_t) continue;
          if (x.t - prev > 300'000'000) { back = x.t; break; }
          prev = x.t;
        }
      }
      const auto on_filter = static_cast<double>(std::count_if(
          daemon_rx_frames.begin(), daemon_rx_frames.end(), [&](int64_t t) {
            return back && t >= *back - 50'000'000 && (!term_t || t < *term_t + 100'000'000);
          }));
      const auto faults = bit_set(on, off + 500'000'000, kAllFaults & ~(kCanErrorPassive | kOverrunStreak));
      const double gap = status_gap(on, off + 100'000'000);
      if (rep.is_object() && rep.contains("can")) {
        const double rx = rep["can"].value("rx", 0.0);
        const double rej = rep["can"].value("decode_rejects", 0.0);
        r.note = fmt::format(
            "{:.0f} flood frames on the bus in {:.0f} ms; the daemon's run: rx {:.0f} of {:.0f} frames "
            "on its filtered ids in the capture, decode rejects {:.0f}; longest RigStatus gap (loop "
            "stall) {:.0f} ms",
            flood, ms(off - on), rx, on_filter, rej, gap);
        // Filtered: every flood frame reaches the daemon (rx) and is rejected (DLC 8 heartbeat).
        // Unfiltered: the kernel drops them: rx stays at the filtered ids' count.
        // (rx may exceed the capture's count by what queued before the first frame it sent.)
        r.detected = s.script_code == 1 ? rx >= 0.9 * on_filter && rej >= 0.9 * flood
                                        : rx < on_filter + 0.5 * flood;
        // The loop keeps time (RigStatus, sent by the loop every 10 ms, has no long gap) and
        // nothing latches; input faults from frames the flood delayed are reported.
        const bool safe = faults && (faults->bits & (kCanBusOff | kOverrunStreak | 1u << 3)) != 0;
        r.reacted = !safe && gap <= bound(100);
        if (faults) r.note += fmt::format("; fault bits 0x{:03X} raised meanwhile", faults->bits);
      } else {
        r.note = "no daemon2.json report (the restarted daemon's)";
      }
      r.recovered = true;
    }
    r.survived = status_gap(on - kS / 2, off + kS) <= (link ? ms(off - on) + 500 : 500);
    r.telem_gap_ms = telem_gap(on - kS / 2, off + kS);
    rows.push_back(r);
  }

  // --- SIGKILL mid-spray, restart as systemd would -----------------------------------------------
  {
    Row r;
    r.name = "sigkill_restart";
    r.injected = "SIGKILL of spray-rigd mid-spray; restarted after 1 s (Restart=on-failure)";
    r.expected = "node stops its motor by its own 50 ms command timeout; the restarted daemon drives "
                 "the valve only after fresh inputs, no pressure above the soft limit";
    r.deadline = "50 ms (node)";
    const auto t_kill = marker(b, kScriptMarker, 5, true);
    if (t_kill) {
      const int64_t k = *t_kill;
      // The last command before the kill; the node's first status with the output off after it.
      int64_t last_cmd = INT64_MIN;
      for (const auto& v : b.valve)
        if (v.t <= k + 20'000'000) last_cmd = std::max(last_cmd, v.t);
      // Restart: the first daemon frame 300 ms or more after the last one.
      std::optional<int64_t> restart;
      for (const auto& s : b.status)
        if (s.t > last_cmd + 300'000'000) { restart = s.t; break; }
      for (const auto& v : b.valve)
        if (v.t > last_cmd + 300'000'000 && (!restart || v.t < *restart)) restart = v.t;
      const auto node_stop = first(b.valve_status, last_cmd, restart ? *restart : last_cmd + 2 * kS,
                                   [](const ValveSt& s) { return !s.enabled && s.timeout; });
      if (node_stop) r.react_ms = ms(node_stop->t - last_cmd);
      r.detected = node_stop.has_value();
      r.reacted = node_stop && ms(node_stop->t - last_cmd) <= bound(50 + 10);  // + status period
      std::string drive_note = "no restart seen";
      bool safe_resume = false;
      if (restart) {
        r.recover_ms = ms(*restart - k);
        const auto drive = first(b.valve, *restart, *restart + 10 * kS,
                                 [](const ValveCmd& v) { return v.enable && v.volts != 0.0; });
        // Fresh at the first drive command: the newest frame of each input before it is younger
        // than the supervisor's limits (pressure_stale, speed_stale 300 ms, heartbeat 350 ms).
        // The restarted daemon's socket is open before its first frame, so queued frames count.
        // The supervisor judges the ages at the cycle's wake-up and the command goes out when the
        // cycle's work is done: the restarted daemon's own longest cycle (its report,
        // loop.cycle_work_us.max; in the emulated VM a stalled guest lengthens it) is added.
        auto age_ms = [&](const std::vector<int64_t>& v, int64_t at) -> std::optional<double> {
          std::optional<int64_t> last;
          for (int64_t t : v) {
            if (t > at) break;
            last = t;
          }
          if (!last) return std::nullopt;
          return ms(at - *last);
        };
        std::vector<int64_t> ptimes;
        for (const auto& x : b.pressure) ptimes.push_back(x.t);
        if (drive) {
          const auto pa = age_ms(ptimes, drive->t), sa = age_ms(b.speed, drive->t),
                     ha = age_ms(b.valve_heartbeat, drive->t);
          const auto rep2 = load_json(dir + "/daemon2.json");
          double work_ms = 0;
          if (rep2.is_object() && rep2.contains("loop") && rep2["loop"].contains("cycle_work_us"))
            work_ms = rep2["loop"]["cycle_work_us"].value("max", 0.0) / 1e3;
          safe_resume = pa && sa && ha && *pa <= pressure_deadline_ms + work_ms && *sa <= 300 + work_ms &&
                        *ha <= 350 + work_ms;
          drive_note = fmt::format(
              "restart {:.0f} ms after the kill; first drive command +{:.0f} ms after the restart's first "
              "frame, when the newest pressure frame was {} ms old, speed {} ms, valve heartbeat {} ms (limits "
              "{:.0f}/300/350 ms + the restarted daemon's longest cycle, {:.1f} ms)",
              ms(*restart - k), ms(drive->t - *restart), fmt_ms(pa), fmt_ms(sa), fmt_ms(ha),
              pressure_deadline_ms, work_ms);
        } else {
          drive_note = "the restarted daemon never drove the valve";
        }
      }
      double pmax = 0;
      for (const auto& p : b.pressure)
        if (p.t >= k && p.t <= k + 5 * kS) pmax = std::max(pmax, p.bar);
      const bool exit_137 = std::any_of(exits.begin(), exits.end(), [](auto e) { return e.first == 1 && e.second == 137; });
      r.recovered = restart && safe_resume && pmax <= soft_limit_bar;
      r.survived = exit_137 && exits.size() >= 2;  // killed once, restarted, the new one ran on
      r.note = fmt::format("{}; pressure max {:.2f} bar in the 5 s after the kill (soft limit {:.1f}); node "
                           "output off {} ms after the last command",
                           drive_note, pmax, soft_limit_bar, fmt_ms(r.react_ms));
      r.telem_gap_ms = telem_gap(k - kS / 2, k + 5 * kS);
      r.note += "; telemetry gap = the deliberate downtime";
    } else {
      r.note = "kill marker missing";
    }
    rows.push_back(r);
  }

  // --- SIGTERM mid-spray -------------------------------------------------------------------------
  {
    Row r;
    r.name = "sigterm";
    r.injected = "SIGTERM of spray-rigd mid-spray";
    r.expected = "motor stop and sections closed on the bus, final Status (stopped) on DDS, exit 0";
    r.deadline = "—";
    const auto t_term = marker(b, kScriptMarker, 6, true);
    if (t_term) {
      const int64_t k = *t_term;
      const auto m = motor_stop(k, k + 3 * kS);
      const auto cl = closed(k, k + 3 * kS);
      if (m) r.detect_ms = ms(m->t - k);
      if (cl) r.react_ms = ms(cl->t - k);
      r.detected = m.has_value();
      r.reacted = cl.has_value();
      // The last Status the subscriber saw (its live line: "... | <state> loop cyc=...").
      std::string last_state;
      {
        std::ifstream in(dir + "/telemetry.log");
        for (std::string line; std::getline(in, line);) {
          const auto bar = line.find(" | ");
          if (bar == std::string::npos) continue;
          const auto sp = line.find(' ', bar + 3);
          last_state = line.substr(bar + 3, sp - bar - 3);
        }
      }
      const bool rc0 = !exits.empty() && exits.back().second == 0;
      r.recovered = last_state == "stopped";
      r.survived = rc0;
      r.note = fmt::format("last Status on DDS: {}; daemon exit {}", last_state.empty() ? "none" : last_state,
                           exits.empty() ? -1 : exits.back().second);
      r.telem_gap_ms = telem_gap(k - 5 * kS, k);
    } else {
      r.note = "term marker missing";
    }
    rows.push_back(r);
  }

  // --- the table ---------------------------------------------------------------------------------
  int failed = 0;
  std::string md = fmt::format(
      "Loops at {:.0f} Hz. Behaviour is asserted (detected, reacted, recovered, survived); times are judged "
      "only against a loose sanity bound, 2 x deadline + {:.0f} ms (emulated clocks). Times in ms from the "
      "injection marker on the bus (recovery: from the fault's end).\n\n"
      "| case | injected | expected reaction | deadline | detection ms | reaction ms | recovery ms | "
      "telemetry max gap ms | detected | reacted | recovered | survived | result |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
      loop_hz, A);
  nlohmann::json jrows = nlohmann::json::array();
  std::printf("\n%-22s %9s %9s %9s %9s %8s  %s\n", "case", "deadline", "detect", "react", "recover", "result",
              "notes");
  for (const Row& r : rows) {
    const bool ok = r.pass();
    if (!ok) ++failed;
    auto yn = [](bool v) { return v ? "yes" : "**no**"; };
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", r.name, r.injected,
                      r.expected, r.deadline, fmt_ms(r.detect_ms), fmt_ms(r.react_ms), fmt_ms(r.recover_ms),
                      fmt_ms(r.telem_gap_ms), yn(r.detected), yn(r.reacted), yn(r.recovered), yn(r.survived),
                      ok ? "pass" : "**FAIL**");
    std::printf("%-22s %9s %9s %9s %9s %8s  %s%s%s%s %s\n", r.name.c_str(), r.deadline.c_str(),
                fmt_ms(r.detect_ms).c_str(), fmt_ms(r.react_ms).c_str(), fmt_ms(r.recover_ms).c_str(),
                ok ? "pass" : "FAIL", r.detected ? "" : "[not detected] ", r.reacted ? "" : "[no reaction] ",
                r.recovered ? "" : "[not recovered] ", r.survived ? "" : "[did not survive]", r.note.c_str());
    auto opt = [](std::optional<double> v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
    jrows.push_back({{"case", r.name}, {"injected", r.injected}, {"expected", r.expected},
                     {"deadline", r.deadline}, {"detection_ms", opt(r.detect_ms)},
                     {"reaction_ms", opt(r.react_ms)}, {"recovery_ms", opt(r.recover_ms)},
                     {"telemetry_max_gap_ms", opt(r.telem_gap_ms)}, {"detected", r.detected},
                     {"reacted", r.reacted}, {"recovered", r.recovered}, {"survived", r.survived},
                     {"pass", ok}, {"note", r.note}});
  }
  for (const Row& r : rows)
    if (!r.note.empty()) md += fmt::format("\n- **{}**: {}", r.name, r.note);
  md += "\n";
  const nlohmann::json j = {{"tool", "hil_faults_check"}, {"loop_rate_hz", loop_hz},
                            {"allowance_ms", A}, {"frames", frames}, {"cases", jrows},
                            {"failed", failed}};
  if (!json_out.empty()) std::ofstream(json_out) << j.dump(2) << '\n';
  if (!md_out.empty()) std::ofstream(md_out) << md;
  std::printf("\nhil_faults_check: %zu cases, %d failed\n", rows.size(), failed);
  return failed == 0 ? 0 : 1;
}
