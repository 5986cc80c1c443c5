#pragma once
// Range checks of an operator command before it may reach the loop. Pure: no DDS, no clock.
#include <string>
#include <vector>

#include "spray/daemon/telemetry_types.hpp"

namespace spray::daemon {

struct CommandLimits {
  double target_rate_min_lpha = 20.0;
  double target_rate_max_lpha = 600.0;
  double nozzle_pressure_min_bar = 1.0;   // nozzle window (flat fan about 1-6 bar)
  double nozzle_pressure_max_bar = 6.0;
  double pressure_hard_limit_bar = 6.9;   // supervisor's hard over-pressure limit
  unsigned section_count = 4;             // sections mask may use bits [0, section_count)
  std::vector<std::string> controllers;   // names accepted by SelectController
};

class CommandValidator {
 public:
  // Throws std::invalid_argument naming the field when the limits are inconsistent.
  explicit CommandValidator(CommandLimits limits);

  // accepted + "ok", or rejected with a specific reason, e.g.
  // "target_rate 900 L/ha outside [20, 600]". Never throws, never allocates.
  CommandResult validate(const OperatorCommand& command) const noexcept;

  const CommandLimits& limits() const { return limits_; }

 private:
  CommandLimits limits_;
};

}  // namespace spray::daemon
