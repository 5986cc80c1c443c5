#include "spray/field/section_planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

using namespace spray::field;

namespace {
Polygon rect(double x0, double y0, double x1, double y1) { return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, {}}; }

struct Drive {
  std::vector<TimedSections> sections;
  std::vector<TimedRate> rates;
};
// Drive north along x = x0 from y = y0 at v, fixes every 0.1 s, painting the planned mask as
// the actual state (ideal valves) at each fix.
Drive drive(SectionPlanner& planner, const BoomFootprint& boom, CoverageMap& cov, double x0, double y0,
            double v, double duration, const Leads& leads, OperatorInput op = {}) {
  Drive d;
  Vec2 prev{x0, y0};
  SectionMask actual = 0;
  std::size_t applied = 0;
  for (int k = 0; k * 0.1 <= duration; ++k) {
    const double t = k * 0.1;
    const Vec2 pos{x0, y0 + v * t};
    // Apply commands whose time has come (actual state).
    while (applied < d.sections.size() && d.sections[applied].t_s <= t) actual = d.sections[applied++].mask;
    paint_coverage(cov, boom, prev, 0.0, pos, 0.0, actual);
    prev = pos;
    PlanOutput o = planner.plan({t, pos, 0.0, v}, cov, leads, op);
    d.sections.insert(d.sections.end(), o.sections.begin(), o.sections.end());
    d.rates.insert(d.rates.end(), o.rates.begin(), o.rates.end());
  }
  return d;
}
}  // namespace

TEST(SectionPlanner, SwitchesOnAndOffAtTheBoundaryAtTheLeadIndependentTime) {
  FieldMap map({rect(0, 0, 100, 100)}, {}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 2.0, 0.0});
  for (double lead : {0.2, 0.7}) {
    SectionPlanner planner(map, boom, {});
    CoverageMap cov;
    Leads leads;
    leads.section_open_s = lead;
    leads.section_close_s = lead;
    const Drive d = drive(planner, boom, cov, 50, -10, 2.5, 50, leads);
    ASSERT_EQ(d.sections.size(), 2u) << lead;
    // The boom is 2 m behind the antenna: it reaches y = 0 when the antenna is at y = 2, at t = 4.8 s.
    EXPECT_NEAR(d.sections[0].t_s, 12.0 / 2.5, 0.01 / 2.5) << lead;
    EXPECT_EQ(d.sections[0].mask, 0xFu);
    EXPECT_NEAR(d.sections[1].t_s, 112.0 / 2.5, 0.01 / 2.5) << lead;
    EXPECT_EQ(d.sections[1].mask, 0u);
    // The time of each command is at least the lead after the fix that planned it.
  }
}

TEST(SectionPlanner, CoveredGroundTurnsSectionsOffAndBackOn) {
  FieldMap map({rect(0, 0, 100, 100)}, {}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 0.0, 0.0});  // edges at x = 44, 47, 50, 53, 56
  SectionPlanner planner(map, boom, {});
  CoverageMap cov;
  cov.paint_quad({40, 40}, {50, 40}, {40, 60}, {50, 60});  // covers sections 1 and 2
  Leads leads;
  leads.section_open_s = leads.section_close_s = 0.3;
  const Drive d = drive(planner, boom, cov, 50, -5, 2.0, 60, leads);
  ASSERT_EQ(d.sections.size(), 4u);
  EXPECT_NEAR(d.sections[1].t_s, 45.0 / 2.0, 0.01);
  EXPECT_EQ(d.sections[1].mask, 0xCu);
  EXPECT_NEAR(d.sections[2].t_s, 65.0 / 2.0, 0.06);  // back on once the covered fraction < 0.5
  EXPECT_EQ(d.sections[2].mask, 0xFu);
}

