#pragma once
// The fuzzy tuner of paper 001 §3.1 as data: membership functions (eqs. 4–6), rule base
// (Table 2), and a builder of the equivalent fuzzylite engine (configuration time only).
// Consumers of the loop never see fuzzylite: they use FuzzySurface (fuzzy_surface.hpp).
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace fl {
class Engine;  // fuzzylite; include <fl/Headers.h> where the engine is used or destroyed
}

namespace spray::control {

enum class FuzzyTerm : std::uint8_t { NB, NM, NS, ZO, PS, PM, PB };
inline constexpr std::array<const char*, 7> kFuzzyTermNames = {"NB", "NM", "NS", "ZO",
                                                              "PS", "PM", "PB"};

enum class MembershipShape : std::uint8_t { kTriangle, kTrapezoid };
struct MembershipFunction {
  MembershipShape shape;
  std::array<double, 4> vertex;  // triangle: a, b, c (vertex[3] unused); trapezoid: a, b, c, d
};

struct FuzzyVariableSpec {
  const char* name;
  double min, max;                          // universe of discourse (001 Table 1)
  std::array<MembershipFunction, 7> terms;  // in FuzzyTerm order NB … PB
};

const FuzzyVariableSpec& fuzzy_error_variable();         // E, 001 eq. 4
const FuzzyVariableSpec& fuzzy_error_change_variable();  // EC, 001 eq. 5
// dKc, dTi, dTd (index 0, 1, 2), 001 eq. 6 (the same seven sets for all three).
const FuzzyVariableSpec& fuzzy_output_variable(std::size_t index);

struct FuzzyConsequent {
  FuzzyTerm dkc, dti, dtd;
};
// 001 Table 2: consequent for E term (column) and EC term (row).
FuzzyConsequent fuzzy_rule(FuzzyTerm e, FuzzyTerm ec) noexcept;
// The 49 rules in fuzzylite's language, e.g.
// "if E is NB and EC is NB then dKc is NB and dTi is ZO and dTd is ZO".
std::vector<std::string> fuzzy_rules_fll();

struct FuzzyTuningOutputs {
  double dkc = 0.0, dti = 0.0, dtd = 0.0;  // each on (−1, 1)
};

// Mamdani engine exactly as 001 §3.1: AND = Minimum, min implication, Maximum aggregation,
// centroid (centre of area) on (−1, 1) with the given resolution. Throws std::invalid_argument
// for resolution < 10 and std::logic_error if fuzzylite reports the engine not ready.
std::unique_ptr<fl::Engine> build_fuzzy_pid_engine(int centroid_resolution = 1000);

// Reference evaluation with fuzzylite (configuration time, allocates): outputs are 0 when E or EC
// lies outside its universe (001: "outputs only valid if inputs within their universes").
FuzzyTuningOutputs evaluate_with_fuzzylite(fl::Engine& engine, double e, double ec);

}  // namespace spray::control
