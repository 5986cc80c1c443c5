#pragma once
// The --report FILE.json of a run: what was run, the control figures of benchmarks.md, and the
// loop's real-time figures. Written after the loop stopped.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "spray/daemon/loop_runner.hpp"
#include "spray/sim/metrics_recorder.hpp"

namespace spray::daemon {

struct RunDescription {
  std::string controller, scenario, rig, config_identity, time_mode, mode;
  double duration_s = 0.0;   // simulated or real time covered by the loop
  double wall_s = 0.0;
  double cpu_pct = 0.0;
  int64_t max_rss_kib = 0;
  int64_t vm_lck_kib = -1;   // locked memory at the end of the run (/proc/self/status VmLck)
  uint64_t telemetry_dropped = 0;
};

// A figure, or null where it is NaN or infinite (JSON has neither).
nlohmann::json finite_or_null(double v);
nlohmann::json latency_json(const LatencyHistogram& h);
nlohmann::json control_json(const sim::MetricsReport& m);
nlohmann::json make_run_report(const RunDescription& d, const RunResult& r,
                               const std::optional<sim::MetricsReport>& metrics);
// Speed fusion: the slip estimate, the learnt wheel calibration and, when simulating, the speed
// figures (benchmarks.md "Speed figures") from the true ground speed.
class ControlLoop;
class SimCoSimulation;
nlohmann::json speed_json(const ControlLoop& loop, const SimCoSimulation* simulation);
void write_json_file(const std::string& path, const nlohmann::json& j);  // throws on I/O error

}  // namespace spray::daemon
