// Issue 8, section switching on the simulated Rig A (benchmarks.md scenario 4, "sections").
//  - The floor: what ideal pre-positioning reaches with instant section valves on the simulated
//    model (the sim's own hydraulics: Q_p, K_n, the map), for every change of the scenario at
//    2.0 and 2.8 m/s. With instant valves no angle holds both nozzle counts; the best return-valve
//    angle splits the jump so that the deviation before and after the switch is equal, and keeps
//    the high side below a 6.4 bar ceiling (rigs.md "Section valves and the pressure jump").
//  - The shipped default on the same scenario, with instant and with 0.5-s section valves, printed
//    beside the floor (ctest -R RigASections -V).
//  - The issue's targets, as DISABLED_ tests until the section-change compensation lands:
//    run them with --gtest_also_run_disabled_tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "closed_loop_run.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/rig_config.hpp"
#include "spray/sim/boom.hpp"
#include "spray/sim/rig_a_hydraulics.hpp"

namespace {

using spray::test::run_closed_loop;

constexpr double kCeilingBar = 6.4;  // rigs.md: below the supervisor's 6.5 bar soft limit
constexpr double kRateLpha = 200.0;

struct Speed {
  const char* scenario;
  double mps;
};
const Speed kSpeeds[] = {{"config/scenarios/sections.toml", 2.0},
                         {"config/scenarios/sections-2.8.toml", 2.8}};
const double kSwitchTimes[] = {0.0, 0.5};

spray::daemon::RigConfig rig_a_config() {
  auto doc = spray::daemon::ConfigDocument::load_file(spray::test::source_path("config/rig-a.toml"));
  return spray::daemon::load_rig_config(doc);
}

// rigs.md "Nozzles and the set point": q = V·60·v·s/10⁴, p = p_ref·(q/q_ref)².
double set_point_bar(const spray::sim::BoomLayout& b, double mps) {
  const double q = kRateLpha * 60.0 * mps * b.nozzle_spacing_m / 1e4;
  return b.nozzle_p_ref_bar * (q / b.nozzle_q_ref_lpm) * (q / b.nozzle_q_ref_lpm);
}

struct FloorResult {
  double pct = 0.0;        // the larger |p − p_set|/p_set of the two sides, at the best angle
  double angle_deg = 0.0;  // the return-valve angle of the best split
  bool at_ceiling = false; // the balanced split would have passed the ceiling
};

// Bisection for the x where f(x) = 0, f non-decreasing in x (the map rises with the angle).
template <typename F>
double bisect(const spray::sim::RigAParams& p, F f) {
  double lo = p.angle_min_deg, hi = p.angle_max_deg;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

FloorResult balanced_floor(const spray::sim::RigAParams& p, double p_set, int n_from, int n_to) {
  const auto P = [&](double x, int n) { return spray::sim::rig_a_section_pressure_bar(p, x, n); };
  const auto dev = [&](double x) {
    return std::max(std::fabs(P(x, n_from) - p_set), std::fabs(P(x, n_to) - p_set)) / p_set;
  };
  // Equal deviation on both sides: P(x, n_from) + P(x, n_to) = 2 p_set.
  FloorResult r;
  r.angle_deg = bisect(p, [&](double x) { return P(x, n_from) + P(x, n_to) - 2.0 * p_set; });
  const int n_high = std::min(n_from, n_to);  // fewer nozzles: the high side
  if (P(r.angle_deg, n_high) > kCeilingBar) {
    r.at_ceiling = true;
    r.angle_deg = bisect(p, [&](double x) { return P(x, n_high) - kCeilingBar; });
  }
  r.pct = 100.0 * dev(r.angle_deg);
  return r;
}

int nozzles(const spray::sim::BoomLayout& b, unsigned mask) {
  return spray::sim::open_nozzles(b, mask);
}

std::string change_name(const spray::sim::BoomLayout& b, unsigned from, unsigned to) {
  return std::to_string(nozzles(b, from)) + " -> " + std::to_string(nozzles(b, to));
}

std::string fmt_opt(const nlohmann::json& v, bool sign = false) {
  if (v.is_null()) return "never";
  char buf[32];
  if (sign)
    std::snprintf(buf, sizeof buf, "%+.3f", v.get<double>());
  else
    std::snprintf(buf, sizeof buf, "%.3f", v.get<double>());
  return buf;
}

// One run per speed and switching time, shared by the tests of this process.
const spray::test::ClosedLoopRun& shipped_run(const Speed& s, double switch_s) {
  static std::map<std::pair<double, double>, spray::test::ClosedLoopRun> runs;
  const auto key = std::make_pair(s.mps, switch_s);
  auto it = runs.find(key);
  if (it == runs.end()) {
    // The rig's section valves and what the daemon is told of them ([section_compensation]).
    const std::string sw = std::to_string(switch_s);
    it = runs.emplace(key, run_closed_loop("config/rig-a.toml", s.scenario, "",
                                           {"sim.section_switch_s=" + sw,
                                            "section_compensation.section_switch_s=" + sw}))
             .first;
  }
  return it->second;
}

const nlohmann::json& changes_of(const spray::test::ClosedLoopRun& r) {
  return r.report.at("control").at("sections");
}

std::map<std::string, int> faults_other_than_speed(const spray::test::ClosedLoopRun& r) {
  std::map<std::string, int> out;
  for (const auto& [name, n] : r.report.at("supervisor").at("fault_counts").items())
    if (name != "speed_below_minimum" && n.get<int>() > 0) out[name] = n.get<int>();
  return out;
}

// rigs.md quotes the floor for four changes; the sim's hydraulics must give the same.
TEST(RigASections, FloorOnTheSimulatedModelMatchesRigsMd) {
  const auto cfg = rig_a_config();
  const auto& p = cfg.sim.rig_a;
  const double p2 = set_point_bar(p.boom, 2.0), p28 = set_point_bar(p.boom, 2.8);
  EXPECT_NEAR(p2, 3.0, 1e-9);
  EXPECT_NEAR(p28, 5.88, 1e-9);
  struct Quote {
    double p_set;
    int from, to;
    double pct;
  };
  for (const Quote q : {Quote{p2, 12, 3, 26.0}, Quote{p2, 12, 9, 9.0}, Quote{p28, 12, 9, 15.0},
                        Quote{p28, 12, 3, 44.0}}) {
    const FloorResult f = balanced_floor(p, q.p_set, q.from, q.to);
    const FloorResult back = balanced_floor(p, q.p_set, q.to, q.from);
    std::printf("  floor at %.2f bar, %2d -> %2d nozzles: ±%.1f %% at %.2f° (%s); reopening %.1f %%\n",
                q.p_set, q.from, q.to, f.pct, f.angle_deg,
                f.at_ceiling ? "high side at the 6.4 bar ceiling" : "balanced", back.pct);
    EXPECT_NEAR(f.pct, q.pct, 1.0) << q.from << " -> " << q.to << " at " << q.p_set << " bar";
    EXPECT_NEAR(back.pct, f.pct, 1e-6) << "rigs.md: the same figures for re-opening";
  }
  // A fixed angle (no pre-positioning) at 3 bar: 12 → 3 gives ≈ 5.6 bar, 12 → 9 ≈ 3.6 bar.
  const double x3 = spray::sim::rig_a_angle_for_pressure_deg(p, p2);
  EXPECT_NEAR(spray::sim::rig_a_section_pressure_bar(p, x3, 3), 5.6, 0.1);
  EXPECT_NEAR(spray::sim::rig_a_section_pressure_bar(p, x3, 9), 3.6, 0.1);
}

// The table: per change, the floor and the shipped default's figures with instant and 0.5-s
// section valves. Asserts only that the scenario produced its eight changes with figures.
TEST(RigASections, ShippedDefaultBesideTheFloor) {
  const auto cfg = rig_a_config();
  const auto& p = cfg.sim.rig_a;
  for (const Speed& s : kSpeeds) {
    const double p_set = set_point_bar(p.boom, s.mps);
    std::printf("\n  sections at %.1f m/s, 200 L/ha (p_set %.2f bar), shipped default (%s)\n", s.mps,
                p_set, shipped_run(s, 0.0).report.at("controller").get<std::string>().c_str());
    std::printf("  | t s  | nozzles | floor %% | instant: peak %% | recovery s | offset m "
                "| 0.5-s valves: peak %% | recovery s | offset m |\n");
    const auto& inst = changes_of(shipped_run(s, 0.0));
    const auto& slow = changes_of(shipped_run(s, 0.5));
    ASSERT_EQ(inst.size(), 8u);
    ASSERT_EQ(slow.size(), 8u);
    for (std::size_t i = 0; i < inst.size(); ++i) {
      const auto& a = inst[i];
      const auto& b = slow[i];
      const auto from = a.at("from_mask").get<unsigned>(), to = a.at("to_mask").get<unsigned>();
      const FloorResult f = balanced_floor(p, p_set, nozzles(p.boom, from), nozzles(p.boom, to));
      std::printf("  | %4.1f | %-7s | %7.1f | %15.1f | %10s | %8s | %20.1f | %10s | %8s |\n",
                  a.at("t_s").get<double>(), change_name(p.boom, from, to).c_str(), f.pct,
                  a.at("peak_deviation_pct").get<double>(), fmt_opt(a.at("recovery_s")).c_str(),
                  fmt_opt(a.at("switch_offset_m"), true).c_str(),
                  b.at("peak_deviation_pct").get<double>(), fmt_opt(b.at("recovery_s")).c_str(),
                  fmt_opt(b.at("switch_offset_m"), true).c_str());
      EXPECT_TRUE(std::isfinite(a.at("peak_deviation_pct").get<double>()));
      EXPECT_EQ(b.at("from_mask"), a.at("from_mask"));
    }
    for (double sw : kSwitchTimes) {
      std::printf("  supervisor faults (section_switch_s %.1f), speed_below_minimum aside:", sw);
      const auto faults = faults_other_than_speed(shipped_run(s, sw));
      if (faults.empty()) std::printf(" none");
      for (const auto& [name, n] : faults) std::printf(" %s ×%d", name.c_str(), n);
      std::printf("\n");
    }
  }
}

// rigs.md: end-position feedback of 0.5-s valves disagrees with the command for 0.5 s plus a
// feedback period on every change; supervisor.section_mismatch_ms must not call that a fault.
TEST(RigASections, SlowSectionValvesDoNotTripSectionMismatch) {
  const auto cfg = rig_a_config();
  const double deadline_ms = static_cast<double>(cfg.supervisor.section_mismatch_ns) * 1e-6;
  std::printf("  section_mismatch deadline %.0f ms against 0.5-s valves\n", deadline_ms);
  for (const Speed& s : kSpeeds) {
    const auto& counts = shipped_run(s, 0.5).report.at("supervisor").at("fault_counts");
    EXPECT_EQ(counts.at("section_mismatch").get<int>(), 0) << s.scenario;
  }
}

// ---- The issue's targets for the shipped default (issue 8, "What it must show"). ----
// Enabled once the section-change compensation is in: drop the DISABLED_ prefixes.

// Peak with instant valves: ≤ 35 % at 2.0 m/s, ≤ 57 % at 2.8 m/s (1.3 × the worst floor).
TEST(RigASections, InstantValvesPeakWithinIssueLimits) {
  for (const Speed& s : kSpeeds) {
    const double limit = s.mps < 2.5 ? 35.0 : 57.0;
    for (const auto& c : changes_of(shipped_run(s, 0.0)))
      EXPECT_LE(c.at("peak_deviation_pct").get<double>(), limit) << s.scenario << " t=" << c.at("t_s");
  }
}

// The same, change by change: ≤ 1.3 × the floor of that change.
TEST(RigASections, InstantValvesPeakWithin1p3FloorPerChange) {
  const auto cfg = rig_a_config();
  const auto& p = cfg.sim.rig_a;
  for (const Speed& s : kSpeeds) {
    const double p_set = set_point_bar(p.boom, s.mps);
    for (const auto& c : changes_of(shipped_run(s, 0.0))) {
      const FloorResult f = balanced_floor(p, p_set, nozzles(p.boom, c.at("from_mask").get<unsigned>()),
                                           nozzles(p.boom, c.at("to_mask").get<unsigned>()));
      EXPECT_LE(c.at("peak_deviation_pct").get<double>(), 1.3 * f.pct) << s.scenario << " t=" << c.at("t_s");
    }
  }
}

// With sim.section_switch_s = 0.5: ≤ 10 % at both speeds.
TEST(RigASections, SlowValvesPeakAtMost10Pct) {
  for (const Speed& s : kSpeeds)
    for (const auto& c : changes_of(shipped_run(s, 0.5)))
      EXPECT_LE(c.at("peak_deviation_pct").get<double>(), 10.0) << s.scenario << " t=" << c.at("t_s");
}

// Every change back within ±5 % in ≤ 0.5 s, both speeds, both valve times.
TEST(RigASections, EveryChangeRecoversWithinHalfASecond) {
  for (const Speed& s : kSpeeds)
    for (double sw : kSwitchTimes)
      for (const auto& c : changes_of(shipped_run(s, sw))) {
        ASSERT_FALSE(c.at("recovery_s").is_null()) << s.scenario << " sw=" << sw << " t=" << c.at("t_s");
        EXPECT_LE(c.at("recovery_s").get<double>(), 0.5) << s.scenario << " sw=" << sw << " t=" << c.at("t_s");
      }
}

// No supervisor fault in any run, speed_below_minimum aside.
TEST(RigASections, NoSupervisorFaultButSpeedBelowMinimum) {
  for (const Speed& s : kSpeeds)
    for (double sw : kSwitchTimes)
      EXPECT_TRUE(faults_other_than_speed(shipped_run(s, sw)).empty())
          << s.scenario << " sw=" << sw << ": " << shipped_run(s, sw).report.at("supervisor").dump();
}

}  // namespace
