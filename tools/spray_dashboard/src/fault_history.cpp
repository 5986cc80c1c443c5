#include "spray/dashboard/fault_history.hpp"

#include <algorithm>

#include "spray/dds/sample_conversion.hpp"

namespace spray::dashboard {

void FaultHistory::push(FaultEvent e) {
  events_.push_back(std::move(e));
  while (events_.size() > capacity_) events_.pop_front();
}

void FaultHistory::on_status(const spray_rig_Status& s, double wall_s) {
  const double t_s = static_cast<double>(s.t_ns) * 1e-9;
  const std::size_t n = std::min<std::size_t>(s.fault_count, spray_rig_MAX_FAULTS);
  const bool restarted = seen_ && s.cycles < last_cycles_;
  if (restarted) push({t_s, wall_s, "daemon restarted", true});
  if (active_.size() < n) active_.resize(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const bool now = s.faults[i].active;
    // The first Status (or a new run) lists what is active as raised: the operator sees it either way.
    if (now != active_[i] && (seen_ || now))
      push({t_s, wall_s, std::string(daemon::bounded_view(s.faults[i].name, sizeof s.faults[i].name)),
            now});
    active_[i] = now;
  }
  seen_ = true;
  last_cycles_ = s.cycles;
}

}  // namespace spray::dashboard
