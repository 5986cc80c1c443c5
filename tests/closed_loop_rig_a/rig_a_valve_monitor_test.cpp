// The stuck-valve row (valve_not_responding, [valve_monitor]) on the simulated Rig A, in-process:
// - the shipped scenarios (step-rig-a, field-pass, rate-change, sections, sections-2.8, the two
//   sections scenarios also with 0.5-s section valves) at every robustness corner (delays ±25 %,
//   dead zone ±15 %, K_m ±15 %, noise ×1.5) never raise it. The table (ctest -R RigAValveMonitor
//   -V) gives the margin: the longest run of cycles the monitor said "not responding" against
//   the deadline, and the largest travel a window's commands guaranteed;
// - a valve that jams (the node takes and reports the commands, the valve does not move,
//   sim/can_nodes SimulatedRigFaults::valve_stuck) raises it once the law has driven it far
//   enough to tell (min_travel_deg guaranteed within a window), response delay + deadline later;
//   not while it rests.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "closed_loop_run.hpp"
#include "robustness_corners.hpp"
#include "spray/daemon/fault_ids.hpp"

namespace {

using spray::daemon::FaultId;
using spray::daemon::SupervisorEvent;
using spray::test::run_closed_loop;

struct Case {
  std::string label, scenario;
  std::vector<std::string> sets;
};

std::vector<Case> cases() {
  const std::vector<std::string> slow{"sim.section_switch_s=0.5", "section_compensation.section_switch_s=0.5"};
  return {{"step-rig-a", "config/scenarios/step-rig-a.toml", {}},
          {"field-pass", "config/scenarios/field-pass.toml", {}},
          {"rate-change", "config/scenarios/rate-change.toml", {}},
          {"sections", "config/scenarios/sections.toml", {}},
          {"sections 0.5-s valves", "config/scenarios/sections.toml", slow},
          {"sections-2.8", "config/scenarios/sections-2.8.toml", {}},
          {"sections-2.8 0.5-s valves", "config/scenarios/sections-2.8.toml", slow}};
}

std::optional<double> raised_s(const std::vector<SupervisorEvent>& events, double from_s = 0) {
  for (const auto& e : events)
    if (e.kind == SupervisorEvent::Kind::FaultRaised && e.fault == FaultId::ValveNotResponding &&
        static_cast<double>(e.t_ns) * 1e-9 >= from_s)
      return static_cast<double>(e.t_ns) * 1e-9;
  return std::nullopt;
}

const spray::daemon::RigConfig& rig_a() {
  static const auto cfg = spray::daemon::load_rig_config(
      spray::daemon::ConfigDocument::load_file(spray::test::source_path("config/rig-a.toml")));
  return cfg;
}

TEST(RigAValveMonitor, ShippedScenariosAtEveryRobustnessCornerNeverRaiseIt) {
  spdlog::set_level(spdlog::level::err);
  const double deadline_ms = static_cast<double>(rig_a().supervisor.valve_not_responding_ns) / 1e6;
  const auto corners = spray::test::robustness_corners();
  std::printf("  longest run of \"not responding\" (ms, deadline %.0f ms) / largest guaranteed travel of a "
              "window (deg)\n  | scenario |", deadline_ms);
  for (const auto& c : corners) std::printf(" %s |", c.name.c_str());
  std::printf("\n  |---|");
  for (std::size_t i = 0; i < corners.size(); ++i) std::printf("---|");
  std::printf("\n");
  double worst = 0;
  for (const auto& k : cases()) {
    std::printf("  | %s |", k.label.c_str());
    for (const auto& c : corners) {
      std::vector<std::string> sets = k.sets;
      sets.insert(sets.end(), c.sets.begin(), c.sets.end());
      const auto r = run_closed_loop("config/rig-a.toml", k.scenario, "", sets);
      const auto& vm = r.report.at("supervisor").at("valve_monitor");
      const double longest = vm.at("longest_not_responding_ms").get<double>();
      worst = std::max(worst, longest);
      std::printf(" %.0f / %.1f |", longest, vm.at("max_commanded_deg").get<double>());
      EXPECT_EQ(r.report.at("supervisor").at("fault_counts").at("valve_not_responding").get<int>(), 0)
          << k.label << ", " << c.name;
      EXPECT_LT(longest, deadline_ms) << k.label << ", " << c.name;
    }
    std::printf("\n");
  }
  std::printf("  worst: %.0f ms of the %.0f ms deadline\n", worst, deadline_ms);
}

// The valve jams with the pressure steady (the law resting); the next set-point step or speed
// change has the law drive it. From the jam on, the test sums the travel the node's commands
// guaranteed (the monitor's own model) over the trailing window: once that reaches
// min_travel_deg, the fault must come response_delay + deadline later (± a few cycles of bus
// lag), and not before. (Away from section changes: those restart the monitor's windows.)
struct Jam {
  const char* scenario;
  double jam_s;
};

struct JamResult {
  std::optional<double> raised_s, evidence_s;  // evidence: guaranteed travel over W reached θ
};

struct JamTrace {
  explicit JamTrace(std::size_t n) : ring(n, 0.0) {}
  std::vector<double> ring;  // guaranteed travel per cycle (no allocation in the loop thread)
  std::size_t i = 0;
  double sum = 0, evidence_s = -1;
};

JamResult run_jam(const Jam& j, const std::vector<std::string>& sets = {}) {
  const auto& c = rig_a();
  const double dt = 1.0 / c.loop_rate_hz;
  const auto monitor = std::make_shared<spray::control::ValveResponseMonitor>(c.loop.valve_monitor, dt);
  const auto trace = std::make_shared<JamTrace>(
      static_cast<std::size_t>(std::llround(c.loop.valve_monitor.window_s / dt)));
  const double theta = c.loop.valve_monitor.min_travel_deg;
  const auto r = run_closed_loop(
      "config/rig-a.toml", j.scenario, "", sets,
      [jam = j.jam_s, monitor, trace, theta, dt](double t, spray::sim::SimWorld& w) {
        w.nodes().faults().valve_stuck = t >= jam;
        if (t < jam || trace->evidence_s >= 0) return;
        const double v = w.nodes().motor_enabled() ? w.nodes().motor_voltage_v() : 0.0;
        const double g = monitor->guaranteed_travel_deg(v, dt);
        trace->sum += g - trace->ring[trace->i];
        trace->ring[trace->i] = g;
        trace->i = (trace->i + 1) % trace->ring.size();
        if (std::fabs(trace->sum) >= theta) trace->evidence_s = t;
      });
  JamResult out;
  out.raised_s = raised_s(r.events);
  if (trace->evidence_s >= 0) out.evidence_s = trace->evidence_s;
  return out;
}

void expect_found(const Jam& j, const std::vector<std::string>& sets = {}) {
  const auto& c = rig_a();
  const double expected_s = c.loop.valve_monitor.response_delay_s +
                            static_cast<double>(c.supervisor.valve_not_responding_ns) * 1e-9;
  constexpr double kLagS = 0.005;  // the node sees a command a cycle or two after the loop sent it
  const JamResult r = run_jam(j, sets);
  ASSERT_TRUE(r.evidence_s.has_value()) << "the law never drove the jammed valve far enough to tell";
  ASSERT_TRUE(r.raised_s.has_value()) << "valve_not_responding never raised";
  EXPECT_NEAR(*r.raised_s - *r.evidence_s, expected_s, kLagS);
  std::printf("  %s, jammed at %.1f s: %.0f° guaranteed by %.3f s, raised at %.3f s (+%.0f ms: "
              "response delay + deadline %.0f ms)\n",
              j.scenario, j.jam_s, c.loop.valve_monitor.min_travel_deg, *r.evidence_s, *r.raised_s,
              (*r.raised_s - *r.evidence_s) * 1e3, expected_s * 1e3);
}

TEST(RigAValveMonitor, AJammedValveRaisesItOnceDrivenWithinItsDeadline) {
  spdlog::set_level(spdlog::level::err);
  for (const Jam& j : {Jam{"config/scenarios/step-rig-a.toml", 14.0},    // then 3 -> 5 bar at 15 s
                       Jam{"config/scenarios/step-rig-a.toml", 19.0},    // then 5 -> 2 bar at 20 s
                       Jam{"config/scenarios/field-pass.toml", 16.0},    // then the headland slow-down
                       Jam{"config/scenarios/field-pass.toml", 33.0}}) { // then the stop from 2.8 m/s
    SCOPED_TRACE(std::string(j.scenario) + " jam at " + std::to_string(j.jam_s));
    expect_found(j);
  }
}

// The same jam on the slowest valve the monitor's model margin covers (the robustness corner
// delays +25 %, dead zone +15 %, K_m −15 %): found the same way.
TEST(RigAValveMonitor, AJammedSlowValveIsFoundToo) {
  spdlog::set_level(spdlog::level::err);
  std::vector<std::string> sets;
  for (const auto& c : spray::test::robustness_corners())
    if (c.name.find("h +25% dz +15% Km -15%") != std::string::npos) sets = c.sets;
  ASSERT_FALSE(sets.empty());
  expect_found({"config/scenarios/step-rig-a.toml", 14.0}, sets);
}

}  // namespace
