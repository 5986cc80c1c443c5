// Every fault of the supervisor's table injected on the simulated Rig A, each from a steady field
// pass (2 m/s, 200 L/ha): detection time (FaultRaised − injection, against the configured
// deadline), the reaction as the simulated nodes see it on the bus (valve command, enable,
// section mask), and the recovery with its clear time once the fault is removed.
//
// Time bases: the sim script runs before every cycle with the simulated time t (1 ms grid); the
// events carry the same clock in ns. The script sees the nodes after the previous world step,
// which took the commands of the cycle before that: a reaction decided in cycle k is observed
// at k + 2 ms (kBusLagMs).
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "spray/can/virtual_can_bus.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/daemon_app.hpp"
#include "spray/daemon/rig_config.hpp"

namespace spray::daemon {
namespace {

namespace fs = std::filesystem;
using sim::SimWorld;

constexpr int64_t kInjectMs = 5000;  // well after the start-up step has settled
constexpr int64_t kBusLagMs = 2;     // decision -> observed at the node (see the header)
constexpr int64_t kTolMs = 2;        // "within one or two cycles"
constexpr uint32_t kAllSections = 0xF;  // Rig A: 4 sections

fs::path source_dir() {
  if (const char* s = std::getenv("SPRAY_SOURCE_DIR")) return s;
  return SPRAY_TEST_SOURCE_DIR;
}
fs::path rig_a_config() { return source_dir() / "config" / "rig-a.toml"; }

// The configured supervisor (rig-a.toml), so the deadlines asserted are the shipped ones.
const RigConfig& rig_a() {
  static const RigConfig cfg = load_rig_config(ConfigDocument::load_file(rig_a_config()));
  return cfg;
}
double ms(int64_t ns) { return static_cast<double>(ns) / 1e6; }
int64_t ms_i(int64_t ns) { return ns / kNsPerMs; }

// ----------------------------------------------------------------------------------------------
// A run of the daemon on a generated scenario with one injected fault.

struct ScenarioSpec {
  double duration_s = 9.0;
  std::vector<std::pair<double, double>> speed;                  // (t, m/s); empty: 2 m/s
  std::vector<std::pair<double, double>> rate{{0.0, 200.0}};     // (t, L/ha)
  std::vector<std::pair<double, bool>> spray{{0.0, true}};       // (t, on)
};

std::string scenario_toml(const ScenarioSpec& s) {
  std::string speed, rate, spray;
  auto pts = s.speed;
  if (pts.empty()) pts = {{0.0, 2.0}, {s.duration_s, 2.0}};
  for (const auto& [t, v] : pts) speed += fmt::format("{{ t_s = {:.3f}, mps = {:.3f} }}, ", t, v);
  for (const auto& [t, r] : s.rate) rate += fmt::format("{{ t_s = {:.3f}, l_per_ha = {:.1f} }}, ", t, r);
  for (const auto& [t, on] : s.spray) spray += fmt::format("{{ t_s = {:.3f}, on = {} }}, ", t, on);
  return fmt::format(
      "[scenario]\nname = \"fault-injection\"\ndescription = \"steady pass, one fault\"\n"
      "rig = \"rig-a\"\nduration_s = {:.3f}\nset_point = \"rate\"\n"
      "[vehicle]\nsoil_noise_mps = 0.0\nsoil_noise_period_s = 0.2\nseed = 7\n"
      "speed = [ {} ]\n[events]\ntarget_rate = [ {} ]\nspray = [ {} ]\n",
      s.duration_s, speed, rate, spray);
}

// What the nodes saw, once per cycle, before the world step at t_ms.
struct Sample {
  int64_t t_ms = 0;
  double motor_v = 0;
  bool motor_enabled = false;
  uint64_t sections = 0;
};

// One 1 kHz telemetry row (what the supervisor saw: filtered pressure and speed, rates).
struct TelRow {
  int64_t t_ms = 0;
  double p_filt = 0, speed_filt = 0, target = 0, applied = 0;
  int state = 0;
  uint32_t faults = 0;
};

// A fault switched on in [on_ms, off_ms) of simulated time.
struct Injection {
  int64_t on_ms = kInjectMs;
  int64_t off_ms = kInjectMs + 1000;
  std::function<void(SimWorld&, bool active)> set;
};

struct Run {
  DaemonOutcome out;
  std::vector<Sample> samples;
  std::vector<TelRow> tel;
  fs::path dir;

