#include "spray/telemetry_tool/console_line.hpp"

#include <fmt/format.h>

#include <array>

#include "spray/daemon/fault_ids.hpp"
#include "spray/dds/fault_names.hpp"
#include "spray/dds/sample_conversion.hpp"

namespace spray::daemon {

std::string format_console_line(const std::optional<spray_rig_Telemetry>& t,
                                const std::optional<spray_rig_Status>& s, double telemetry_rate_hz) {
  std::string line;
  if (t) {
    std::array<char, 160> faults{};
    format_fault_list(t->active_faults, faults);
    line = fmt::format(
        "{} {} p={:.2f}/{:.2f} bar v={:.2f} m/s rate={:.0f}/{:.0f} L/ha ctl={} faults={}",
        bounded_view(t->rig_id, sizeof t->rig_id),
        to_string(static_cast<SupervisorState>(t->state)), t->p_filt_bar, t->p_set_bar,
        t->speed_filt_mps, t->applied_rate_lpha, t->target_rate_lpha,
        bounded_view(t->controller, sizeof t->controller), faults.data());
  } else {
    line = "no telemetry";
  }
  if (s) {
    line += fmt::format(" | {} loop cyc={} ovr={} p99={:.0f}us max={:.0f}us alloc={}",
                        bounded_view(s->state_name, sizeof s->state_name), s->cycles, s->overruns,
                        s->latency_p99_us, s->latency_max_us, s->loop_heap_allocations);
  } else {
    line += " | no status";
  }
  line += fmt::format(" | rx={:.0f} Hz", telemetry_rate_hz);
  return line;
}

}  // namespace spray::daemon
