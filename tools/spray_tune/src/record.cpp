#include "spray/tune/record.hpp"

#include <algorithm>

namespace spray::tune {

void Record::push(double t, double cmd, double v, double p_raw, double p_filt) {
  t_s.push_back(t);
  command.push_back(cmd);
  valve_v.push_back(v);
  p_raw_bar.push_back(p_raw);
  p_filt_bar.push_back(p_filt);
}

std::size_t Record::index_at(double t) const noexcept {
  return static_cast<std::size_t>(std::lower_bound(t_s.begin(), t_s.end(), t) - t_s.begin());
}

Record Record::slice(double t0, double t1) const {
  Record r;
  const std::size_t i0 = index_at(t0), i1 = index_at(t1);
  for (std::size_t i = i0; i < i1; ++i) r.push(t_s[i], command[i], valve_v[i], p_raw_bar[i], p_filt_bar[i]);
  return r;
}

}  // namespace spray::tune
