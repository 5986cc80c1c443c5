// Section valves as they are (docs/section-valves.md): the shipped config told nothing about the
// valves (section_compensation.section_switch_s = -1) learns them, never trips an over-pressure
// or latches, and a valve that slows is a maintenance warning, not a fault. The figures are
// tools/reports/section_valves.py.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "closed_loop_run.hpp"

namespace {

using spray::test::ClosedLoopRun;
using spray::test::run_closed_loop;

std::vector<std::string> valves(double mean_s, double drift = 1.0) {
  std::vector<std::string> s{"section_compensation.section_switch_s=-1",
                             "sim.section_valves.mean_s=" + std::to_string(mean_s),
                             "sim.section_valves.spread_pct=30", "sim.section_valves.open_factor=1.5",
                             "sim.section_valves.dead_time_s=0.05"};
  if (drift != 1.0) {
    s.push_back("sim.section_valves.drift_factor=" + std::to_string(drift));
    s.push_back("sim.section_valves.drift_over_s=32");
  }
  return s;
}

int count(const ClosedLoopRun& r, const char* fault) {
  return r.report.at("supervisor").at("fault_counts").at(fault).get<int>();
}

// Faults raised from the first section change on (the scenarios' first is at 4.0 s): the law's
// start-up from a closed boom is not a section change.
int raised_from_first_switch(const ClosedLoopRun& r, spray::daemon::FaultId fault) {
  int n = 0;
  for (const auto& e : r.events)
    n += e.kind == spray::daemon::SupervisorEvent::Kind::FaultRaised && e.fault == fault && e.t_ns >= 4'000'000'000;
  return n;
}

// The table, nominal rig: 2.8 m/s (5.9 bar, 0.6 bar under the soft limit) is the hard one.
TEST(RigASectionValves, NothingToldNeverOverPressureFromTheFirstSwitch) {
  for (const double t : {0.0, 0.2, 0.5, 1.0}) {
    for (const char* scen : {"config/scenarios/sections.toml", "config/scenarios/sections-2.8.toml"}) {
      const ClosedLoopRun r = run_closed_loop("config/rig-a.toml", scen, "", valves(t));
      EXPECT_EQ(count(r, "over_pressure"), 0) << scen << " T=" << t;
      EXPECT_EQ(count(r, "over_pressure_hard"), 0) << scen << " T=" << t;
      EXPECT_EQ(count(r, "section_mismatch"), 0) << scen << " T=" << t;
      // After learning (the changes at 25.0 and 28.5 s), slow valves: back within ±5 % in 0.5 s
      // (at 2.8 m/s 0.69 s with section_valves.retime = false).
      if (t < 0.5) continue;
      for (const auto& c : r.report.at("control").at("sections")) {
        if (c.at("t_s").get<double>() < 24.9) continue;
        ASSERT_FALSE(c.at("recovery_s").is_null()) << scen << " T=" << t;
        EXPECT_LE(c.at("recovery_s").get<double>(), 0.5) << scen << " T=" << t << " at " << c.at("t_s");
      }
    }
  }
}

// The same at 2.8 m/s on a return valve that is not its model: the robustness corners where a
// plan on the identified valve raised over_pressure (slow and late: the sections closed before
// the valve had opened enough; fast and early: the opening pre-move overshot the ceiling). The
// fast valve's start-up from a closed boom overshoots the soft limit once before any section
// has switched (the law's first move, the same with the compensation off): not counted.
TEST(RigASectionValves, NothingToldNeverOverPressureOnASlowOrFastReturnValve) {
  const std::vector<std::vector<std::string>> corners{
      {"sim.rig_a.delay_up_s=0.125", "sim.rig_a.delay_down_s=0.25", "sim.rig_a.c0_v=3.128",
       "sim.rig_a.c1_v=3.45", "sim.rig_a.k_m_deg_per_vs=1.4535"},
      {"sim.rig_a.delay_up_s=0.075", "sim.rig_a.delay_down_s=0.15", "sim.rig_a.c0_v=2.312",
       "sim.rig_a.c1_v=2.55", "sim.rig_a.k_m_deg_per_vs=1.9665"}};
  for (const double t : {0.0, 0.5}) {
    for (const auto& corner : corners) {
      std::vector<std::string> sets = valves(t);
      sets.insert(sets.end(), corner.begin(), corner.end());
      const ClosedLoopRun r = run_closed_loop("config/rig-a.toml", "config/scenarios/sections-2.8.toml", "", sets);
      using spray::daemon::FaultId;
      for (const FaultId f : {FaultId::OverPressure, FaultId::OverPressureHard, FaultId::SectionMismatch})
        EXPECT_EQ(raised_from_first_switch(r, f), 0) << to_string(f) << " T=" << t << " " << corner.back();
    }
  }
}

// Each switched section's learnt time (command → end position) against the simulated one.
TEST(RigASectionValves, LearntTimesMatchTheSimulatedValves) {
  const ClosedLoopRun r = run_closed_loop("config/rig-a.toml", "config/scenarios/sections.toml", "", valves(0.5));
  const auto& sv = r.report.at("section_valves");
  const auto& sim = sv.at("simulated");
  const double dead = sim.at("dead_time_s").get<double>();
  int checked = 0;
  for (const auto& s : sv.at("sections")) {
    const auto i = static_cast<std::size_t>(s.at("section").get<int>() - 1);
    for (const char* dir : {"open", "close"}) {
      const auto& v = s.at(dir);
      if (v.at("switches").get<int>() < 2) continue;
      const double truth = dead + sim.at(std::string(dir) + "_s").at(i).get<double>();
      const double learnt = v.at("total_s").get<double>();
      EXPECT_NEAR(learnt, truth, std::max(0.1 * truth, 0.02)) << "section " << i + 1 << " " << dir;
      EXPECT_LE(v.at("total_s").get<double>() - v.at("uncertainty_s").get<double>(), truth);
      EXPECT_GE(v.at("total_s").get<double>() + v.at("uncertainty_s").get<double>(), truth);
      ++checked;
    }
  }
  EXPECT_GE(checked, 6);
  EXPECT_GT(sv.at("lead_open_s").get<double>(), 0.0);
  EXPECT_GT(sv.at("lead_close_s").get<double>(), 0.0);
  // The return valve's learnt delay beside the identified one (null: nothing learnt; the followed
  // ramps of 0.5-s valves show no clean onset of it).
  const auto& rd = sv.at("return_delay");
  EXPECT_EQ(rd.at("lower").at("identified_s").get<double>(), 0.2);
  EXPECT_EQ(rd.at("raise").at("identified_s").get<double>(), 0.1);
  for (const char* d : {"lower", "raise"})
    if (rd.at(d).at("samples").get<int>() > 0) {
      const double id = rd.at(d).at("identified_s").get<double>();
      EXPECT_NEAR(rd.at(d).at("learnt_s").get<double>(), id, 0.3 * id) << d;
    }
}

TEST(RigASectionValves, AValveThatWearsIsAWarningNotAFault) {
  const ClosedLoopRun r = run_closed_loop("config/rig-a.toml", "config/scenarios/sections-2.8.toml", "",
                                          valves(0.5, 2.0));
  bool slowed = false;
  for (const auto& s : r.report.at("section_valves").at("sections")) slowed |= s.at("slowed").get<bool>();
  EXPECT_TRUE(slowed);
  EXPECT_EQ(count(r, "over_pressure"), 0);
  EXPECT_EQ(count(r, "over_pressure_hard"), 0);
  EXPECT_EQ(count(r, "section_mismatch"), 0);
}

}  // namespace
