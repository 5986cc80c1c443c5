// TOML text -> parse_scenario_toml (sim/include/spray/sim/scenario_toml.hpp), the reader of
// --scenario files, then ScenarioPlayer on what it accepted. Contracts checked beyond "no
// crash, no sanitizer report":
//  - errors are std::invalid_argument "file:line:column: key: message", nothing else (the
//    header's format; validate()'s own "Scenario.key: ..." messages must never fire here,
//    scenario_toml.cpp says "nothing left should fire");
//  - an accepted scenario builds a ScenarioPlayer without throwing, and every sample it gives
//    lies within the ranges the parser enforced.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.hpp"
#include "spray/sim/scenario_player.hpp"
#include "spray/sim/scenario_toml.hpp"

namespace {

using namespace spray::sim;
using spray::fuzz::finding;
constexpr const char* kHarness = "fuzz_scenario_toml";
constexpr std::string_view kFile = "fuzz-scenario.toml";

// "fuzz-scenario.toml:<line>:<column>: ..." with both numbers.
bool located(std::string_view what) {
  if (!spray::fuzz::starts_with(what, std::string(kFile) + ":")) return false;
  std::size_t i = kFile.size() + 1;
  for (int field = 0; field < 2; ++field) {
    const std::size_t b = i;
    while (i < what.size() && what[i] >= '0' && what[i] <= '9') ++i;
    if (i == b || i >= what.size() || what[i] != ':') return false;
    ++i;
  }
  return true;
}

void check_sample(const Scenario& s, const ScenarioSample& x, double t) {
  const std::string at = " at t=" + std::to_string(t);
  if (!std::isfinite(x.speed_mps) || x.speed_mps < 0 || x.speed_mps > 20.0)
    finding(kHarness, "speed magnitude outside [0, 20] m/s" + at + ": " + std::to_string(x.speed_mps));
  if (s.set_point == SetPointSource::Pressure) {
    if (!std::isnan(x.target_rate_l_per_ha) || !(x.p_set_bar >= 0 && x.p_set_bar <= 50))
      finding(kHarness, "pressure scenario sample without a set point in [0, 50] bar" + at);
  } else if (!std::isnan(x.p_set_bar) || !(x.target_rate_l_per_ha >= 0 && x.target_rate_l_per_ha <= 5000)) {
    finding(kHarness, "rate scenario sample without a rate in [0, 5000] L/ha" + at);
  }
  if (x.finished != (t >= s.duration_s)) finding(kHarness, "finished flag wrong" + at);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size > 256 * 1024) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Scenario s;
  try {
    s = parse_scenario_toml(text, kFile);
  } catch (const std::invalid_argument& e) {
    if (!located(e.what())) finding(kHarness, std::string("error without file:line:column: ") + e.what());
    return 0;
  } catch (const std::exception& e) {
    spray::fuzz::undocumented(kHarness, "parse_scenario_toml", e);
  }
  if (s.name.empty() || !(s.duration_s > 0 && s.duration_s <= 86400) || s.speed.empty())
    finding(kHarness, "accepted a scenario without name, duration or speed profile");

  try {
    const ScenarioPlayer player(s);
    std::vector<double> times = {0.0, s.duration_s / 3, s.duration_s / 2, s.duration_s,
                                 s.duration_s * 2, -1.0, std::nextafter(s.duration_s, 0.0)};
    for (const auto& e : s.speed) times.push_back(e.t_s);
    for (const auto& e : s.sections) times.push_back(e.t_s);
    for (const double t : times) check_sample(s, player.at(t), t);
  } catch (const std::exception& e) {
    finding(kHarness, std::string("ScenarioPlayer refused a scenario parse_scenario_toml accepted: ") + e.what());
  }
  return 0;
}
