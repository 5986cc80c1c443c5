#include "spray/control/ziegler_nichols.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

using namespace spray::control;

TEST(ZieglerNichols, OpenLoopTable1) {
  const FopdtModel m{2.0, 3.0, 0.5};
  const auto p = ziegler_nichols_open_loop(m, ControllerType::P);
  EXPECT_DOUBLE_EQ(p.kp, 3.0);
  EXPECT_TRUE(std::isinf(p.ti_s));
  const auto pi = ziegler_nichols_open_loop(m, ControllerType::PI);
  EXPECT_DOUBLE_EQ(pi.kp, 2.7);
  EXPECT_DOUBLE_EQ(pi.ti_s, 1.665);
  EXPECT_DOUBLE_EQ(pi.td_s, 0.0);
  const auto pid = ziegler_nichols_open_loop(m, ControllerType::PID);
  EXPECT_DOUBLE_EQ(pid.kp, 3.6);
  EXPECT_DOUBLE_EQ(pid.ti_s, 1.0);
  EXPECT_DOUBLE_EQ(pid.td_s, 0.25);
}

TEST(ZieglerNichols, Table3OfPaper000_RuleVersusDetunedGains) {
  // 000 Table 3: model columns, and the PI gains the authors used after detuning.
  struct Row {
    const char* band;
    FopdtModel model;
    double kp_paper, ti_paper;
  };
  const Row rows[] = {{"open 14-7", {-0.2, 1.1, 0.5}, -3.5, 1.2},
                      {"open 7-6", {-0.06, 0.96, 0.63}, -7.0, 1.0},
                      {"close 14-7", {-0.21, 1.42, 0.68}, -3.3, 1.0},
                      {"close 7-6", {-0.04, 1.1, 0.87}, -8.0, 1.1}};
  std::printf("  band        ZN PI Kp  Ti [s]  | paper Kp  Ti [s] | Kp ratio\n");
  for (const auto& r : rows) {
    const auto zn = ziegler_nichols_open_loop(r.model, ControllerType::PI);
    std::printf("  %-10s  %8.2f  %5.2f  | %8.2f  %5.2f  | %5.2f\n", r.band, zn.kp, zn.ti_s, r.kp_paper, r.ti_paper,
                r.kp_paper / zn.kp);
    EXPECT_NEAR(zn.kp, 0.9 * r.model.tau_s / (r.model.k * r.model.delay_s), 1e-12);
    EXPECT_LT(zn.kp, 0.0) << "negative plant gain gives a negative Kp (%/bar)";
    // The paper detuned toward overdamped responses: same sign, about a third of the ZN gain,
    // and a shorter Ti than 3.33·t_r. Both tunings are shown above.
    const double ratio = r.kp_paper / zn.kp;
    EXPECT_GT(ratio, 0.25) << r.band;
    EXPECT_LT(ratio, 0.40) << r.band;
    EXPECT_LT(r.ti_paper, zn.ti_s) << r.band;
  }
  // First row worked by hand: 0.9/(−0.2)·1.1/0.5 = −9.9 %/bar, Ti = 3.33·0.5 = 1.665 s.
  const auto first = ziegler_nichols_open_loop(rows[0].model, ControllerType::PI);
  EXPECT_NEAR(first.kp, -9.9, 1e-12);
  EXPECT_NEAR(first.ti_s, 1.665, 1e-12);
}

TEST(ZieglerNichols, ClosedLoopRulesOf001) {
  // 001 §3.2: Kcr = 20, Tcr = 3.2 s.
  const auto pid = ziegler_nichols_closed_loop(20.0, 3.2, ControllerType::PID);
  EXPECT_DOUBLE_EQ(pid.kp, 12.0);
  EXPECT_DOUBLE_EQ(pid.ti_s, 1.6);
  EXPECT_DOUBLE_EQ(pid.td_s, 0.4);
  // The bench-tuned values the paper ends with: Kc = 24, Ti = 0.044 min, Td = 0.0067 min.
  // Td stayed at the rule's Tcr/8; Kc was doubled and Ti lengthened by hand.
  EXPECT_NEAR(0.0067 * 60.0, pid.td_s, 0.01);
  EXPECT_NEAR(24.0 / pid.kp, 2.0, 1e-12);
  EXPECT_GT(0.044 * 60.0, pid.ti_s);
  const auto pi = ziegler_nichols_closed_loop(20.0, 3.2, ControllerType::PI);
  EXPECT_DOUBLE_EQ(pi.kp, 9.0);
  EXPECT_NEAR(pi.ti_s, 3.2 / 1.2, 1e-12);
  EXPECT_DOUBLE_EQ(ziegler_nichols_closed_loop(20.0, 3.2, ControllerType::P).kp, 10.0);
}

TEST(ZieglerNichols, InvalidInputsThrow) {
  EXPECT_THROW(ziegler_nichols_open_loop({0.0, 1.0, 1.0}, ControllerType::PI), std::invalid_argument);
  EXPECT_THROW(ziegler_nichols_open_loop({1.0, 1.0, 0.0}, ControllerType::PI), std::invalid_argument);
  EXPECT_THROW(ziegler_nichols_open_loop({1.0, std::nan(""), 1.0}, ControllerType::PI), std::invalid_argument);
  EXPECT_THROW(ziegler_nichols_closed_loop(20.0, 0.0, ControllerType::PID), std::invalid_argument);
}
