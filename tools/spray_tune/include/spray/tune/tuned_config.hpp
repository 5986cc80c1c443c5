#pragma once
// The tool's output: a TOML fragment of the controller sections (a comment per value saying how
// it was measured), the same values as spray-rigd --set overrides, and the JSON report of every
// raw figure. One model (Fragment) gives both the file and the overrides, so they cannot differ.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "spray/daemon/rig_config.hpp"
#include "spray/tune/experiments.hpp"

namespace spray::tune {

struct FragmentEntry {
  std::string key;
  std::string value;    // a TOML literal: 1.5, true, "s"
  std::string comment;  // how it was measured
};

// [path] (one row) or [[path]] (an array of tables, one row per element).
struct FragmentBlock {
  std::string path;
  bool array = false;
  std::vector<std::string> comment;  // lines above the header
  std::vector<std::vector<FragmentEntry>> rows;
};

struct Fragment {
  std::vector<std::string> header;  // the file's opening comment lines
  std::vector<FragmentBlock> blocks;
};

// A TOML float literal with `digits` decimals, always with a decimal point.
std::string toml_float(double v, int digits);

std::string to_toml(const Fragment& f);
// One "dotted.key=value" per scalar; an array of tables as one inline array
// ("controller.gain_scheduled.opening=[{p_from_bar = 14.0, ...}, ...]").
std::vector<std::string> to_overrides(const Fragment& f);

Fragment rig_a_fragment(const RigAResults& r, const daemon::RigConfig& cfg, const Smc2DesignParams& dp);
Fragment rig_b_fragment(const RigBResults& r, const daemon::RigConfig& cfg);

nlohmann::json rig_a_report(const RigAResults& r);
nlohmann::json rig_b_report(const RigBResults& r);

// The readable summary the tool prints.
std::string rig_a_summary(const RigAResults& r);
std::string rig_b_summary(const RigBResults& r);

}  // namespace spray::tune
