#pragma once
// Precomputed control surfaces of the 001 fuzzy tuner: the fuzzylite engine (fuzzy_rule_base)
// is evaluated once on a grid at configuration time; the loop reads the three outputs by
// bilinear interpolation — no fuzzylite, no allocation, noexcept.
#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include "spray/control/fuzzy_rule_base.hpp"

namespace spray::control {

struct FuzzySurfaceConfig {
  std::size_t n_e = 201;   // grid nodes along E (0.1 spacing over ±10: every breakpoint is a node)
  std::size_t n_ec = 221;  // grid nodes along EC (0.1 spacing over ±11: every breakpoint is a node)
  // Grid span; NaN = the span where any membership changes (E: NB's c … PB's b = ±10,
  // EC: ±11). Outside it, inside the universe, every membership is saturated (NB/PB plateaus),
  // so the surface is constant along that axis and clamping onto the grid edge is exact.
  double e_lo = std::numeric_limits<double>::quiet_NaN();
  double e_hi = std::numeric_limits<double>::quiet_NaN();
  double ec_lo = std::numeric_limits<double>::quiet_NaN();
  double ec_hi = std::numeric_limits<double>::quiet_NaN();
  int centroid_resolution = 500;  // fuzzylite centroid integration points on (−1, 1)
};

class FuzzySurface {
 public:
  // Configuration time: builds the fuzzylite engine and fills the grid. Throws
  // std::invalid_argument (naming the parameter) for fewer than 2 nodes per axis or a span that
  // leaves the universe or does not cover the span where memberships change.
  explicit FuzzySurface(const FuzzySurfaceConfig& config = {});

  // Run time: bilinear interpolation; all zeros when E or EC lies outside its universe (001), or
  // is NaN.
  FuzzyTuningOutputs evaluate(double e, double ec) const noexcept;

  std::size_t n_e() const noexcept { return n_e_; }
  std::size_t n_ec() const noexcept { return n_ec_; }
  double node_e(std::size_t i) const noexcept { return e_lo_ + static_cast<double>(i) * de_; }
  double node_ec(std::size_t j) const noexcept { return ec_lo_ + static_cast<double>(j) * dec_; }
  const FuzzySurfaceConfig& config() const noexcept { return config_; }

 private:
  const std::array<double, 3>& node(std::size_t i, std::size_t j) const noexcept {
    return grid_[i * n_ec_ + j];
  }

  FuzzySurfaceConfig config_;
  std::size_t n_e_, n_ec_;
  double e_lo_, e_hi_, de_, ec_lo_, ec_hi_, dec_;
  double e_min_, e_max_, ec_min_, ec_max_;  // universes
  std::vector<std::array<double, 3>> grid_;  // [i*n_ec + j] = {dKc, dTi, dTd}
};

}  // namespace spray::control