TEST(SectionPlanner, PartlyOutRuleEitherOrBoth) {
  // The field's north edge is oblique: y = 100 + 0.5·(x − 50). A 3 m section at x 47..50 leaves
  // at y = 98.5 (left end) or y = 100 (right end).
  FieldMap map({Polygon{{{0, 0}, {100, 0}, {100, 125}, {0, 75}}, {}}}, {}, 200.0);
  BoomFootprint boom(BoomGeometry{{3}, 0.0, -1.5});
  Leads leads;
  for (auto rule : {PartlyOutRule::EitherEdgeOut, PartlyOutRule::BothEdgesOut}) {
    SectionControlParams p;
    p.partly_out = rule;
    SectionPlanner planner(map, boom, p);
    CoverageMap cov;
    const Drive d = drive(planner, boom, cov, 50, 90, 2.0, 10, leads);
    ASSERT_GE(d.sections.size(), 2u);
    const double y_off = 90 + 2.0 * d.sections[1].t_s;
    EXPECT_NEAR(y_off, rule == PartlyOutRule::EitherEdgeOut ? 98.5 : 100.0, 0.02);
  }
}

TEST(SectionPlanner, OperatorAlwaysWins) {
  FieldMap map({rect(0, 0, 100, 100)}, {}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 0.0, 0.0});
  SectionPlanner planner(map, boom, {});
  CoverageMap cov;
  Leads leads;
  OperatorInput op;
  op.enabled = 0xB;  // section 3 switched off by hand
  Drive d = drive(planner, boom, cov, 50, 10, 2.0, 2, leads, op);
  ASSERT_EQ(d.sections.size(), 1u);
  EXPECT_EQ(d.sections[0].mask, 0xBu);
  op.master_on = false;
  PlanOutput o = planner.plan({3.0, {50, 16}, 0.0, 2.0}, cov, leads, op);
  ASSERT_EQ(o.sections.size(), 1u);
  EXPECT_EQ(o.sections[0].mask, 0u);
  EXPECT_NEAR(o.sections[0].t_s, 3.0, 0.04);  // at once (the line 0.75 cell ahead: 37.5 ms at 2 m/s)
  op.mode = SectionMode::Manual;
  o = planner.plan({3.1, {50, 16.2}, 0.0, 2.0}, cov, leads, op);
  EXPECT_TRUE(o.sections.empty());  // manual: the operator's own commands drive the boom
}

TEST(SectionPlanner, RateChangesAtTheZoneBoundaryAheadByTheRateLead) {
  FieldMap map({rect(0, 0, 100, 100)}, {{rect(0, 50, 100, 100), 150.0, "north"}}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 1.0, 0.0});
  SectionPlanner planner(map, boom, {});
  CoverageMap cov;
  Leads leads;
  leads.rate_s = 1.5;
  const Drive d = drive(planner, boom, cov, 50, 10, 2.0, 25, leads);
  ASSERT_EQ(d.rates.size(), 2u);
  EXPECT_DOUBLE_EQ(d.rates[0].rate_lpha, 200.0);
  EXPECT_DOUBLE_EQ(d.rates[1].rate_lpha, 150.0);
  EXPECT_NEAR(d.rates[1].t_s, (51.0 - 10.0) / 2.0, 0.01);  // the boom reaches y = 50
}

TEST(SectionPlanner, ZeroRateZoneIsExcluded) {
  FieldMap map({rect(0, 0, 100, 100)}, {{rect(0, 30, 100, 40), 0.0, "buffer"}}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3}, 0.0, 0.0});
  SectionPlanner planner(map, boom, {});
  CoverageMap cov;
  const Drive d = drive(planner, boom, cov, 50, 10, 2.0, 20, {});
  ASSERT_EQ(d.sections.size(), 3u);
  EXPECT_NEAR(10 + 2.0 * d.sections[1].t_s, 30.0, 0.02);
  EXPECT_NEAR(10 + 2.0 * d.sections[2].t_s, 40.0, 0.02);
}

TEST(SectionControlParams, Validation) {
  SectionControlParams p;
  p.coverage_threshold = 0.0;
  EXPECT_THROW(validate(p), std::invalid_argument);
}

