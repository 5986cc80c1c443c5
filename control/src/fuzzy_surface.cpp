#include "spray/control/fuzzy_surface.hpp"

#include <fl/Headers.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::control {
namespace {

struct Span {
  double lo, hi;
};

// Validates a configured span (NaN = default) against a variable's universe and core.
Span resolve_span(double lo, double hi, const FuzzyVariableSpec& v, const char* lo_name,
                  const char* hi_name) {
  // Core: from the NB trapezoid's shoulder c to the PB trapezoid's shoulder b.
  const double core_lo = v.terms.front().vertex[2];
  const double core_hi = v.terms.back().vertex[1];
  if (std::isnan(lo)) lo = core_lo;
  if (std::isnan(hi)) hi = core_hi;
  const auto bad = [](const char* name, const std::string& why) {
    return std::invalid_argument(std::string("fuzzy_surface.") + name + " " + why);
  };
  if (!(lo >= v.min && lo <= core_lo))
    throw bad(lo_name, "must lie in [" + std::to_string(v.min) + ", " + std::to_string(core_lo) + "]");
  if (!(hi <= v.max && hi >= core_hi))
    throw bad(hi_name, "must lie in [" + std::to_string(core_hi) + ", " + std::to_string(v.max) + "]");
  return {lo, hi};
}

}  // namespace

FuzzySurface::FuzzySurface(const FuzzySurfaceConfig& config) : config_(config) {
  if (config.n_e < 2 || config.n_ec < 2 || config.n_e * config.n_ec > 10'000'000)
    throw std::invalid_argument("fuzzy_surface.n_e and n_ec must be >= 2 (and n_e*n_ec <= 1e7)");
  const auto& ve = fuzzy_error_variable();
  const auto& vec = fuzzy_error_change_variable();
  const Span se = resolve_span(config.e_lo, config.e_hi, ve, "e_lo", "e_hi");
  const Span sec = resolve_span(config.ec_lo, config.ec_hi, vec, "ec_lo", "ec_hi");
  n_e_ = config.n_e;
  n_ec_ = config.n_ec;
  e_lo_ = se.lo;
  e_hi_ = se.hi;
  ec_lo_ = sec.lo;
  ec_hi_ = sec.hi;
  de_ = (e_hi_ - e_lo_) / static_cast<double>(n_e_ - 1);
  dec_ = (ec_hi_ - ec_lo_) / static_cast<double>(n_ec_ - 1);
  e_min_ = ve.min;
  e_max_ = ve.max;
  ec_min_ = vec.min;
  ec_max_ = vec.max;

  auto engine = build_fuzzy_pid_engine(config.centroid_resolution);
  grid_.resize(n_e_ * n_ec_);
  for (std::size_t i = 0; i < n_e_; ++i) {
    for (std::size_t j = 0; j < n_ec_; ++j) {
      const auto o = evaluate_with_fuzzylite(*engine, node_e(i), node_ec(j));
      grid_[i * n_ec_ + j] = {o.dkc, o.dti, o.dtd};
    }
  }
}

FuzzyTuningOutputs FuzzySurface::evaluate(double e, double ec) const noexcept {
  FuzzyTuningOutputs out;
  if (!(e >= e_min_ && e <= e_max_) || !(ec >= ec_min_ && ec <= ec_max_)) return out;  // 001
  const double fe = (std::clamp(e, e_lo_, e_hi_) - e_lo_) / de_;
  const double fec = (std::clamp(ec, ec_lo_, ec_hi_) - ec_lo_) / dec_;
  const std::size_t i = std::min(static_cast<std::size_t>(fe), n_e_ - 2);
  const std::size_t j = std::min(static_cast<std::size_t>(fec), n_ec_ - 2);
  const double te = fe - static_cast<double>(i), tec = fec - static_cast<double>(j);
  const auto& a = node(i, j);
  const auto& b = node(i + 1, j);
  const auto& c = node(i, j + 1);
  const auto& d = node(i + 1, j + 1);
  std::array<double, 3> v{};
  for (std::size_t k = 0; k < 3; ++k) {
    v[k] = (1 - te) * ((1 - tec) * a[k] + tec * c[k]) + te * ((1 - tec) * b[k] + tec * d[k]);
  }
  out.dkc = v[0];
  out.dti = v[1];
  out.dtd = v[2];
  return out;
}

}  // namespace spray::control
