#pragma once
// Scenario files (config/scenarios/*.toml) → Scenario. Format (every key checked, unknown keys
// rejected; errors are std::invalid_argument "file:line:column: key: message"):
//
//   [scenario]   name, description (opt), rig = "rig-a"|"rig-b", duration_s > 0,
//                set_point = "pressure"|"rate"
//   [vehicle]    speed = [ { t_s, mps }, ... ]   piecewise linear, t strictly increasing
//                soil_noise_mps (opt, ≥ 0), soil_noise_period_s (opt, > 0), seed (opt, ≥ 0)
//   [events]     pressure_set = [ { t_s, bar }, ... ]      (set_point = "pressure")
//                target_rate  = [ { t_s, l_per_ha }, ... ] (set_point = "rate")
//                sections     = [ { t_s, open = [true, false, ...] }, ... ]   (opt; bit i = section i)
//                spray        = [ { t_s, on = true|false }, ... ]            (opt)
//
// Callers of load_scenario_toml need toml++ themselves (target tomlplusplus::tomlplusplus).
#include <string>
#include <string_view>
#include <toml++/toml.h>

#include "spray/sim/scenario.hpp"

namespace spray::sim {

// `path` only names the file in error messages.
Scenario load_scenario_toml(const toml::table& root, std::string_view path);
// Parse TOML text (a toml::parse_error becomes "path:line:column: message").
Scenario parse_scenario_toml(std::string_view text, std::string_view path);
// Read and parse a file; an unreadable file is "path: cannot read file".
Scenario load_scenario_file(const std::string& path);

}  // namespace spray::sim
