#include "spray/task/task_core.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

using namespace spray;

namespace {
// A 100 m x 30 m field (x east), driven east along y = 15 at 2.8 m/s, fixes at 10 Hz.
struct Rig {
  field::FieldMap map{{field::Polygon{{{0, 0}, {100, 0}, {100, 30}, {0, 30}}, {}}}, {}, 150.0};
  field::BoomFootprint boom{field::BoomGeometry{{1.5, 1.5, 1.5, 1.5}, 1.0, 0.0}};
  task::TaskConfig config() {
    task::TaskConfig c;
    c.gnss.required = gnss::FixQuality::kRtkFixed;
    c.gnss.hold_distance_m = 2.0;
    c.leads.section_open_s = c.leads.section_close_s = 0.3;
    c.leads.rate_s = 0.5;
    return c;
  }
};

gnss::GnssFix fix(bool ok) {
  gnss::GnssFix f;
  f.mode = ok ? gnss::FixMode::k3d : gnss::FixMode::kNoFix;
  f.quality = ok ? gnss::FixQuality::kRtkFixed : gnss::FixQuality::kNone;
  f.lat_deg = 52;
  f.lon_deg = 5;
  f.speed_mps = 2.8;
  f.track_deg = 90;
  f.eph_m = 0.02;
  return f;
}

// Drives from x0 for n fixes; telemetry at 100 Hz reports the valves' state (ideal valves: a
// plain command switches them when sent, a time-tagged one at its T, as the daemon does);
// returns every command sent, with the time it was sent.
struct Drive {
  explicit Drive(task::TaskCore& c) : core(c) {}
  task::TaskCore& core;
  double t = 1000.0, x = -10.0;
  uint64_t valves = 0;
  std::vector<task::TaskCommand> sent;
  std::vector<double> sent_at;
  std::vector<std::pair<double, uint64_t>> at_t;  // time-tagged masks not yet due
  bool was_open = false;
  double closed_at_m = -1.0;  // odometer when the valves last all shut
  void run(int n, bool ok = true) {
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < 10; ++k) {
        t += 0.01;
        x += 2.8 * 0.01;
        while (!at_t.empty() && at_t.front().first <= t + 1e-9) {
          valves = at_t.front().second;
          at_t.erase(at_t.begin());
        }
        if (valves == 0 && was_open) closed_at_m = core.snapshot().odometer_m;
        was_open = valves != 0;
        core.on_telemetry(t, 2.8, valves, 150.0);
        for (const auto& c : core.due(t)) {
          sent.push_back(c);
          sent_at.push_back(t);
          if (c.kind != task::TaskCommand::Kind::Sections) continue;
          if (c.timed && c.at_t_s > t)
            at_t.emplace_back(c.at_t_s, c.mask);  // in the order of T (sent in that order)
          else
            valves = c.mask;
        }
      }
      core.on_fix(t, fix(ok), {x, 15.0}, std::numbers::pi / 2);
    }
  }
};
}  // namespace

TEST(TaskCore, OpensInsideAndClosesAtTheFarEdgeAheadByTheLead) {
  Rig r;
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, r.config());
  Drive d(core);
  d.run(20);  // x = -4.4: not in yet
  EXPECT_EQ(d.valves, 0u);
  d.run(40);  // x = 6.8: the boom (1 m behind) is in
  EXPECT_EQ(d.valves, 0b1111u);
  ASSERT_FALSE(d.sent.empty());
  // Sent the lead ahead of T: never after T.
  for (const auto& c : d.sent) EXPECT_LE(c.send_t_s, c.at_t_s + 1e-9);
  d.run(400);  // past x = 100
  EXPECT_EQ(d.valves, 0u);
  EXPECT_GT(core.snapshot().area_done_m2, 0.9 * 100 * 6);
  EXPECT_GT(core.snapshot().volume_l, 0.0);
}

TEST(TaskCore, LostFixHoldsThenClosesWithinTheHoldDistance) {
  Rig r;
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, r.config());
  Drive d(core);
  d.run(100);  // x = 18: spraying
  ASSERT_EQ(d.valves, 0b1111u);
  d.run(1, false);
  const double lost_at = core.snapshot().odometer_m;  // the first fix without a position
  EXPECT_EQ(core.snapshot().gnss_state, gnss::GnssState::kHolding);
  EXPECT_EQ(d.valves, 0b1111u);  // holding: unchanged
  while (d.valves != 0 && core.snapshot().odometer_m - lost_at < 10.0) d.run(1, false);
  EXPECT_EQ(d.valves, 0u);
  // Sent a close-lead + two allowances' travel before the hold distance is used up, for T an
  // allowance before it: the valves are shut 0.14 m (0.05 s at 2.8 m/s) inside the hold (at the
  // close's T; within one 10 ms step and the fix's).
  EXPECT_LE(d.closed_at_m - lost_at, 2.0 - 0.14 + 0.03);
  EXPECT_GE(d.closed_at_m - lost_at, 2.0 - 0.14 - 0.06);
  d.run(10, true);  // restored (3 good fixes) and the planner reopens over uncovered ground
  EXPECT_FALSE(core.snapshot().gnss_state == gnss::GnssState::kHolding);
  EXPECT_EQ(d.valves, 0b1111u);
  EXPECT_EQ(core.snapshot().gnss_faults, 1u);
}