// The next fix's noise moves a switch just planned by a few cm; undoing it and switching again a
// moment later would send the valves a blip. A fix that really reverses it is still followed.
TEST(SectionPlanner, NoiseThatOnlyMovesTheLastSwitchSendsNoReversal) {
  FieldMap map({rect(0, 0, 100, 100)}, {}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 2.0, 0.0});
  Leads leads;
  leads.section_open_s = leads.section_close_s = 0.5;
  CoverageMap cov;
  // The boom (2 m behind the antenna) reaches y = 0 at T = 4.93 s, late in the first fix's window
  // [4.8, 4.95] s and inside the next one's [4.9, 5.05] s.
  const Fix first{4.3, {50, 2.0 - 2.5 * 0.63}, 0.0, 2.5};
  SectionPlanner planner(map, boom, {});
  const PlanOutput a = planner.plan(first, cov, leads, {});
  ASSERT_EQ(a.sections.size(), 1u);
  EXPECT_NEAR(a.sections[0].t_s, 4.93, 0.005);
  // The next fix 5 cm back: the line comes 0.02 s after the planned switch. No blip.
  const PlanOutput b = planner.plan({4.4, {50, 2.0 - 2.5 * 0.53 - 0.05}, 0.0, 2.5}, cov, leads, {});
  EXPECT_TRUE(b.sections.empty()) << b.sections.size();
  EXPECT_EQ(planner.planned_mask(), 0xFu);
  // The next fix 0.5 m back: the line comes after the reversal distance (0.3 m): closed again.
  SectionPlanner p2(map, boom, {});
  p2.plan(first, cov, leads, {});
  const PlanOutput c = p2.plan({4.4, {50, 2.0 - 2.5 * 0.53 - 0.5}, 0.0, 2.5}, cov, leads, {});
  ASSERT_FALSE(c.sections.empty());
  EXPECT_EQ(c.sections[0].mask, 0u);
  EXPECT_NEAR(c.sections[0].t_s, a.sections[0].t_s, 0.001);
}

// A section running along a covered edge flips with every fix's noise; each flip is a pressure
// step on the whole boom. A closed section reopens no sooner than reopen_min_m after it closed:
// over a 0.5 m covered patch it stays closed 1 m (the demo job's value), not 0.5 m.
TEST(SectionPlanner, ClosedSectionReopensNoSoonerThanReopenMin) {
  FieldMap map({rect(0, 0, 100, 100)}, {}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3, 3, 3}, 0.0, 0.0});  // edges at x = 44, 47, 50, 53, 56
  Leads leads;
  leads.section_open_s = leads.section_close_s = 0.3;
  for (double reopen : {0.0, 1.0}) {
    SectionControlParams p;
    p.reopen_min_m = reopen;
    SectionPlanner planner(map, boom, p);
    CoverageMap cov;
    cov.paint_quad({40, 40}, {50, 40}, {40, 40.5}, {50, 40.5});  // under sections 1 and 2
    const Drive d = drive(planner, boom, cov, 50, -5, 2.0, 60, leads);
    ASSERT_EQ(d.sections.size(), 4u) << reopen;  // on, off over the patch, on, off at the end
    EXPECT_NEAR(d.sections[1].t_s, 45.0 / 2.0, 0.01) << reopen;
    EXPECT_EQ(d.sections[1].mask, 0xCu);
    EXPECT_NEAR(d.sections[2].t_s, (45.0 + std::max(0.5, reopen)) / 2.0, 0.06) << reopen;
    EXPECT_EQ(d.sections[2].mask, 0xFu);
  }
  SectionControlParams p;
  p.reopen_min_m = -1.0;
  EXPECT_THROW(validate(p), std::invalid_argument);
}

