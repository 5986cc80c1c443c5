#include "spray/daemon/supervisor_config.hpp"

#include <cmath>
#include <stdexcept>

namespace spray::daemon {

namespace {

// "<name>_ms" in the file, nanoseconds in the aggregate.
void read_ms(const ConfigView& v, std::string_view name, int64_t& field, Range range) {
  const std::string key = std::string(name) + "_ms";
  const double fallback_ms = static_cast<double>(field) / 1e6;
  const double value_ms = v.get_or<double>(key, fallback_ms, range);
  field = static_cast<int64_t>(std::llround(value_ms * 1e6));
}

}  // namespace

SupervisorConfig load_supervisor_config(const ConfigView& v, const SupervisorConfig& defaults) {
  SupervisorConfig c = defaults;
  const Range ms_range = Range::closed(0, 3.6e6);     // up to an hour
  const Range age_range = {0, 3.6e6, true, false};   // an age limit of 0 would always be stale
  read_ms(v, "pressure_stale", c.pressure_stale_ns, age_range);
  read_ms(v, "pressure_invalid", c.pressure_invalid_ns, ms_range);
  read_ms(v, "pressure_close_sections", c.pressure_close_sections_ns, ms_range);
  read_ms(v, "pressure_clear", c.pressure_clear_ns, ms_range);
  c.soft_limit_bar = v.get_or<double>("soft_limit_bar", c.soft_limit_bar, Range::positive());
  read_ms(v, "soft_limit", c.soft_limit_ns, ms_range);
  c.hard_limit_bar = v.get_or<double>("hard_limit_bar", c.hard_limit_bar, Range::positive());
  read_ms(v, "hard_limit", c.hard_limit_ns, ms_range);
  read_ms(v, "over_pressure_clear", c.over_pressure_clear_ns, ms_range);
  c.relief_voltage_v = v.get_or<double>("relief_voltage_v", c.relief_voltage_v, {-48, 48});
  c.relief_release_bar =
      v.get_or<double>("relief_release_bar", c.relief_release_bar, Range::non_negative());
  read_ms(v, "speed_stale", c.speed_stale_ns, age_range);
  read_ms(v, "speed_invalid", c.speed_invalid_ns, ms_range);
  read_ms(v, "speed_hold", c.speed_hold_ns, ms_range);
  read_ms(v, "speed_clear", c.speed_clear_ns, ms_range);
  c.speed_min_mps = v.get_or<double>("speed_min_mps", c.speed_min_mps, {0, 20});
  c.speed_resume_mps = v.get_or<double>("speed_resume_mps", c.speed_resume_mps, {0, 20});
  read_ms(v, "valve_heartbeat_timeout", c.valve_heartbeat_timeout_ns, age_range);
  read_ms(v, "valve_heartbeat_clear", c.valve_heartbeat_clear_ns, ms_range);
  // TOML integers are signed 64-bit: -1 is every section, as the default (bit 63 alone cannot be named).
  const int64_t monitor = v.get_or<int64_t>("section_monitor_mask", -1, Range::closed(-1, 9223372036854775807.0));
  c.section_monitor_mask = monitor < 0 ? ~SectionMask{0} : static_cast<SectionMask>(monitor);
  read_ms(v, "section_mismatch", c.section_mismatch_ns, ms_range);
  read_ms(v, "section_mismatch_close", c.section_mismatch_close_ns, ms_range);
  read_ms(v, "section_mismatch_clear", c.section_mismatch_clear_ns, ms_range);
  read_ms(v, "bus_clear", c.bus_clear_ns, ms_range);
  c.overrun_streak_limit = static_cast<uint32_t>(
      v.get_or<int64_t>("overrun_streak_limit", c.overrun_streak_limit, Range::closed(1, 1e6)));
  read_ms(v, "overrun_clear", c.overrun_clear_ns, ms_range);
  read_ms(v, "valve_not_responding", c.valve_not_responding_ns, ms_range);
  read_ms(v, "valve_not_responding_clear", c.valve_not_responding_clear_ns, ms_range);
  c.off_rate_tolerance_pct =
      v.get_or<double>("off_rate_tolerance_pct", c.off_rate_tolerance_pct, {0, 100, true, false});
  read_ms(v, "off_rate", c.off_rate_ns, ms_range);
  read_ms(v, "off_rate_clear", c.off_rate_clear_ns, ms_range);
  read_ms(v, "startup_grace", c.startup_grace_ns, ms_range);
  read_ms(v, "unload", c.unload_ns, ms_range);

  // Relations between keys, reported at the key that breaks them.
  if (c.hard_limit_bar <= c.soft_limit_bar) {
    v.fail("hard_limit_bar", "must be above soft_limit_bar");
  }
  if (c.relief_release_bar >= c.soft_limit_bar) {
    v.fail("relief_release_bar", "must be below soft_limit_bar");
  }
  if (c.relief_voltage_v == 0.0) v.fail("relief_voltage_v", "must not be 0 (it gives the direction)");
  if (c.speed_resume_mps < c.speed_min_mps) {
    v.fail("speed_resume_mps", "must be >= speed_min_mps");
  }
  if (c.section_mismatch_close_ns < c.section_mismatch_ns) {
    v.fail("section_mismatch_close_ms", "must be >= section_mismatch_ms");
  }
  try {
    validate(c);  // anything the checks above missed
  } catch (const std::invalid_argument& e) {
    v.fail("", e.what());
  }
  return c;
}

}  // namespace spray::daemon
