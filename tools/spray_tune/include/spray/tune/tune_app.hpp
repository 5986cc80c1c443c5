#pragma once
// spray-tune as a library call: load the daemon's config (with --set overrides), open the rig
// (simulated or SocketCAN), run the experiments of the config's actuator kind, write the TOML
// fragment, the overrides and the JSON report, and (simulated) compare the tuned controller
// with the shipped one on a scenario through spray-rigd's own run_daemon.
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "spray/tune/experiments.hpp"
#include "spray/tune/tuned_config.hpp"

namespace spray::sim {
class SimWorld;
}

namespace spray::tune {

// Exit status: 0 done, 1 start-up failure (bus, files), 2 bad configuration or command line,
// 4 aborted by the safety watch, 5 an experiment did not show what it needed.
inline constexpr int kExitAborted = 4;
inline constexpr int kExitFailed = 5;

struct TuneOptions {
  std::string config;
  std::vector<std::string> sets;
  bool sim = false;
  std::string can;                     // interface; "" with sim = false: the config's can.interface
  std::string own_node = "SprayRigD";  // the DBC node the tool sends as
  std::string out, report, overrides;  // files to write ("" = none)
  std::vector<std::string> experiments;  // empty: all of the actuator kind's
  std::string evaluate;                // scenario to compare shipped vs tuned on (--sim only)
  RigAExperimentParams rig_a{};
  Smc2DesignParams smc2{};
  RigBExperimentParams rig_b{};
  double detune = 1.0;
  control::FopdtMethod fopdt_method = control::FopdtMethod::TangentAnd63;  // Rig B
  bool quiet = false;
  // Tests: run before every cycle with the simulated time (fault injection).
  std::function<void(double t_s, sim::SimWorld&)> sim_script;
};

struct StepFigures {
  double t_s = 0, from_bar = 0, to_bar = 0;
  std::optional<double> settling_s;
  double overshoot_pct = 0, sse_pct = 0;
};
struct Evaluation {
  std::string scenario;
  std::vector<StepFigures> shipped, tuned;
  double iae_shipped = 0, iae_tuned = 0, l2_shipped = 0, l2_tuned = 0;
};

struct TuneOutcome {
  int exit_code = 0;
  std::string message;   // why, when not 0
  nlohmann::json report;
  Fragment fragment;
  std::vector<std::string> overrides;
  std::string summary;
  std::optional<RigAResults> rig_a;
  std::optional<RigBResults> rig_b;
  std::optional<Evaluation> evaluation;
  AbortReason abort = AbortReason::None;
};

// Throws ConfigError / can::DbcError / std::invalid_argument (exit 2 in main) and
// std::runtime_error / std::system_error (bus, files: exit 1); an abort or a failed experiment
// is returned, not thrown.
TuneOutcome run_tune(const TuneOptions& o);

// spray-rigd --sim on `scenario`, shipped config vs config + overrides (in-process run_daemon).
Evaluation evaluate_on_scenario(const std::string& config, const std::vector<std::string>& sets,
                                const std::vector<std::string>& overrides, const std::string& scenario);
std::string evaluation_table(const Evaluation& e);

}  // namespace spray::tune
