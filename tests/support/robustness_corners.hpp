#pragma once
// The robustness corners of issue 8 (tools/reports/robustness.py): the simulated Rig A differing
// from the shipped [sim.rig_a] model by delays ±25 % (delay_up_s and delay_down_s together), dead
// zone ±15 % (c0 and c1 together) and K_m ±15 %, each with the pump pulsation and the sensor noise
// ×1.5, as --set sim.rig_a.* overrides. The nominal rig first (no overrides).
#include <cstdio>
#include <string>
#include <vector>

#include "closed_loop_run.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/rig_config.hpp"

namespace spray::test {

struct Corner {
  std::string name;
  std::vector<std::string> sets;
};

inline std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

inline std::vector<Corner> robustness_corners() {
  auto doc = spray::daemon::ConfigDocument::load_file(source_path("config/rig-a.toml"));
  const auto cfg = spray::daemon::load_rig_config(doc);
  const auto& p = cfg.sim.rig_a;
  std::string amps = "[", sigma = num(1.5 * p.noise.sensor_sigma_bar);
  for (std::size_t i = 0; i < p.noise.harmonics.size(); ++i)
    amps += (i ? ", " : "") + num(1.5 * p.noise.harmonics[i].amplitude_bar);
  amps += "]";
  std::vector<Corner> out{{"nominal", {}}};
  for (double d : {0.75, 1.25})
    for (double z : {0.85, 1.15})
      for (double k : {0.85, 1.15}) {
        char name[64];
        std::snprintf(name, sizeof name, "h %+3.0f%% dz %+3.0f%% Km %+3.0f%%", (d - 1) * 100,
                      (z - 1) * 100, (k - 1) * 100);
        out.push_back({name,
                       {"sim.rig_a.delay_up_s=" + num(d * p.delay_up_s),
                        "sim.rig_a.delay_down_s=" + num(d * p.delay_down_s),
                        "sim.rig_a.c0_v=" + num(z * p.c0_v), "sim.rig_a.c1_v=" + num(z * p.c1_v),
                        "sim.rig_a.k_m_deg_per_vs=" + num(k * p.k_m_deg_per_v_s),
                        "sim.rig_a.pulsation_amplitude_bar=" + amps,
                        "sim.rig_a.sensor_noise_sigma_bar=" + sigma}});
      }
  return out;
}

}  // namespace spray::test
