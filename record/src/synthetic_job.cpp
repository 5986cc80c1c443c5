#include "spray/record/synthetic_job.hpp"

#include <cmath>

namespace spray::record {

long SyntheticJob::index_at(double t_s) const noexcept {
  return static_cast<long>(std::ceil((t_s - t0_s) * rate_hz - 1e-6));
}

AsAppliedSample SyntheticJob::sample(long k) const noexcept {
  AsAppliedSample s;
  s.t_s = time(k);
  const double r = boom_width_m / 2.0;  // U-turn radius: the next pass lies one boom width over
  const double lap = pass_length_m + M_PI * r;
  const double d = speed_mps * static_cast<double>(k) / rate_hz;
  const long pass = static_cast<long>(std::floor(d / lap));
  const double u = d - static_cast<double>(pass) * lap;
  const bool east = pass % 2 == 0;
  const double y0 = origin_y + static_cast<double>(pass) * boom_width_m;
  if (u < pass_length_m) {
    s.x = east ? origin_x + u : origin_x + pass_length_m - u;
    s.y = y0;
    s.heading_rad = east ? 0.0 : M_PI;
    s.section_open = sections >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << sections) - 1;
  } else {  // turning to the left (east-bound) or right (west-bound) around the next pass's start
    const double a = (u - pass_length_m) / r;
    const double cx = east ? origin_x + pass_length_m : origin_x;
    const double cy = y0 + r;
    s.x = east ? cx + r * std::sin(a) : cx - r * std::sin(a);
    s.y = cy - r * std::cos(a);
    s.heading_rad = east ? a : M_PI - a;
    s.section_open = 0;
  }
  s.speed_mps = speed_mps;
  s.pressure_bar = pressure_bar * (1.0 + 0.05 * std::sin(s.t_s / 7.0));
  s.target_rate_lpha = target_rate_lpha;
  const double since = static_cast<double>(k) / rate_hz;
  s.fix_quality = since >= degraded_from_s && since < degraded_to_s ? 5 : 4;
  return s;
}

}  // namespace spray::record