  std::optional<int64_t> raised_ms(FaultId f, int64_t from_ms = 0) const {
    return find(SupervisorEvent::Kind::FaultRaised, f, from_ms);
  }
  std::optional<int64_t> cleared_ms(FaultId f, int64_t from_ms = 0) const {
    return find(SupervisorEvent::Kind::FaultCleared, f, from_ms);
  }
  std::optional<int64_t> find(SupervisorEvent::Kind k, FaultId f, int64_t from_ms) const {
    for (const auto& e : out.events)
      if (e.kind == k && e.fault == f && ms_i(e.t_ns) >= from_ms) return ms_i(e.t_ns);
    return std::nullopt;
  }
  // The state in force after the cycle at t_ms.
  SupervisorState state_at(int64_t t_ms) const {
    SupervisorState s = SupervisorState::Starting;
    for (const auto& e : out.events)
      if (e.kind == SupervisorEvent::Kind::StateChange && ms_i(e.t_ns) <= t_ms) s = e.to;
    return s;
  }
  int count(SupervisorEvent::Kind k, FaultId f, int64_t from_ms, int64_t to_ms) const {
    int n = 0;
    for (const auto& e : out.events)
      if (e.kind == k && e.fault == f && ms_i(e.t_ns) >= from_ms && ms_i(e.t_ns) < to_ms) ++n;
    return n;
  }
  const Sample& at(int64_t t_ms) const {
    auto it = std::lower_bound(samples.begin(), samples.end(), t_ms,
                               [](const Sample& s, int64_t t) { return s.t_ms < t; });
    if (it == samples.end()) return samples.back();
    return *it;
  }
  // First sample in [from, to) that satisfies p.
  template <class P>
  std::optional<int64_t> first(int64_t from_ms, int64_t to_ms, P p) const {
    for (const auto& s : samples)
      if (s.t_ms >= from_ms && s.t_ms < to_ms && p(s)) return s.t_ms;
    return std::nullopt;
  }
  template <class P>
  bool all(int64_t from_ms, int64_t to_ms, P p) const {
    return !first(from_ms, to_ms, [&](const Sample& s) { return !p(s); }).has_value();
  }
  template <class P>
  std::optional<int64_t> first_tel(int64_t from_ms, int64_t to_ms, P p) const {
    for (const auto& r : tel)
      if (r.t_ms >= from_ms && r.t_ms < to_ms && p(r)) return r.t_ms;
    return std::nullopt;
  }
  template <class P>
  std::optional<int64_t> last_tel(int64_t from_ms, int64_t to_ms, P p) const {
    std::optional<int64_t> out_ms;
    for (const auto& r : tel)
      if (r.t_ms >= from_ms && r.t_ms < to_ms && p(r)) out_ms = r.t_ms;
    return out_ms;
  }
  std::string events_text() const {
    std::string s;
    for (const auto& e : out.events)
      s += fmt::format("  {:9.3f} s {:7} {:>20} {} -> {}\n", static_cast<double>(e.t_ns) * 1e-9,
                       to_string(e.kind), to_string(e.fault), to_string(e.from), to_string(e.to));
    return s;
  }
};

std::vector<TelRow> read_telemetry(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::size_t> col;
  {
    std::stringstream ss(line);
    std::string name;
    for (std::size_t i = 0; std::getline(ss, name, ','); ++i) col[name] = i;
  }
  for (const char* c : {"t_s", "p_filt_bar", "speed_filt_mps", "target_rate_lpha",
                        "applied_rate_lpha", "faults", "state"})
    if (!col.count(c)) throw std::runtime_error(fmt::format("{}: no column {}", csv.string(), c));
  std::vector<TelRow> rows;
  std::vector<std::string> f;
  while (std::getline(in, line)) {
    f.clear();
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (f.size() < col.size() - 1) continue;
    TelRow r;
    r.t_ms = std::llround(std::stod(f[col["t_s"]]) * 1000.0);
    r.p_filt = std::stod(f[col["p_filt_bar"]]);
    r.speed_filt = std::stod(f[col["speed_filt_mps"]]);
    r.target = std::stod(f[col["target_rate_lpha"]]);
    r.applied = std::stod(f[col["applied_rate_lpha"]]);
    r.faults = static_cast<uint32_t>(std::stoul(f[col["faults"]]));
    r.state = std::stoi(f[col["state"]]);
    rows.push_back(r);
  }
  return rows;
}

int64_t wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Runs spray-rigd in-process on the simulated rig. `script` runs after the sample is taken.
Run run(const std::string& name, const ScenarioSpec& spec, const Injection& inj,
        std::vector<std::string> sets = {}, const std::string& time_mode = {},
        std::function<void(double, SimWorld&)> extra = {}) {
  spdlog::set_level(spdlog::level::err);  // the events are printed on failure
  Run r;
  r.dir = fs::temp_directory_path() / fmt::format("spray-faults-{}-{}", ::getpid(), name);
  fs::create_directories(r.dir);
  const fs::path scn = r.dir / "scenario.toml";
  std::ofstream(scn) << scenario_toml(spec);
  const bool simulated = time_mode.empty() || time_mode == "simulated";

  DaemonOptions o;
  o.config = rig_a_config();
  o.sim = true;
  o.scenario = scn;
  o.time_mode = time_mode;
  o.quiet = true;
  o.print_summary = false;
  sets.push_back("loop.realtime=false");  // in-process: leave the test's scheduling alone
  if (simulated) {
    sets.push_back("loop.telemetry_rate_hz=1000");
    o.telemetry_csv = r.dir / "telemetry.csv";
  }
  o.sets = sets;
  std::atomic<bool> stop{false};
  o.stop = &stop;
  r.samples.reserve(static_cast<std::size_t>(spec.duration_s * 1000.0) + 16);
  o.sim_script = [&r, inj, extra](double t, SimWorld& w) {
    const int64_t t_ms = std::llround(t * 1000.0);
    Sample s;
    s.t_ms = t_ms;
    s.motor_v = w.nodes().motor_voltage_v();
    s.motor_enabled = w.nodes().motor_enabled();
    s.sections = w.nodes().section_command_mask();
    if (r.samples.size() < r.samples.capacity()) r.samples.push_back(s);  // never reallocates
    if (inj.set) inj.set(w, t_ms >= inj.on_ms && t_ms < inj.off_ms);
    if (extra) extra(t, w);
  };
  r.out = run_daemon(o);
  if (simulated) r.tel = read_telemetry(r.dir / "telemetry.csv");
  fs::remove_all(r.dir);
  return r;
}

// ----------------------------------------------------------------------------------------------
// The table.

struct Row {
  Row(std::string f, double injected) : fault(std::move(f)), injected_s(injected) {}
  std::string fault;
  double injected_s = 0;
  double detected_ms = NAN;
  double deadline_ms = NAN;
  double expected_ms = NAN;
  std::string deadline_note;  // instead of the numbers (overrun streak: cycles)
  std::string reaction;
  std::string recovered;
};

std::string table_text(const std::vector<Row>& rows) {
  std::string s =
      "| fault | injected at (s) | detected after (ms) | deadline (ms) | expected (ms) | reaction "
      "observed | recovered after |\n|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    const std::string dl = r.deadline_note.empty() ? fmt::format("{:.0f}", r.deadline_ms) : r.deadline_note;
    const std::string ex = r.deadline_note.empty() ? fmt::format("{:.0f}", r.expected_ms) : r.deadline_note;
    s += fmt::format("| {} | {:.3f} | {:.0f} | {} | {} | {} | {} |\n", r.fault, r.injected_s,
                     r.detected_ms, dl, ex, r.reaction, r.recovered);
  }
  return s;
}

const SupervisorConfig& sup() { return rig_a().supervisor; }
bool stopped(const Sample& s) { return !s.motor_enabled && s.motor_v == 0.0; }
// After the daemon closes every section the supervisor unloads the pump: relief drive (Rig A:
// negative voltage) for up to supervisor.unload_ms, then the valve is held.
bool unloading(const Sample& s) { return s.motor_enabled && s.motor_v < 0.0; }
bool stopped_or_unloading(const Sample& s) { return stopped(s) || unloading(s); }
bool controlling(const Sample& s) { return s.motor_enabled; }
bool closed(const Sample& s) { return s.sections == 0; }
bool open(const Sample& s) { return s.sections == kAllSections; }

// Detection: the first FaultRaised of `f` at or after the injection, within kTolMs of `expected`
// (ms after the injection).
int64_t expect_detected(const Run& r, FaultId f, int64_t on_ms, double expected_ms, Row& row) {
  const auto t = r.raised_ms(f, on_ms);
  EXPECT_TRUE(t.has_value()) << to_string(f) << " never raised\n" << r.events_text();
  if (!t) return on_ms;
  row.detected_ms = static_cast<double>(*t - on_ms);
  row.expected_ms = expected_ms;
  EXPECT_NEAR(row.detected_ms, expected_ms, kTolMs) << to_string(f) << "\n" << r.events_text();
  EXPECT_EQ(r.count(SupervisorEvent::Kind::FaultRaised, f, 0, on_ms), 0)
      << to_string(f) << " raised before the injection\n" << r.events_text();
  return *t;
}

// Recovery: cleared `clear_ms` (± kTolMs) after the condition ended at `end_ms`.
int64_t expect_cleared(const Run& r, FaultId f, int64_t end_ms, double clear_ms) {
  const auto t = r.cleared_ms(f, end_ms);
  EXPECT_TRUE(t.has_value()) << to_string(f) << " never cleared\n" << r.events_text();
  if (!t) return end_ms;
  EXPECT_NEAR(static_cast<double>(*t - end_ms), clear_ms, kTolMs)
      << to_string(f) << "\n" << r.events_text();
  return *t;
}

// Back to normal spraying after `t_ms`: state, then the nodes driven and the sections open.
void expect_spraying_again(const Run& r, int64_t t_ms, const char* what) {
  EXPECT_EQ(r.state_at(t_ms), SupervisorState::Spraying) << what << "\n" << r.events_text();
  EXPECT_TRUE(r.first(t_ms, t_ms + 200, controlling).has_value()) << what << ": valve not driven again";
  EXPECT_TRUE(open(r.at(t_ms + kBusLagMs + 1))) << what << ": sections not reopened";
}

// Latched faults clear only with spraying switched off once the condition has gone; the
// scenario switches it off at kSprayOffMs and on again at kSprayOnMs
// (2 s: long enough for a latched over_pressure_hard from the closing sections to clear too).
constexpr int64_t kSprayOffMs = 8000, kSprayOnMs = 10000;
ScenarioSpec latched_spec() {
  ScenarioSpec s;
  s.duration_s = 11.5;
  s.spray = {{0.0, true}, {kSprayOffMs / 1e3, false}, {kSprayOnMs / 1e3, true}};
  return s;
}

// Rig A: closing every section with the valve held at working pressure sends the whole pump
// flow through the bypass, and the pressure climbs to the 7 bar check valve (rigs.md balance).
// The supervisor then adds over_pressure / over_pressure_hard (latched) on top of the fault that
// closed the sections. The first such raise in [from, to), if any.
std::optional<int64_t> follow_on_over_pressure(const Run& r, int64_t from_ms, int64_t to_ms) {
  std::optional<int64_t> t;
  for (FaultId f : {FaultId::OverPressure, FaultId::OverPressureHard}) {
    const auto x = r.raised_ms(f, from_ms);
    if (x && *x < to_ms && (!t || *x < *t)) t = x;
  }
  return t;
}

// Recovery of a fault that closed the sections at closed_ms and cleared at clear_ms: spraying
// again at once, or, when the closing tripped the latched hard limit, after the operator's
// spray off/on of latched_spec(). Returns the note for the table.
std::string expect_recovery(const Run& r, int64_t closed_ms, int64_t clear_ms, const char* what) {
  const auto hard = r.raised_ms(FaultId::OverPressureHard, closed_ms);
  if (!hard || *hard > clear_ms) {
    expect_spraying_again(r, clear_ms, what);
    return "spraying";
  }
  EXPECT_EQ(r.state_at(clear_ms), SupervisorState::Safe) << what << "\n" << r.events_text();
  expect_spraying_again(r, kSprayOnMs, what);
  return fmt::format("spraying only after spray off/on: the closed sections tripped "
                     "over_pressure_hard (latched) {} ms later", *hard - closed_ms);
}

Injection inject(std::function<void(SimWorld&, bool)> set, int64_t on = kInjectMs,
                 int64_t off = kInjectMs + 1000) {
  return Injection{on, off, std::move(set)};
}

// ----------------------------------------------------------------------------------------------
// The faults.

// Silence of a periodic message: the age counts from the last frame, one period before the
// injection, so the fault is raised deadline − period after it.
Row pressure_stale() {
  Row row{"pressure_stale (transducer silent)", kInjectMs / 1e3};
  const auto inj = inject([](SimWorld& w, bool a) { w.nodes().faults().pressure_silent = a; });
  const Run r = run("pressure-stale", latched_spec(), inj);
  row.deadline_ms = ms(sup().pressure_stale_ns);
  const int64_t det = expect_detected(r, FaultId::PressureStale, inj.on_ms, row.deadline_ms - 1, row);
  EXPECT_EQ(r.state_at(det), SupervisorState::Fault);
  // Motor stop at once; sections held open until pressure_close_sections without good pressure.
  const int64_t last_good = inj.on_ms - 1;
  const int64_t close_at = last_good + ms_i(sup().pressure_close_sections_ns);
  EXPECT_TRUE(controlling(r.at(det + kBusLagMs - 1)));
  EXPECT_TRUE(r.all(det + kBusLagMs, close_at + kBusLagMs, stopped)) << "valve driven without pressure";
  EXPECT_TRUE(r.all(close_at + kBusLagMs, inj.off_ms, stopped_or_unloading))
      << "valve driven without pressure other than unloading";
  EXPECT_TRUE(r.first(close_at + kBusLagMs, inj.off_ms, unloading).has_value())
      << "no (blind) unloading after the sections closed";
  EXPECT_TRUE(r.all(det + kBusLagMs, close_at + kBusLagMs, open));
  EXPECT_TRUE(r.all(close_at + kBusLagMs, inj.off_ms, closed)) << "sections not closed";
  // Frames again from off_ms: absent from then, cleared pressure_clear later.
  const int64_t clr = expect_cleared(r, FaultId::PressureStale, inj.off_ms, ms(sup().pressure_clear_ns));
  EXPECT_TRUE(r.all(inj.off_ms, clr + kBusLagMs, stopped_or_unloading))
      << "motor restarted before the clear time";
  const std::string rec = expect_recovery(r, close_at, clr, "pressure_stale");
  row.reaction = fmt::format("fault; valve 0 V/off at +{} ms; sections closed and pump unloaded "
                             "(blind relief) at +{} ms",
                             det + kBusLagMs - inj.on_ms, close_at + kBusLagMs - inj.on_ms);
  row.recovered = fmt::format("{} ms (clear {} ms), {}", clr - inj.off_ms,
                              ms(sup().pressure_clear_ns), rec);
  return row;
}

Row pressure_invalid() {
  Row row{"pressure_invalid (NaN)", kInjectMs / 1e3};
  const auto inj = inject([](SimWorld& w, bool a) { w.nodes().faults().pressure_nan = a; });
  const Run r = run("pressure-nan", latched_spec(), inj);
  row.deadline_ms = ms(sup().pressure_invalid_ns);
  // The first NaN frame arrives in the injection cycle: present from then.
  const int64_t det = expect_detected(r, FaultId::PressureInvalid, inj.on_ms, row.deadline_ms, row);
  EXPECT_EQ(r.state_at(det), SupervisorState::Fault);
  EXPECT_FALSE(r.raised_ms(FaultId::PressureStale, inj.on_ms).has_value()) << "frames kept coming";
  const int64_t close_at = inj.on_ms - 1 + ms_i(sup().pressure_close_sections_ns);
  EXPECT_TRUE(r.all(det + kBusLagMs, close_at + kBusLagMs, stopped));
  EXPECT_TRUE(r.all(close_at + kBusLagMs, inj.off_ms, stopped_or_unloading));
  EXPECT_TRUE(r.first(close_at + kBusLagMs, inj.off_ms, unloading).has_value())
      << "no (blind) unloading after the sections closed";
  EXPECT_TRUE(r.all(det + kBusLagMs, close_at + kBusLagMs, open));
  EXPECT_TRUE(r.all(close_at + kBusLagMs, inj.off_ms, closed));
  const int64_t clr = expect_cleared(r, FaultId::PressureInvalid, inj.off_ms, ms(sup().pressure_clear_ns));
  const std::string rec = expect_recovery(r, close_at, clr, "pressure_invalid");
  row.reaction = fmt::format("fault; valve 0 V/off at +{} ms; sections closed and pump unloaded "
                             "(blind relief) at +{} ms",
                             det + kBusLagMs - inj.on_ms, close_at + kBusLagMs - inj.on_ms);
  row.recovered = fmt::format("{} ms (clear {} ms), {}", clr - inj.off_ms,
                              ms(sup().pressure_clear_ns), rec);
  return row;
}

// A lying transducer (+offset): the filtered pressure crosses the limit some ms after the step
// (notch + low-pass); the deadline runs from that crossing, read from the 1 kHz telemetry.
Row over_pressure_soft() {
  Row row{"over_pressure (transducer +3.65 bar: 6.65 > soft 6.5)", kInjectMs / 1e3};
  const double soft = sup().soft_limit_bar;
  auto inj = inject([](SimWorld& w, bool a) { w.nodes().faults().pressure_offset_bar = a ? 3.65 : 0.0; },
                    kInjectMs, kInjectMs + 500);
  const Run r = run("over-pressure-soft", {}, inj);
  row.deadline_ms = ms(sup().soft_limit_ns);
  const auto cross = r.first_tel(inj.on_ms, inj.off_ms, [&](const TelRow& t) { return t.p_filt > soft; });
  EXPECT_TRUE(cross.has_value());
  if (!cross) return row;
  const int64_t det = expect_detected(r, FaultId::OverPressure, inj.on_ms,
                                      static_cast<double>(*cross - inj.on_ms) + row.deadline_ms, row);
  EXPECT_FALSE(r.raised_ms(FaultId::OverPressureHard, inj.on_ms).has_value())
      << "6.65 bar read must stay under the hard limit\n" << r.events_text();
  EXPECT_EQ(r.state_at(det), SupervisorState::Fault);
  // Relief: the valve driven at relief_voltage_v while the reading is above relief_release_bar,
  // then held; the sections stay open (soft limit).
  const double relief_v = sup().relief_voltage_v;
  const auto driving = [&](const Sample& s) { return s.motor_enabled && s.motor_v == relief_v; };
  EXPECT_TRUE(driving(r.at(det + kBusLagMs))) << "no relief drive";
  const auto released = r.first_tel(det, inj.off_ms, [&](const TelRow& t) {
    return t.p_filt < sup().relief_release_bar;
  });
  EXPECT_TRUE(released.has_value()) << "relief never brought the reading under the release level";
  if (released) {
    EXPECT_TRUE(r.all(det + kBusLagMs, *released + kBusLagMs, driving));
    EXPECT_TRUE(r.all(*released + kBusLagMs + 1, inj.off_ms, stopped)) << "not held after relief";
  }
  EXPECT_TRUE(r.all(det, inj.off_ms, open)) << "soft limit must not close the sections";
  // Absent since the reading fell under the soft limit; cleared over_pressure_clear later.
  const auto last_high = r.last_tel(inj.on_ms, inj.off_ms + 2000, [&](const TelRow& t) { return t.p_filt > soft; });
  const int64_t clr = expect_cleared(r, FaultId::OverPressure, *last_high + 1, ms(sup().over_pressure_clear_ns));
  expect_spraying_again(r, clr, "over_pressure");
  row.reaction = fmt::format("fault (filtered p > {} at +{} ms); relief {} V from +{} ms to +{} ms, "
                             "then held; sections open", soft, *cross - inj.on_ms,
                             relief_v, det + kBusLagMs - inj.on_ms,
                             released ? *released + kBusLagMs - inj.on_ms : -1);
  row.recovered = fmt::format("{} ms after p < soft (clear {} ms), spraying",
                              clr - (*last_high + 1), ms(sup().over_pressure_clear_ns));
  return row;
}

Row over_pressure_hard() {
  Row row{"over_pressure_hard (transducer +4.2 bar: 7.2 > hard 6.9)", kInjectMs / 1e3};
  const double hard = sup().hard_limit_bar;
  auto inj = inject([](SimWorld& w, bool a) { w.nodes().faults().pressure_offset_bar = a ? 4.2 : 0.0; },
                    kInjectMs, kInjectMs + 500);
  const Run r = run("over-pressure-hard", latched_spec(), inj);
  row.deadline_ms = ms(sup().hard_limit_ns);
  const auto cross = r.first_tel(inj.on_ms, inj.off_ms, [&](const TelRow& t) { return t.p_filt > hard; });
  EXPECT_TRUE(cross.has_value());
  if (!cross) return row;
  const int64_t det = expect_detected(r, FaultId::OverPressureHard, inj.on_ms,
                                      static_cast<double>(*cross - inj.on_ms) + row.deadline_ms, row);
  EXPECT_EQ(r.state_at(det), SupervisorState::Safe);
  const double relief_v = sup().relief_voltage_v;
  EXPECT_TRUE(r.at(det + kBusLagMs).motor_enabled && r.at(det + kBusLagMs).motor_v == relief_v)
      << "no relief drive";
  EXPECT_TRUE(r.all(det + kBusLagMs, kSprayOnMs, closed)) << "sections must stay closed until reset";
  // Latched: no clear while spraying is requested, however long the condition has been absent.
  EXPECT_EQ(r.count(SupervisorEvent::Kind::FaultCleared, FaultId::OverPressureHard, 0, kSprayOffMs), 0)
      << r.events_text();
  const auto clr = r.cleared_ms(FaultId::OverPressureHard, inj.off_ms);
  EXPECT_EQ(clr, std::optional<int64_t>(kSprayOffMs)) << r.events_text();
  EXPECT_EQ(r.state_at(kSprayOffMs), SupervisorState::Stopped);
  expect_spraying_again(r, kSprayOnMs, "over_pressure_hard");
  row.reaction = fmt::format("safe (filtered p > {} at +{} ms); relief {} V and sections closed at +{} ms",
                             hard, *cross - inj.on_ms, relief_v, det + kBusLagMs - inj.on_ms);
  row.recovered = fmt::format("latched: cleared at spray off ({} ms after removal), spraying after spray on",
                              clr.value_or(-1) - inj.off_ms);
  return row;
}

// Speed faults: the set point is held for speed_hold, then spraying stops (sections closed,
// motor stop). The injections last 1.5 s so both stages show.
struct SpeedCase {
  const char* name;
  const char* file;
  FaultId fault;
  std::function<void(SimWorld&, bool)> set;
};

Row speed_fault(const SpeedCase& c, double expected_ms, double deadline_ms) {
  Row row{c.name, kInjectMs / 1e3};
  const auto inj = inject(c.set, kInjectMs, kInjectMs + 1500);
  const Run r = run(c.file, latched_spec(), inj);
  row.deadline_ms = deadline_ms;
  const int64_t det = expect_detected(r, c.fault, inj.on_ms, expected_ms, row);
  EXPECT_EQ(r.state_at(det), SupervisorState::Spraying) << "holding the set point, still spraying";
  const int64_t stop_at = det + ms_i(sup().speed_hold_ns);
  EXPECT_TRUE(r.all(det, stop_at + kBusLagMs, open)) << "closed before speed_hold";
  EXPECT_TRUE(r.first(det, stop_at, controlling).has_value()) << "valve not controlled while holding";
  EXPECT_EQ(r.state_at(stop_at), SupervisorState::Fault) << r.events_text();
  EXPECT_TRUE(r.all(stop_at + kBusLagMs, inj.off_ms, closed)) << "sections not closed after speed_hold";
  // Held until a follow-on over-pressure (closed sections) asks for relief.
  const int64_t held_to =
      follow_on_over_pressure(r, stop_at, inj.off_ms).value_or(inj.off_ms - kBusLagMs) + kBusLagMs;
  EXPECT_TRUE(r.all(stop_at + kBusLagMs, held_to, stopped_or_unloading))
      << "motor not stopped (or unloading) after speed_hold";
  // Speed frames good again from off_ms (on the 100 ms grid): cleared speed_clear later.
  const int64_t clr = expect_cleared(r, c.fault, inj.off_ms, ms(sup().speed_clear_ns));
  const std::string rec = expect_recovery(r, stop_at, clr, c.name);
  row.reaction = fmt::format("set point held; at +{} ms fault, sections closed, 0 V/off",
                             stop_at + kBusLagMs - inj.on_ms);
  row.recovered = fmt::format("{} ms (clear {} ms), {}", clr - inj.off_ms, ms(sup().speed_clear_ns), rec);
  return row;
}

constexpr double kSpeedPeriodMs = 100;  // sim.speed_period_ms

Row speed_stale() {
  return speed_fault({"speed_stale (tractor ECU silent)", "speed-stale", FaultId::SpeedStale,
                      [](SimWorld& w, bool a) { w.nodes().faults().speed_silent = a; }},
                     ms(sup().speed_stale_ns) - kSpeedPeriodMs, ms(sup().speed_stale_ns));
}

// Invalid frames keep coming from the tractor's address: the speed receiver withdraws the source
// at the first one, so the supervisor's speed_invalid deadline runs from the injection.
Row speed_not_available() {
  return speed_fault({"speed_invalid (0xFFFF not available)", "speed-na", FaultId::SpeedInvalid,
                      [](SimWorld& w, bool a) { w.nodes().faults().speed_not_available = a; }},
                     ms(sup().speed_invalid_ns), ms(sup().speed_invalid_ns));
}

// The speed now comes from another source address (the AgOpenGPS task-controller bug): those
// frames are not this rig's speed, so it goes stale exactly as if the tractor were silent.
Row speed_wrong_source() {
  return speed_fault({"speed_stale (speed from wrong source address 0x22)", "speed-sa", FaultId::SpeedStale,
                      [](SimWorld& w, bool a) { w.nodes().faults().speed_source_address = a ? 0x22 : -1; }},
                     ms(sup().speed_stale_ns) - kSpeedPeriodMs, ms(sup().speed_stale_ns));
}

// Slowing to 0.2 m/s: Holding (sections off, valve held) as soon as the filtered speed is under
// speed_min, spraying again only at speed_resume (hysteresis in the value).
Row speed_below_minimum() {
  Row row{"speed_below_minimum (2 -> 0.2 m/s from 5.0 s; injected = filtered speed < min)", 5.0};
  ScenarioSpec spec;
  // A gentle pick-up (0.9 m/s²) so the 0.3–0.4 m/s hysteresis band spans several telemetry
  // samples whatever the speed estimator's lead.
  spec.duration_s = 12.0;
  spec.speed = {{0.0, 2.0}, {5.0, 2.0}, {5.5, 0.2}, {7.0, 0.2}, {9.0, 2.0}, {12.0, 2.0}};
  const Run r = run("speed-min", spec, {});
  const double vmin = sup().speed_min_mps, vres = sup().speed_resume_mps;
  row.deadline_ms = 0;
  const auto below = r.first_tel(kInjectMs, 12000, [&](const TelRow& t) { return t.speed_filt < vmin; });
  EXPECT_TRUE(below.has_value());
  if (!below) return row;
  row.injected_s = static_cast<double>(*below) / 1e3;  // the condition starts here
  const int64_t det = expect_detected(r, FaultId::SpeedBelowMinimum, *below, 0, row);
  EXPECT_EQ(r.state_at(det), SupervisorState::Holding) << r.events_text();
  const auto resume = r.first_tel(det, 12000, [&](const TelRow& t) { return t.speed_filt >= vres; });
  EXPECT_TRUE(resume.has_value());
  if (!resume) return row;
  // Between speed_min and speed_resume on the way up: still holding.
  const auto above_min = r.first_tel(det, 12000, [&](const TelRow& t) { return t.speed_filt >= vmin; });
  EXPECT_TRUE(above_min && *above_min < *resume);
  EXPECT_TRUE(r.all(det + kBusLagMs, *resume + kBusLagMs, closed));
  EXPECT_TRUE(r.all(det + kBusLagMs, *resume + kBusLagMs, stopped_or_unloading))
      << "valve must be held while holding (or driven toward relief only)";
  const int64_t clr = expect_cleared(r, FaultId::SpeedBelowMinimum, *resume, 0);
  expect_spraying_again(r, clr, "speed_below_minimum");
  row.reaction = fmt::format("holding; sections closed, valve held at +{} ms", det + kBusLagMs - *below);
  row.recovered = fmt::format("when the filtered speed reached {:.2f} m/s, {} ms after it passed "
                              "{:.2f} (hysteresis); spraying", vres, clr - *above_min, vmin);
  return row;
}

Row valve_heartbeat() {
  Row row{"valve_heartbeat_lost", kInjectMs / 1e3};
  const auto inj = inject([](SimWorld& w, bool a) { w.nodes().faults().valve_heartbeat_silent = a; });
  const Run r = run("valve-heartbeat", latched_spec(), inj);
  row.deadline_ms = ms(sup().valve_heartbeat_timeout_ns);
  constexpr double kHeartbeatMs = 100;  // sim heartbeat period
  const int64_t det = expect_detected(r, FaultId::ValveHeartbeatLost, inj.on_ms,
                                      row.deadline_ms - kHeartbeatMs, row);
  EXPECT_EQ(r.state_at(det), SupervisorState::Fault);
  EXPECT_TRUE(r.all(det + kBusLagMs, inj.off_ms, closed));
  const int64_t held_to =
      follow_on_over_pressure(r, det, inj.off_ms).value_or(inj.off_ms - kBusLagMs) + kBusLagMs;
  EXPECT_TRUE(r.all(det + kBusLagMs, held_to, stopped_or_unloading));
  const int64_t clr = expect_cleared(r, FaultId::ValveHeartbeatLost, inj.off_ms,
                                     ms(sup().valve_heartbeat_clear_ns));
  const std::string rec = expect_recovery(r, det, clr, "valve_heartbeat_lost");
  row.reaction = fmt::format("fault; sections closed, 0 V/off at +{} ms", det + kBusLagMs - inj.on_ms);
  row.recovered = fmt::format("{} ms (clear {} ms), {}", clr - inj.off_ms,
                              ms(sup().valve_heartbeat_clear_ns), rec);
  return row;
}

// Sections 3 and 4 report closed while commanded open. Feedback comes every 20 ms; the injection
// is on that grid, so the mismatch is seen from the injection cycle.
Row section_mismatch_alarm() {
  Row row{"section_mismatch < close time (fb stuck 0x3, 1 s)", kInjectMs / 1e3};
  const auto inj = inject([](SimWorld& w, bool a) { w.nodes().faults().section_stuck_mask = a ? 0x3 : -1; });
  const Run r = run("section-alarm", {}, inj);
  row.deadline_ms = ms(sup().section_mismatch_ns);
  const int64_t det = expect_detected(r, FaultId::SectionMismatch, inj.on_ms, row.deadline_ms, row);
  // An alarm: still spraying, sections as commanded, valve controlled.
  EXPECT_EQ(r.state_at(inj.off_ms + 1000), SupervisorState::Spraying) << r.events_text();
  EXPECT_TRUE(r.all(inj.on_ms, inj.off_ms + 1000, open));
  EXPECT_TRUE(r.first(det, inj.off_ms, controlling).has_value());
  const int64_t clr = expect_cleared(r, FaultId::SectionMismatch, inj.off_ms,
                                     ms(sup().section_mismatch_clear_ns));
  row.reaction = "alarm only: spraying, sections open, valve controlled";
  row.recovered = fmt::format("{} ms (clear {} ms)", clr - inj.off_ms,
                              ms(sup().section_mismatch_clear_ns));
  return row;
}

Row section_mismatch_close() {
  Row row{"section_mismatch past close time (fb stuck 0x3, 2.5 s)", kInjectMs / 1e3};
  const auto inj = inject([](SimWorld& w, bool a) { w.nodes().faults().section_stuck_mask = a ? 0x3 : -1; },
                          kInjectMs, kInjectMs + 2500);
  const Run r = run("section-close", latched_spec(), inj);
  row.deadline_ms = ms(sup().section_mismatch_ns);
  const int64_t det = expect_detected(r, FaultId::SectionMismatch, inj.on_ms, row.deadline_ms, row);
  const int64_t close_at = inj.on_ms + ms_i(sup().section_mismatch_close_ns);
  EXPECT_EQ(r.state_at(close_at - 1), SupervisorState::Spraying);
  EXPECT_EQ(r.state_at(close_at), SupervisorState::Fault) << r.events_text();
  EXPECT_TRUE(r.all(det, close_at + kBusLagMs, open));
  EXPECT_TRUE(r.all(close_at + kBusLagMs, kSprayOnMs, closed)) << "latched: closed until reset";
  EXPECT_EQ(r.count(SupervisorEvent::Kind::FaultCleared, FaultId::SectionMismatch, 0, kSprayOffMs), 0)
      << r.events_text();
  const auto clr = r.cleared_ms(FaultId::SectionMismatch, inj.off_ms);
  EXPECT_EQ(clr, std::optional<int64_t>(kSprayOffMs)) << r.events_text();
  expect_spraying_again(r, kSprayOnMs, "section_mismatch (latched)");
  row.reaction = fmt::format("alarm at +{} ms; fault, sections closed at +{} ms (latched)",
                             det - inj.on_ms, close_at + kBusLagMs - inj.on_ms);
  row.recovered = "latched: cleared at spray off, spraying after spray on";
  return row;
}

// A 64-section boom (64 x 1 nozzle, pump and map scaled with it): the commands carry all 64
// bits to the node, and section 64 alone reporting closed is a mismatch, raised on time.
void sixty_four_sections_mismatch_on_the_last() {
  std::string per = "nozzles.per_section=[";
  for (int i = 0; i < 64; ++i) per += i ? ",1" : "1";
  per += "]";
  const double flow = 40.0 * 64 / 12;  // rigs.md's 40 L/min per 12 nozzles
  const std::vector<std::string> sets = {
      per, "supervisor.section_monitor_mask=-1", fmt::format("sim.rig_a.pump_flow_lpm={}", flow),
      "sim.rig_a.nominal_nozzles=64", fmt::format("controller.smc2.pump_flow_lpm={}", flow),
      "controller.smc2.nominal_nozzles=64"};
  constexpr int64_t kAllButLast = 0x7FFF'FFFF'FFFF'FFFF;
  const auto inj = inject([](SimWorld& w, bool a) { w.nodes().faults().section_stuck_mask = a ? kAllButLast : -1; });
  const Run r = run("sections-64", {}, inj, sets);
  constexpr uint64_t kAll64 = ~uint64_t{0};
  EXPECT_EQ(r.at(inj.on_ms - 1).sections, kAll64) << "all 64 sections commanded open";
  Row row{"section 64 of 64 reports closed", kInjectMs / 1e3};
  expect_detected(r, FaultId::SectionMismatch, inj.on_ms, ms(sup().section_mismatch_ns), row);
  EXPECT_EQ(r.count(SupervisorEvent::Kind::FaultRaised, FaultId::SectionMismatch, 0, inj.on_ms), 0);
  EXPECT_EQ(r.state_at(inj.off_ms + 1000), SupervisorState::Spraying) << r.events_text();
  EXPECT_TRUE(r.all(inj.on_ms, inj.off_ms + 1000, [](const Sample& x) { return x.sections == kAll64; }));
}

// The valve jams at 5.0 s (the node takes and reports the commands, the valve does not move) with
// the law resting at 3 bar; from 5.3 s the speed rises to 2.8 m/s, so the law must drive it toward
// 5.9 bar. Raised once the law has driven it: within response delay + window + deadline of the
// first command the valve must have moved on. Reaction: motor stop, sections as they were,
// latched until the operator's spray off/on (latched_spec()).
Row valve_not_responding() {
  Row row{"valve_not_responding (valve jammed 5-7 s; 2 -> 2.8 m/s from 5.3 s)", kInjectMs / 1e3};
  ScenarioSpec spec = latched_spec();
  spec.speed = {{0.0, 2.0}, {5.3, 2.0}, {5.6, 2.8}, {spec.duration_s, 2.8}};
  const auto inj = inject([](SimWorld& w, bool a) { w.nodes().faults().valve_stuck = a; }, kInjectMs,
                          kInjectMs + 2000);
  const Run r = run("valve-stuck", spec, inj);
  const auto& vm = rig_a().loop.valve_monitor;
  const double c1 = vm.c1_v * (1.0 + vm.model_margin_frac);
  const auto drive = r.first(inj.on_ms, inj.off_ms, [&](const Sample& x) {
    return x.motor_enabled && std::fabs(x.motor_v) >= c1;
  });
  const auto det = r.raised_ms(FaultId::ValveNotResponding, inj.on_ms);
  EXPECT_TRUE(drive.has_value()) << "the law never drove the jammed valve";
  EXPECT_TRUE(det.has_value()) << r.events_text();
  if (!drive || !det) return row;
  const int64_t bound = std::llround((vm.response_delay_s + vm.window_s) * 1e3) +
                        ms_i(sup().valve_not_responding_ns);
  row.detected_ms = static_cast<double>(*det - inj.on_ms);
  row.deadline_note = fmt::format("{:.0f} after >= {} ms driven (<= {} ms from the first drive at +{} ms)",
                                  ms(sup().valve_not_responding_ns), std::llround(vm.response_delay_s * 1e3),
                                  bound, *drive - inj.on_ms);
  EXPECT_GE(*det, *drive + ms_i(sup().valve_not_responding_ns)) << r.events_text();
  EXPECT_LE(*det - *drive, bound) << r.events_text();
  EXPECT_EQ(r.count(SupervisorEvent::Kind::FaultRaised, FaultId::ValveNotResponding, 0, inj.on_ms), 0);
  EXPECT_EQ(r.state_at(*det), SupervisorState::Fault) << r.events_text();
  EXPECT_TRUE(r.all(*det + kBusLagMs, kSprayOffMs, stopped)) << "a valve that does not move is driven";
  EXPECT_TRUE(r.all(inj.on_ms, kSprayOffMs, open)) << "sections stay as they are";
  // Latched: the valve is free again from 7 s, but the motor stays stopped until spray off/on.
  EXPECT_EQ(r.count(SupervisorEvent::Kind::FaultCleared, FaultId::ValveNotResponding, 0, kSprayOffMs), 0)
      << r.events_text();
  const auto clr = r.cleared_ms(FaultId::ValveNotResponding, kSprayOffMs);
  EXPECT_TRUE(clr && *clr <= kSprayOffMs + ms_i(sup().valve_not_responding_clear_ns)) << r.events_text();
  const std::string rec = expect_recovery(r, kSprayOffMs, kSprayOnMs, "valve_not_responding");
  row.reaction = fmt::format("fault; 0 V/off at +{} ms, sections open (as commanded)",
                             *det + kBusLagMs - inj.on_ms);
  row.recovered = fmt::format("latched: cleared {} ms after spray off, {}",
                              clr ? *clr - kSprayOffMs : -1, rec);
  return row;
}

// Bus state faults act in the cycle they are seen (deadline 0).
Row bus_off(bool link_down) {
  Row row{link_down ? "can_bus_off (link down)" : "can_bus_off (bus-off)", kInjectMs / 1e3};
  const auto inj = inject(
      [link_down](SimWorld& w, bool a) {
        if (link_down) {
          if (w.hub()->link_down() != a) w.hub()->set_link_down(a);
        } else {
          w.hub()->set_state(a ? can::BusState::BusOff : can::BusState::Active);
        }
      },
      kInjectMs, kInjectMs + 500);
  const Run r = run(link_down ? "link-down" : "bus-off", latched_spec(), inj);
  row.deadline_ms = 0;
  const int64_t det = expect_detected(r, FaultId::CanBusOff, inj.on_ms, 0, row);
  EXPECT_EQ(r.state_at(det), SupervisorState::Safe);
  // Nothing reaches the nodes: the valve node stops its motor by itself after its command
  // timeout; the section node keeps its last command until the bus is back.
  const int64_t timeout = rig_a().sim.nodes.valve_command_timeout_ms;
  const auto motor_off = r.first(inj.on_ms, inj.off_ms, stopped);
  EXPECT_TRUE(motor_off.has_value());
  if (motor_off) {
    EXPECT_NEAR(static_cast<double>(*motor_off - inj.on_ms), static_cast<double>(timeout), 3);
  }
  const auto sec_closed = r.first(inj.off_ms, kSprayOffMs, closed);
  EXPECT_TRUE(sec_closed.has_value());
  if (sec_closed) {
    EXPECT_LE(*sec_closed - inj.off_ms, kBusLagMs + 1);
    EXPECT_TRUE(r.all(*sec_closed, kSprayOnMs, closed));
  }
  EXPECT_EQ(r.count(SupervisorEvent::Kind::FaultCleared, FaultId::CanBusOff, 0, kSprayOffMs), 0);
  const auto clr = r.cleared_ms(FaultId::CanBusOff, inj.off_ms);
  EXPECT_EQ(clr, std::optional<int64_t>(kSprayOffMs)) << r.events_text();
  expect_spraying_again(r, kSprayOnMs, "can_bus_off");
  row.reaction = fmt::format(
      "safe; node stops motor on its {} ms command timeout (+{} ms); sections closed on the bus's return (+{} ms)",
      timeout, motor_off.value_or(-1) - inj.on_ms, sec_closed.value_or(-1) - inj.on_ms);
  row.recovered = "latched: cleared at spray off, spraying after spray on";
  return row;
}

Row error_passive() {
  Row row{"can_error_passive", kInjectMs / 1e3};
  const auto inj = inject([](SimWorld& w, bool a) {
    w.hub()->set_state(a ? can::BusState::ErrorPassive : can::BusState::Active);
  });
  const Run r = run("error-passive", {}, inj);
  row.deadline_ms = 0;
  const int64_t det = expect_detected(r, FaultId::CanErrorPassive, inj.on_ms, 0, row);
  EXPECT_EQ(r.state_at(inj.off_ms + 2000), SupervisorState::Spraying) << r.events_text();
  EXPECT_EQ(r.out.events.size(), static_cast<std::size_t>(3)) << "start, raised, cleared only\n"
                                                               << r.events_text();
  EXPECT_TRUE(r.all(inj.on_ms, inj.off_ms + 1000, open));
  EXPECT_TRUE(r.first(det + kBusLagMs, inj.off_ms, controlling).has_value());
  const int64_t clr = expect_cleared(r, FaultId::CanErrorPassive, inj.off_ms, ms(sup().bus_clear_ns));
  row.reaction = "alarm only: spraying, valve controlled, sections open";
  row.recovered = fmt::format("{} ms (clear {} ms)", clr - inj.off_ms, ms(sup().bus_clear_ns));
  return row;
}

// A target the nozzle window cannot give: 60 L/ha at 2 m/s needs 0.27 bar, the set point is
// clamped at p_min = 1 bar, so the applied rate stays ~115 L/ha (000 eq. 1 with q ∝ √p).
Row off_rate() {
  Row row{"off_rate (target 60 L/ha below the nozzle window)", kInjectMs / 1e3};
  ScenarioSpec spec;
  spec.duration_s = 14.0;
  spec.rate = {{0.0, 200.0}, {5.0, 60.0}, {11.5, 200.0}};
  const Run r = run("off-rate", spec, {});
  row.deadline_ms = ms(sup().off_rate_ns);
  const double tol = sup().off_rate_tolerance_pct / 100.0;
  const auto off = [&](const TelRow& t) {
    return t.target > 0 && !(std::fabs(t.applied - t.target) <= tol * t.target);
  };
  const auto onset = r.first_tel(kInjectMs, 14000, off);
  EXPECT_TRUE(onset.has_value());
  if (!onset) return row;
  EXPECT_EQ(*onset, kInjectMs);
  const int64_t det = expect_detected(r, FaultId::OffRate, kInjectMs,
                                      static_cast<double>(*onset - kInjectMs) + row.deadline_ms, row);
  EXPECT_EQ(r.state_at(det + 100), SupervisorState::Spraying) << "an alarm, not a shutdown";
  EXPECT_TRUE(r.all(kInjectMs, 14000, open));
  EXPECT_TRUE(r.first(det + kBusLagMs, 11500, controlling).has_value());
  const auto last_off = r.last_tel(kInjectMs, 14000, off);
  const int64_t clr = expect_cleared(r, FaultId::OffRate, *last_off + 1, ms(sup().off_rate_clear_ns));
  row.reaction = "alarm only: spraying, sections open, valve controlled";
  row.recovered = fmt::format("{} ms after back within {}% (clear {} ms)", clr - (*last_off + 1),
                              sup().off_rate_tolerance_pct, ms(sup().off_rate_clear_ns));
  return row;
}

// In simulated time a stalled cycle cannot overrun (the clock waits for the loop), so this one
// runs in real time: the script sleeps 2 ms in each of kStalls consecutive cycles (> the 1 ms
// period). The streak reaches the limit after `limit` overrunning cycles; asserted in cycles,
// the milliseconds are printed only.
Row overrun_streak() {
  Row row{"overrun_streak (real time, 2 ms stall x 15 cycles)", 1.0};
  constexpr int kStalls = 15;
  constexpr int64_t kStallFromMs = 1000, kOffMs = 2500, kOnMs = 3000;
  int stalls = 0;
  int64_t first_stall_wall = 0;
  ScenarioSpec spec;
  spec.duration_s = 3.5;
  spec.spray = {{0.0, true}, {kOffMs / 1e3, false}, {kOnMs / 1e3, true}};
  const Run r = run("overrun", spec, {}, {}, "real", [&](double t, SimWorld&) {
    if (t * 1000.0 < kStallFromMs || stalls >= kStalls) return;
    if (stalls == 0) first_stall_wall = wall_now_ns();
    ++stalls;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  });
  const uint32_t limit = sup().overrun_streak_limit;
  row.deadline_note = fmt::format("{} overruns", limit);
  // The stalled cycles' samples: the first one with t >= kStallFromMs.
  std::size_t i0 = 0;
  while (i0 < r.samples.size() && r.samples[i0].t_ms < kStallFromMs) ++i0;
  if (i0 >= r.samples.size()) {
    ADD_FAILURE() << "no samples after the stall";
    return row;
  }
  EXPECT_TRUE(open(r.samples[i0]) && controlling(r.samples[i0]));
  std::size_t i1 = i0;
  while (i1 < r.samples.size() && !closed(r.samples[i1])) ++i1;
  if (i1 >= r.samples.size()) {
    ADD_FAILURE() << "sections never closed\n" << r.events_text();
    return row;
  }
  // Cycles i0 .. i0+limit-1 overrun; cycle i0+limit sees the streak and commands the safe stop;
  // the node shows it kBusLagMs cycles later. One spontaneous overrun just before may advance it.
  const std::size_t cycles = i1 - i0 - static_cast<std::size_t>(kBusLagMs);
  EXPECT_GE(cycles + 1, limit);
  EXPECT_LE(cycles, limit);
  EXPECT_TRUE(stopped(r.samples[i1]));
  // Event order: raised, Safe, cleared only at spray off (latched), stopped, spraying.
  std::vector<std::string> seq;
  for (const auto& e : r.out.events) {
    if (e.fault == FaultId::OverrunStreak && e.kind != SupervisorEvent::Kind::StateChange)
      seq.push_back(std::string(to_string(e.kind)));
    if (e.kind == SupervisorEvent::Kind::StateChange) seq.push_back(std::string(to_string(e.to)));
  }
  const std::vector<std::string> want{"spraying", "raised", "safe", "cleared", "stopped", "spraying"};
  EXPECT_EQ(seq, want) << r.events_text();
  // The node sees the sections closed from the reaction until spraying is switched on again.
  std::size_t i2 = i1;
  while (i2 < r.samples.size() && r.samples[i2].t_ms < kOnMs) {
    EXPECT_TRUE(closed(r.samples[i2])) << "t=" << r.samples[i2].t_ms;
    if (!closed(r.samples[i2])) break;
    ++i2;
  }
  const auto raised = std::find_if(r.out.events.begin(), r.out.events.end(), [](const auto& e) {
    return e.kind == SupervisorEvent::Kind::FaultRaised && e.fault == FaultId::OverrunStreak;
  });
  if (raised != r.out.events.end() && first_stall_wall != 0)
    row.detected_ms = ms(raised->t_ns - first_stall_wall);
  row.expected_ms = NAN;
  row.injected_s = static_cast<double>(r.samples[i0].t_ms) / 1e3;
  row.reaction = fmt::format("safe; sections closed, 0 V/off observed {} cycles after the first "
                             "stall (limit {})", i1 - i0, limit);
  row.recovered = "latched: cleared at spray off, spraying after spray on";
  return row;
}

// ----------------------------------------------------------------------------------------------

TEST(SupervisorFaults, PressureStale) { pressure_stale(); }
TEST(SupervisorFaults, PressureInvalidNaN) { pressure_invalid(); }
TEST(SupervisorFaults, OverPressureSoftLimit) { over_pressure_soft(); }
TEST(SupervisorFaults, OverPressureHardLimit) { over_pressure_hard(); }
TEST(SupervisorFaults, SpeedStale) { speed_stale(); }
TEST(SupervisorFaults, SpeedNotAvailable) { speed_not_available(); }
TEST(SupervisorFaults, SpeedWrongSourceAddress) { speed_wrong_source(); }
TEST(SupervisorFaults, SpeedBelowMinimum) { speed_below_minimum(); }
TEST(SupervisorFaults, ValveHeartbeatLost) { valve_heartbeat(); }
TEST(SupervisorFaults, SectionMismatchAlarm) { section_mismatch_alarm(); }
TEST(SupervisorFaults, SectionMismatchClosesAndLatches) { section_mismatch_close(); }
TEST(SupervisorFaults, SixtyFourSectionsMismatchOnTheLast) { sixty_four_sections_mismatch_on_the_last(); }
TEST(SupervisorFaults, CanBusOff) { bus_off(false); }
TEST(SupervisorFaults, CanLinkDown) { bus_off(true); }
TEST(SupervisorFaults, CanErrorPassive) { error_passive(); }
TEST(SupervisorFaults, OverrunStreakRealTime) { overrun_streak(); }
TEST(SupervisorFaults, OffRateAlarm) { off_rate(); }
TEST(SupervisorFaults, ValveNotRespondingStopsTheMotorAndLatches) { valve_not_responding(); }

// Every case again, for the table (each TEST above runs in its own process under ctest).
TEST(SupervisorFaults, Table) {
  std::vector<Row> rows;
  for (auto f : {pressure_stale, pressure_invalid, over_pressure_soft, over_pressure_hard,
                 speed_stale, speed_not_available, speed_wrong_source, speed_below_minimum,
                 valve_heartbeat, section_mismatch_alarm, section_mismatch_close})
    rows.push_back(f());
  rows.push_back(bus_off(false));
  rows.push_back(bus_off(true));
  rows.push_back(error_passive());
  rows.push_back(overrun_streak());
  rows.push_back(off_rate());
  rows.push_back(valve_not_responding());
  std::printf("\n%s\n", table_text(rows).c_str());
}

}  // namespace
}  // namespace spray::daemon
