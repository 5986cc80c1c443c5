#include "spray/tune/rig_b_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "spray/control/ziegler_nichols.hpp"
#include "spray/tune/signal_analysis.hpp"

namespace spray::tune {

ReactionStep analyze_reaction_step(const Segment& step, const RigBAnalysisParams& p) {
  if (step.rec.size() < 100) throw std::invalid_argument("reaction step: record too short");
  // Zero-phase: the pump ripple goes, the crossing times stay where they are.
  const std::vector<double> y = zero_phase_filter(step.rec.p_raw_bar, p.filters);
  ReactionStep r;
  r.direction = step.direction;
  r.aperture_from_pct = step.from;
  r.aperture_to_pct = step.to;
  try {
    r.fit = control::identify_fopdt(step.rec.t_s, step.rec.command, y, p.fopdt);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("reaction step {:.0f} -> {:.0f} %: {}", step.from, step.to, e.what()));
  }
  r.p_from_bar = r.fit.y_initial;
  r.p_to_bar = r.fit.y_final;
  // 000 Table 2's "—": a change lost in the pump noise gives no model.
  const RestStats rest = rest_stats(step.rec.t_s, y, step.rec.t_s.front(), step.t_cmd_s);
  const double change = std::fabs(r.p_to_bar - r.p_from_bar);
  if (change < std::max(p.min_change_bar, 5.0 * rest.sigma))
    throw std::invalid_argument(fmt::format("reaction step {:.0f} -> {:.0f} %: the pressure changed by {:.3f} bar only "
                                            "(noise sigma {:.3f} bar): no model (000 Table 2 '-')",
                                            step.from, step.to, change, rest.sigma));
  r.pi = table1_pi(r.fit.model, p.detune);
  return r;
}

control::PidGains table1_pi(const control::FopdtModel& m, double detune) {
  control::PidGains g = control::ziegler_nichols_open_loop(m, control::ControllerType::PI);  // 000 Table 1
  g.kp *= detune;
  return g;
}

control::FopdtModel mean_model(std::span<const ReactionStep> steps, int direction) {
  control::FopdtModel m{0.0, 0.0, 0.0};
  int n = 0;
  for (const auto& s : steps)
    if (direction == 0 || s.direction == direction) {
      m.k += s.fit.model.k;
      m.tau_s += s.fit.model.tau_s;
      m.delay_s += s.fit.model.delay_s;
      ++n;
    }
  if (n == 0) throw std::invalid_argument("mean_model: no step in that direction");
  m.k /= n;
  m.tau_s /= n;
  m.delay_s /= n;
  return m;
}

std::vector<BandTuning> tune_bands(std::span<const ReactionStep> steps, int direction,
                                   std::span<const std::pair<double, double>> bands, double detune) {
  if (bands.empty()) throw std::invalid_argument("tune_bands: no bands");
  std::vector<BandTuning> out;
  for (const auto& [from, to] : bands) {
    BandTuning b;
    b.direction = direction;
    b.p_from_bar = from;
    b.p_to_bar = to;
    out.push_back(b);
  }
  const auto distance = [](const std::pair<double, double>& band, double p) {
    const double lo = std::min(band.first, band.second), hi = std::max(band.first, band.second);
    return p < lo ? lo - p : (p > hi ? p - hi : 0.0);
  };
  std::vector<std::size_t> own;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (steps[i].direction != direction) continue;
    own.push_back(i);
    std::size_t best = 0;
    for (std::size_t b = 1; b < bands.size(); ++b)
      if (distance(bands[b], steps[i].p_mid_bar()) < distance(bands[best], steps[i].p_mid_bar())) best = b;
    out[best].steps.push_back(i);
  }
  if (own.empty()) throw std::invalid_argument("tune_bands: no step in that direction");
  for (std::size_t b = 0; b < out.size(); ++b) {
    std::vector<ReactionStep> mine;
    if (out[b].steps.empty()) {
      // Nearest step (by mid pressure to the band's centre) lends its model.
      const double centre = 0.5 * (bands[b].first + bands[b].second);
      std::size_t near = own.front();
      for (std::size_t i : own)
        if (std::fabs(steps[i].p_mid_bar() - centre) < std::fabs(steps[near].p_mid_bar() - centre)) near = i;
      out[b].steps.push_back(near);
      out[b].borrowed = true;
    }
    for (std::size_t i : out[b].steps) mine.push_back(steps[i]);
    out[b].model = mean_model(mine, direction);
    out[b].pi = table1_pi(out[b].model, detune);
  }
  return out;
}

}  // namespace spray::tune