// A covered edge that meets the track at a shallow angle θ: the section reopens where the edge
// has uncovered half its width, so a lateral error e moves that point by e·cot θ along the track
// (the field job's 2.8 m/s tail: the north headland edge at 5.6°, cot θ = 10.2). On 10 cm
// coverage cells the edge is a staircase whose treads are cell·cot θ = 1.02 m long, and the
// covered fraction changes a cell at a time: the reopening lands on a tread, within one tread of
// the geometric point, and a lateral shift of 1 cm can move it by a whole tread. A fix's lateral
// noise that crosses such a step moves the switch by a metre; no planner rule on this map avoids it.
TEST(SectionPlanner, GrazingCoveredEdgeReopensOnTheCellStaircase) {
  FieldMap map({rect(0, 0, 100, 100)}, {}, 200.0);
  BoomFootprint boom(BoomGeometry{{3}, 0.0, 0.0});
  Leads leads;
  leads.section_open_s = leads.section_close_s = 0.3;
  const double tan_theta = 3.0 / 30.7, cot = 1.0 / tan_theta;  // the demo's north headland edge
  const double v = 2.8, cell = 0.1, tread = cell * cot;
  std::vector<double> ys;
  for (int mm = 0; mm <= 90; mm += 10) {
    const double dx = mm / 1000.0;
    SectionPlanner planner(map, boom, {});
    CoverageMap cov(cell);
    cov.paint_quad({40, 0}, {50, 0}, {40, 60}, {50 - 60 * tan_theta, 60});  // edge x = 50 − y·tan θ
    const double x0 = 48.5 + dx;  // the section spans x0 ± 1.5: half uncovered at y = (1.5 − dx)·cot θ
    const Drive d = drive(planner, boom, cov, x0, -5, v, 12, leads);
    double y_on = NAN;
    SectionMask before = 0;  // the boom starts closed; it stays closed over the covered part
    for (const TimedSections& s : d.sections) {
      if (s.mask == 1u && before == 0u && std::isnan(y_on)) y_on = -5 + v * s.t_s;
      before = s.mask;
    }
    EXPECT_NEAR(y_on, (1.5 - dx) * cot, tread) << dx;
    ys.push_back(y_on);
  }
  // Two treads over 9 cm of shift, one tread apart, the step between two shifts 1 cm apart.
  std::vector<double> levels = ys;
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end(), [](double a, double b) { return std::abs(a - b) < 0.05; }),
               levels.end());
  ASSERT_EQ(levels.size(), 2u);
  EXPECT_NEAR(levels[1] - levels[0], tread, 0.1);
  int steps = 0;
  for (std::size_t k = 1; k < ys.size(); ++k) steps += std::abs(ys[k] - ys[k - 1]) > 0.05;
  EXPECT_EQ(steps, 1);
}

// Per-section leads differ: a later fix can plan a switch before one an earlier fix planned.
// Each command carries the whole boom's mask, so the earlier-planned, later command must be sent
// again with the new switch in it (same T: it replaces the first), and the new one must not
// carry the later switch early. Here section 2 (lead 0.2 s) leaves a slanted headland 0.06 s
// before section 1 (lead 0.5 s), and is planned two fixes after it.
TEST(SectionPlanner, ASwitchPlannedBeforeAnEarlierPlannedOneIsNotUndoneByItsStaleMask) {
  // North edge y = 100 − 0.05 (x − 50): section 1 (x 47–50) leaves at y = 100, section 2 (x 50–53) at 99.85.
  FieldMap map({{{{0, 0}, {100, 0}, {100, 97.5}, {0, 102.5}}, {}}}, {}, 200.0);
  BoomFootprint boom(BoomGeometry{{3, 3}, 0.0, 0.0});
  SectionPlanner planner(map, boom, {});
  CoverageMap cov;
  Leads leads;
  leads.open_s = {0.5, 0.2};
  leads.close_s = {0.5, 0.2};
  const Drive d = drive(planner, boom, cov, 50, 80, 2.5, 10, leads);
  // What the daemon does with them: a command for the same T replaces the one before, in T order.
  std::vector<TimedSections> timeline;
  for (const TimedSections& c : d.sections) {
    std::erase_if(timeline, [&](const TimedSections& o) { return std::fabs(o.t_s - c.t_s) < 1e-4; });
    timeline.push_back(c);
  }
  std::sort(timeline.begin(), timeline.end(), [](const TimedSections& a, const TimedSections& b) { return a.t_s < b.t_s; });
  ASSERT_EQ(timeline.size(), 4u);  // on (two leads: two T), section 2 off, section 1 off
  EXPECT_EQ(timeline[1].mask, 0x3u);
  EXPECT_NEAR(timeline[2].t_s, 19.85 / 2.5, 0.01 / 2.5);
  EXPECT_EQ(timeline[2].mask, 0x1u) << "section 1 must not close with section 2, 0.06 s early";
  EXPECT_NEAR(timeline[3].t_s, 20.0 / 2.5, 0.01 / 2.5);
  EXPECT_EQ(timeline[3].mask, 0x0u) << "the mask planned first for 8.0 s would reopen section 2";
  EXPECT_EQ(planner.planned_mask(), 0u);
}
