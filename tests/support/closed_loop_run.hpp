#pragma once
// One in-process spray-rigd run on the simulated rig (simulated time), with its report and its
// telemetry CSV (100 Hz) read back by column name.
#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unistd.h>
#include <vector>

#include <nlohmann/json.hpp>

#include "spray/daemon/daemon_app.hpp"

namespace spray::test {

inline std::string source_path(const std::string& rel) {
  return (std::filesystem::path(SPRAY_TEST_SOURCE_DIR) / rel).string();
}

struct Telemetry {
  std::map<std::string, std::vector<double>> col;
  const std::vector<double>& operator[](const std::string& name) const {
    auto it = col.find(name);
    if (it == col.end()) throw std::runtime_error("telemetry has no column " + name);
    return it->second;
  }
};

struct ClosedLoopRun {
  nlohmann::json report;
  Telemetry telemetry;
  std::vector<daemon::SupervisorEvent> events;
};

inline Telemetry read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream ss(line);
    for (std::string n; std::getline(ss, n, ',');) names.push_back(n);
  }
  Telemetry t;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    for (std::size_t i = 0; i < names.size() && std::getline(ss, cell, ','); ++i) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (end != cell.c_str()) t.col[names[i]].push_back(v);  // numeric columns only
    }
  }
  return t;
}

// config and scenario are relative to the source tree. `script` runs in the loop thread before
// every cycle with the simulated time (fault injection; must not allocate).
inline ClosedLoopRun run_closed_loop(
    const std::string& config, const std::string& scenario, const std::string& controller,
    const std::vector<std::string>& sets = {},
    std::function<void(double t_s, sim::SimWorld& world)> script = {}) {
  static int n = 0;
  const auto csv = std::filesystem::temp_directory_path() /
                   ("spray-closed-loop-a-" + std::to_string(getpid()) + "-" + std::to_string(++n) +
                    ".csv");
  std::atomic<bool> stop{false};
  daemon::DaemonOptions o;
  o.config = source_path(config);
  o.scenario = source_path(scenario);
  o.sim = true;
  o.controller = controller;
  o.sets = sets;
  o.stop = &stop;
  o.quiet = true;
  o.print_summary = false;
  o.telemetry_csv = csv.string();
  o.sim_script = std::move(script);
  const daemon::DaemonOutcome out = daemon::run_daemon(o);
  if (out.exit_code != 0) throw std::runtime_error("run_daemon exit code " + std::to_string(out.exit_code));
  ClosedLoopRun r{out.report, read_csv(csv.string()), out.events};
  std::filesystem::remove(csv);
  return r;
}

// max − min of column `name` over t in [t0, t1).
inline double peak_to_peak(const Telemetry& t, const std::string& name, double t0, double t1) {
  const auto& ts = t["t_s"];
  const auto& v = t[name];
  double lo = 1e300, hi = -1e300;
  for (std::size_t i = 0; i < ts.size() && i < v.size(); ++i) {
    if (ts[i] < t0 || ts[i] >= t1) continue;
    lo = std::min(lo, v[i]);
    hi = std::max(hi, v[i]);
  }
  return hi >= lo ? hi - lo : 0.0;
}

}  // namespace spray::test
