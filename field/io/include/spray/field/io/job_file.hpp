#pragma once
// The job file (TOML; docs/field-job.md). This loader owns the file as a whole: an unknown
// top-level table is an error naming file:line:column. [job]/[product]/[crop] are left to the
// record library, except job.id, job.rig_id and job.target_rate_lpha which the field job needs.
// [maps], [boom], [gnss], [section_control] are read and checked here, the maps loaded and
// projected. Throws JobError with file:line:column: key (or the map's MapError text); a job is
// returned complete or not at all.
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "spray/control/setpoint.hpp"
#include "spray/field/boom_footprint.hpp"
#include "spray/field/field_map.hpp"
#include "spray/field/io/map_loader.hpp"
#include "spray/field/section_planner.hpp"

namespace spray::field::io {

class JobError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class FixQuality : uint8_t { Gps = 1, Dgps = 2, RtkFloat = 5, RtkFixed = 4 };

struct GnssParams {
  FixQuality required = FixQuality::RtkFixed;  // "rtk" | "float" | "dgps" | "gps"
  double hold_distance_m = 2.0;   // on fix loss / degraded fix, sections hold this far, then close
  // Simulation only: the simulated receiver.
  double sim_noise_m = 0.02;      // 1σ horizontal position noise (RTK 2 cm; "dgps" preset 0.4 m)
  double sim_rate_hz = 10.0;
  double sim_latency_s = 0.0;     // fix time stamp to delivery
};

struct Job {
  std::string path;              // the job file
  std::string id, rig_id, field_name;
  double target_rate_lpha = 0.0;
  std::string boundary_path, prescription_path, rate_attribute = "rate_lpha", route_path;
  BoomGeometry boom;
  std::vector<int> nozzles_per_section;  // [boom] nozzles (empty: the rig config's)
  GnssParams gnss;
  SectionControlParams section_control;
  std::vector<double> planned_speeds_mps;  // [section_control] or the route's speeds
  FieldMap map;
  std::vector<RouteLeg> route;   // empty without [maps] route
  std::vector<PrescriptionWarning> warnings;
};

// `nozzles`: the rig's nozzle window, for the rate-vs-speed warnings.
Job load_job(const std::string& path, const control::SetpointParams& nozzles);

}  // namespace spray::field::io