TEST(TaskCore, SectionSwitchedOffByHandStaysOff) {
  Rig r;
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, r.config());
  Drive d(core);
  EXPECT_FALSE(core.snapshot().shown_manual());
  core.on_operator_sections(0b1011);  // the operator switched section 3 off
  d.run(100);
  EXPECT_EQ(d.valves, 0b1011u);
  EXPECT_EQ(core.snapshot().operator_off, 0b0100u);
  EXPECT_TRUE(core.snapshot().shown_manual());  // the dashboard shows MANUAL
  core.on_operator_master(false);  // master off by hand: nothing opens
  d.run(30);
  EXPECT_EQ(d.valves, 0u);
  core.on_operator_master(true);
  core.on_operator_sections(0b1111);
  d.run(30);
  EXPECT_EQ(d.valves, 0b1111u);
  EXPECT_FALSE(core.snapshot().shown_manual());  // every section given back: AUTO
}

TEST(TaskCore, ManualModeSendsNoSectionCommands) {
  Rig r;
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, r.config());
  core.set_mode(field::SectionMode::Manual);
  Drive d(core);
  d.run(100);
  for (const auto& c : d.sent) EXPECT_NE(c.kind, task::TaskCommand::Kind::Sections);
  EXPECT_EQ(core.snapshot().mode, field::SectionMode::Manual);
}

TEST(TaskCore, RealtimeNsIsTheUnixTimeOfT) {
  // 2026-12-24T23:00:00.25Z, as gpsd gives a fix time (UTC) and CLOCK_REALTIME counts it.
  EXPECT_EQ(task::realtime_ns(1798153200.25), 1798153200'250000000);
  // double seconds of today's epoch keep well under a microsecond.
  EXPECT_NEAR(static_cast<double>(task::realtime_ns(1798153200.123457) - 1798153200'123457000), 0.0, 1000.0);
  EXPECT_EQ(task::realtime_ns(std::nan("")), 0);  // no T: the daemon applies it at once
  EXPECT_EQ(task::realtime_ns(-1.0), 0);
  EXPECT_DOUBLE_EQ(task::release_time_s(100.0, 0.41, 0.05), 99.54);
}

TEST(TaskCore, TimedCommandsGoOutTheDaemonsLeadPlusTheAllowanceBeforeT) {
  Rig r;
  auto cfg = r.config();
  cfg.dds_allowance_s = 0.05;
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, cfg);
  core.set_leads(0.41, 0.41, 0.6);  // the daemon's Status
  Drive d(core);
  d.run(500);  // across the field: in, rate, out
  int sections = 0, rates = 0;
  for (std::size_t k = 0; k < d.sent.size(); ++k) {
    const auto& c = d.sent[k];
    EXPECT_TRUE(c.timed);
    const bool s = c.kind == task::TaskCommand::Kind::Sections;
    (s ? sections : rates) += 1;
    const double lead = s ? 0.41 : 0.6;
    EXPECT_NEAR(c.send_t_s, c.at_t_s - lead - 0.05, 1e-9);
    // Sent on the first step at or after the release: the daemon has its lead + the allowance.
    EXPECT_GE(c.at_t_s - d.sent_at[k], lead + 0.05 - 0.01 - 1e-9);
    EXPECT_LE(c.at_t_s - d.sent_at[k], lead + 0.05 + 1e-9);
  }
  EXPECT_GE(sections, 2);  // opens inside, closes at the far edge
  EXPECT_GE(rates, 1);
  EXPECT_EQ(core.snapshot().commands_timed, core.snapshot().commands_sent);
  EXPECT_EQ(d.valves, 0u);
  EXPECT_GT(core.snapshot().area_done_m2, 0.9 * 100 * 6);
}

TEST(TaskCore, ACommandThatWouldArriveLateIsStillSentAtOnceWithItsT) {
  Rig r;
  auto cfg = r.config();
  cfg.gnss_latency_s = 0.6;  // a fix older than the lead: its switches are due before it arrives
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, cfg);
  Drive d(core);
  d.run(100);
  ASSERT_FALSE(d.sent.empty());
  bool late = false;
  for (std::size_t k = 0; k < d.sent.size(); ++k) {
    EXPECT_TRUE(d.sent[k].timed);
    if (d.sent[k].send_t_s < d.sent_at[k] - 0.011) {
      late = true;
      EXPECT_LT(d.sent[k].at_t_s - d.sent_at[k], 0.3 + 0.05);  // less than the daemon needs
    }
  }
  EXPECT_TRUE(late);
  EXPECT_EQ(d.valves, 0b1111u);
}

TEST(TaskCore, PlainFallbackSendsAtTMinusTheLeadWithoutTheAllowance) {
  Rig r;
  auto cfg = r.config();
  cfg.timed = false;
  task::TaskCore core(r.map, r.boom, field::SectionControlParams{}, cfg);
  Drive d(core);
  d.run(500);
  ASSERT_FALSE(d.sent.empty());
  for (const auto& c : d.sent) {
    EXPECT_FALSE(c.timed);
    EXPECT_NEAR(c.at_t_s - c.send_t_s, c.kind == task::TaskCommand::Kind::Sections ? 0.3 : 0.5, 1e-9);
  }
  EXPECT_EQ(core.snapshot().commands_timed, 0u);
  EXPECT_EQ(d.valves, 0u);
}
