#pragma once
// The supervisor's fault events as the operator sees them: every change of a fault's "active"
// flag between consecutive Status samples becomes one event. Status is reliable and published on
// every change, so no transition is missed while the daemon is reachable. Pure.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "spray_rig.h"

namespace spray::dashboard {

struct FaultEvent {
  double t_s = 0;          // the Status' loop time
  double wall_s = 0;       // when the dashboard saw it (Unix time; the loop clock means nothing to a person)
  std::string name;
  bool raised = false;     // false: cleared
};

class FaultHistory {
 public:
  explicit FaultHistory(std::size_t capacity = 100) : capacity_(capacity) {}

  // Compares with the previous Status (the first one only records what is already active).
  // A daemon restart (cycles went down) is recorded as an event named "daemon restarted".
  void on_status(const spray_rig_Status& s, double wall_s = 0);

  const std::deque<FaultEvent>& events() const noexcept { return events_; }  // oldest first

 private:
  void push(FaultEvent e);

  std::size_t capacity_;
  std::deque<FaultEvent> events_;
  std::vector<bool> active_;  // by fault index of the previous Status
  uint64_t last_cycles_ = 0;
  bool seen_ = false;
};

}  // namespace spray::dashboard
