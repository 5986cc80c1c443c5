#include "spray/control/fuzzy_rule_base.hpp"

#include <fl/Headers.h>
#include <gtest/gtest.h>

#include <cmath>

using namespace spray::control;

namespace {
double peak(const MembershipFunction& mf) { return mf.vertex[1]; }  // triangle apex
// Mirror of a set about 0, for the symmetry checks.
bool mirrors(const MembershipFunction& neg, const MembershipFunction& pos) {
  if (neg.shape != pos.shape) return false;
  const int n = neg.shape == MembershipShape::kTriangle ? 3 : 4;
  for (int k = 0; k < n; ++k) {
    if (std::fabs(neg.vertex[static_cast<std::size_t>(k)] + pos.vertex[static_cast<std::size_t>(n - 1 - k)]) > 1e-12)
      return false;
  }
  return true;
}
}  // namespace

TEST(FuzzyRuleBase, VariablesMatchPaperTable1) {
  EXPECT_DOUBLE_EQ(fuzzy_error_variable().min, -41.0);
  EXPECT_DOUBLE_EQ(fuzzy_error_variable().max, 41.0);
  EXPECT_DOUBLE_EQ(fuzzy_error_change_variable().min, -150.0);
  EXPECT_DOUBLE_EQ(fuzzy_error_change_variable().max, 150.0);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(fuzzy_output_variable(i).min, -1.0);
    EXPECT_DOUBLE_EQ(fuzzy_output_variable(i).max, 1.0);
  }
  EXPECT_STREQ(fuzzy_output_variable(0).name, "dKc");
  EXPECT_THROW(fuzzy_output_variable(3), std::out_of_range);
}

TEST(FuzzyRuleBase, NegativeSideTranscribedFromEquations) {
  const auto& e = fuzzy_error_variable().terms;
  EXPECT_EQ(e[0].shape, MembershipShape::kTrapezoid);
  EXPECT_EQ(e[0].vertex, (std::array<double, 4>{-42, -42, -10, -7}));
  EXPECT_DOUBLE_EQ(e[1].vertex[0], -10);
  EXPECT_DOUBLE_EQ(e[2].vertex[2], -2);
  const auto& ec = fuzzy_error_change_variable().terms;
  EXPECT_EQ(ec[0].vertex, (std::array<double, 4>{-150, -150, -11, -7}));
  EXPECT_DOUBLE_EQ(ec[2].vertex[0], -5);
  EXPECT_DOUBLE_EQ(peak(ec[5]), 7);
}

TEST(FuzzyRuleBase, SetsAreSymmetric) {
  for (const auto* v : {&fuzzy_error_variable(), &fuzzy_error_change_variable(), &fuzzy_output_variable(1)}) {
    for (std::size_t k = 0; k < 7; ++k) EXPECT_TRUE(mirrors(v->terms[k], v->terms[6 - k])) << v->name << " " << k;
  }
}

TEST(FuzzyRuleBase, Table2SpotChecks) {
  using enum FuzzyTerm;
  // Row EC = NB, column E = NB: K_c NB, T_i ZO, T_d ZO.
  auto r = fuzzy_rule(NB, NB);
  EXPECT_EQ(r.dkc, NB);
  EXPECT_EQ(r.dti, ZO);
  EXPECT_EQ(r.dtd, ZO);
  // Column E = ZO of K_c down the EC rows: NB NM PB PM PB NM NB (as printed).
  const FuzzyTerm kc_zo[7] = {NB, NM, PB, PM, PB, NM, NB};
  for (int ec = 0; ec < 7; ++ec) EXPECT_EQ(fuzzy_rule(ZO, static_cast<FuzzyTerm>(ec)).dkc, kc_zo[ec]);
  r = fuzzy_rule(PM, PS);
  EXPECT_EQ(r.dkc, NS);
  EXPECT_EQ(r.dti, PB);
  EXPECT_EQ(r.dtd, NM);
  r = fuzzy_rule(NB, PB);
  EXPECT_EQ(r.dkc, PB);
  EXPECT_EQ(r.dti, NB);
  EXPECT_EQ(r.dtd, PB);
  EXPECT_EQ(fuzzy_rule(PB, ZO).dti, NB);
}

TEST(FuzzyRuleBase, RulesInFuzzyliteLanguage) {
  const auto rules = fuzzy_rules_fll();
  ASSERT_EQ(rules.size(), 49u);
  EXPECT_EQ(rules.front(), "if E is NB and EC is NB then dKc is NB and dTi is ZO and dTd is ZO");
  EXPECT_EQ(rules.back(), "if E is PB and EC is PB then dKc is PB and dTi is NB and dTd is PB");
}

TEST(FuzzyRuleBase, EngineEvaluatesSingleRuleRegions) {
  auto engine = build_fuzzy_pid_engine(2000);
  ASSERT_TRUE(engine->isReady());
  EXPECT_EQ(engine->getRuleBlock(0)->numberOfRules(), 49u);
  // E = 0, EC = 0: only (ZO, ZO) fires, K_c PM = tri(0.33, 0.66, 1) → centroid 0.6633.
  auto o = evaluate_with_fuzzylite(*engine, 0.0, 0.0);
  EXPECT_NEAR(o.dkc, (0.33 + 0.66 + 1.0) / 3.0, 1e-3);
  EXPECT_NEAR(o.dti, 0.0, 1e-9);
  EXPECT_NEAR(o.dtd, 0.0, 1e-9);
  // E and EC on their NB plateaus: (NB, NB) only; K_c NB clipped to [−1, −0.66] → −1 + 0.34/3.
  o = evaluate_with_fuzzylite(*engine, -20.0, -50.0);
  EXPECT_NEAR(o.dkc, -1.0 + 0.34 / 3.0, 1e-3);
  EXPECT_NEAR(o.dti, 0.0, 1e-9);
  // Outside a universe: all zero (001 §3.1).
  o = evaluate_with_fuzzylite(*engine, 41.5, 0.0);
  EXPECT_EQ(o.dkc, 0.0);
  o = evaluate_with_fuzzylite(*engine, 0.0, -151.0);
  EXPECT_EQ(o.dtd, 0.0);
  EXPECT_THROW(build_fuzzy_pid_engine(5), std::invalid_argument);
}
