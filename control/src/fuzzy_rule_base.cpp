#include "spray/control/fuzzy_rule_base.hpp"

#include <fl/Headers.h>

#include <cmath>
#include <stdexcept>

namespace spray::control {
namespace {

constexpr MembershipFunction tri(double a, double b, double c) {
  return {MembershipShape::kTriangle, {a, b, c, 0.0}};
}
constexpr MembershipFunction trap(double a, double b, double c, double d) {
  return {MembershipShape::kTrapezoid, {a, b, c, d}};
}

// 001 eq. 4. The copy repeats the PS/PM lines (PS, PM, PM all "(2; 4; 7)"): the positive side is
// restored as the mirror image of the negative one (the sets are symmetric, seeds/README.md).
constexpr FuzzyVariableSpec kError{
    "E", -41.0, 41.0,
    {trap(-42, -42, -10, -7), tri(-10, -7, -4), tri(-7, -4, -2), tri(-4, 0, 4), tri(2, 4, 7),
     tri(4, 7, 10), trap(7, 10, 42, 42)}};

// 001 eq. 5, complete in the copy.
constexpr FuzzyVariableSpec kErrorChange{
    "EC", -150.0, 150.0,
    {trap(-150, -150, -11, -7), tri(-11, -7, -3), tri(-5, -3, -1), tri(-3, 0, 3), tri(1, 3, 5),
     tri(3, 7, 11), trap(7, 11, 150, 150)}};

// 001 eq. 6 lost rows (NM and NS print as ZO's "(−0,33; 0; 0,33)", ZO and PS are garbled): the
// seven evenly spaced triangles are restored from NB, PM, PB by symmetry.
constexpr std::array<MembershipFunction, 7> kOutputTerms{
    tri(-2, -1, -0.66), tri(-1, -0.66, -0.33), tri(-0.66, -0.33, 0), tri(-0.33, 0, 0.33),
    tri(0, 0.33, 0.66), tri(0.33, 0.66, 1), tri(0.66, 1, 2)};
constexpr std::array<FuzzyVariableSpec, 3> kOutputs{
    FuzzyVariableSpec{"dKc", -1.0, 1.0, kOutputTerms},
    FuzzyVariableSpec{"dTi", -1.0, 1.0, kOutputTerms},
    FuzzyVariableSpec{"dTd", -1.0, 1.0, kOutputTerms}};

enum T : std::uint8_t { NB, NM, NS, ZO, PS, PM, PB };

// 001 Table 2, in the paper's layout: one block per EC row, lines K_c, T_i, T_d, columns
// E = NB NM NS ZO PS PM PB. Transcribed as printed (the K_c column E = ZO is not monotonic in EC
// in the copy; kept, not "corrected").
constexpr T kTable2[7][3][7] = {
    /* EC = NB */ {{NB, PM, ZO, NB, ZO, NS, PB},   // K_c
                   {ZO, NM, ZO, ZO, ZO, PB, NB},   // T_i
                   {ZO, NM, ZO, ZO, ZO, NM, PB}},  // T_d
    /* EC = NM */ {{PB, PM, ZO, NM, ZO, NS, PB},
                   {NB, NM, ZO, ZO, ZO, PB, NB},
                   {PB, NM, ZO, ZO, ZO, NM, PB}},
    /* EC = NS */ {{PB, PM, ZO, PB, ZO, NS, PB},
                   {NB, NM, ZO, ZO, ZO, PB, NB},
                   {PB, NM, ZO, ZO, ZO, NM, PB}},
    /* EC = ZO */ {{PB, PM, ZO, PM, ZO, NS, PB},
                   {NB, NM, ZO, ZO, ZO, PB, NB},
                   {PB, NM, ZO, ZO, ZO, NM, PB}},
    /* EC = PS */ {{PB, PM, ZO, PB, ZO, NS, PB},
                   {NB, NM, ZO, ZO, ZO, PB, NB},
                   {PB, NM, ZO, ZO, ZO, NM, PB}},
    /* EC = PM */ {{PB, PM, ZO, NM, ZO, NS, PB},
                   {NB, NM, ZO, ZO, ZO, PB, NB},
                   {PB, NM, ZO, ZO, ZO, NM, PB}},
    /* EC = PB */ {{PB, PM, ZO, NB, ZO, NS, PB},
                   {NB, NM, ZO, ZO, ZO, PB, NB},
                   {PB, NM, ZO, ZO, ZO, NM, PB}},
};

fl::Term* make_term(const char* name, const MembershipFunction& mf) {
  const auto& v = mf.vertex;
  if (mf.shape == MembershipShape::kTriangle) return new fl::Triangle(name, v[0], v[1], v[2]);
  return new fl::Trapezoid(name, v[0], v[1], v[2], v[3]);
}

template <class Variable>
void add_terms(Variable* var, const FuzzyVariableSpec& spec) {
  var->setName(spec.name);
  var->setRange(spec.min, spec.max);
  var->setLockValueInRange(false);
  for (std::size_t i = 0; i < spec.terms.size(); ++i) var->addTerm(make_term(kFuzzyTermNames[i], spec.terms[i]));
}

}  // namespace

const FuzzyVariableSpec& fuzzy_error_variable() { return kError; }
const FuzzyVariableSpec& fuzzy_error_change_variable() { return kErrorChange; }
const FuzzyVariableSpec& fuzzy_output_variable(std::size_t index) {
  if (index >= kOutputs.size()) throw std::out_of_range("fuzzy_output_variable: index must be 0..2");
  return kOutputs[index];
}

FuzzyConsequent fuzzy_rule(FuzzyTerm e, FuzzyTerm ec) noexcept {
  const auto i = static_cast<std::size_t>(ec), j = static_cast<std::size_t>(e);
  return {static_cast<FuzzyTerm>(kTable2[i][0][j]), static_cast<FuzzyTerm>(kTable2[i][1][j]),
          static_cast<FuzzyTerm>(kTable2[i][2][j])};
}

std::vector<std::string> fuzzy_rules_fll() {
  std::vector<std::string> rules;
  rules.reserve(49);
  for (std::size_t ec = 0; ec < 7; ++ec) {
    for (std::size_t e = 0; e < 7; ++e) {
      rules.push_back(std::string("if E is ") + kFuzzyTermNames[e] + " and EC is " + kFuzzyTermNames[ec] +
                      " then dKc is " + kFuzzyTermNames[kTable2[ec][0][e]] + " and dTi is " +
                      kFuzzyTermNames[kTable2[ec][1][e]] + " and dTd is " +
                      kFuzzyTermNames[kTable2[ec][2][e]]);
    }
  }
  return rules;
}

std::unique_ptr<fl::Engine> build_fuzzy_pid_engine(int centroid_resolution) {
  if (centroid_resolution < 10)
    throw std::invalid_argument("fuzzy surface centroid_resolution must be >= 10");
  auto engine = std::make_unique<fl::Engine>();
  engine->setName("felizardo_fuzzy_pid");
  for (const auto* spec : {&kError, &kErrorChange}) {
    auto* in = new fl::InputVariable;  // ownership passes to the engine
    add_terms(in, *spec);
    engine->addInputVariable(in);
  }
  for (const auto& spec : kOutputs) {
    auto* out = new fl::OutputVariable;
    add_terms(out, spec);
    out->setAggregation(new fl::Maximum);                     // 001: maximum aggregation
    out->setDefuzzifier(new fl::Centroid(centroid_resolution));  // 001: centre of area (CoA)
    out->setDefaultValue(0.0);
    out->setLockPreviousValue(false);
    engine->addOutputVariable(out);
  }
  auto* rules = new fl::RuleBlock("table2");
  rules->setConjunction(new fl::Minimum);  // 001: AND (Minimum)
  rules->setDisjunction(new fl::Maximum);
  rules->setImplication(new fl::Minimum);  // Mamdani
  rules->setActivation(new fl::General);
  for (const auto& text : fuzzy_rules_fll()) rules->addRule(fl::Rule::parse(text, engine.get()));
  engine->addRuleBlock(rules);
  std::string status;
  if (!engine->isReady(&status)) throw std::logic_error("fuzzy PID engine not ready: " + status);
  return engine;
}

FuzzyTuningOutputs evaluate_with_fuzzylite(fl::Engine& engine, double e, double ec) {
  FuzzyTuningOutputs out;
  if (!(e >= kError.min && e <= kError.max) || !(ec >= kErrorChange.min && ec <= kErrorChange.max))
    return out;
  engine.setInputValue("E", e);
  engine.setInputValue("EC", ec);
  engine.process();
  out.dkc = engine.getOutputValue("dKc");
  out.dti = engine.getOutputValue("dTi");
  out.dtd = engine.getOutputValue("dTd");
  return out;
}

}  // namespace spray::control
