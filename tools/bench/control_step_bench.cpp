// Control step cost (benchmarks.md): filter + observer + law + supervisor for one 1 kHz cycle,
// in ns, with Google Benchmark. Run: build/tools/bench/spray-bench-control-step
// Absolute times compare only on one machine in one run; quote ratios between laws.
#include <benchmark/benchmark.h>

#include <cmath>

#include "spray/control/classic_controllers.hpp"
#include "spray/control/pressure_filters.hpp"
#include "spray/control/sliding_mode.hpp"
#include "spray/daemon/supervisor.hpp"

namespace {

using namespace spray;

// A pressure signal with the pump ripple of rigs.md around 3 bar, one sample per cycle.
double ripple(int64_t k) {
  const double t = static_cast<double>(k) * 1e-3;
  return 3.0 + 0.3 * std::sin(2 * M_PI * 23 * t) + 0.1 * std::sin(2 * M_PI * 46 * t);
}

daemon::SupervisorInputs healthy(int64_t now_ns, double p) {
  daemon::SupervisorInputs in{};
  in.now_ns = now_ns;
  in.pressure_valid = true;
  in.pressure_age_ns = 0;
  in.pressure_filtered_bar = p;
  in.speed_valid = true;
  in.speed_age_ns = 50'000'000;
  in.speed_mps = 2.0;
  in.valve_heartbeat_age_ns = 50'000'000;
  in.sections_cmd_mask = in.sections_fb_mask = 0xF;
  in.applied_rate_lpha = in.target_rate_lpha = 200.0;
  in.spray_requested = true;
  return in;
}

template <class Law, class Params>
void control_step(benchmark::State& state, Params params) {
  control::PressureFilterChain filter{control::PressureFilterParams{}};
  Law law(params);
  daemon::Supervisor supervisor{};
  int64_t k = 0;
  double u = 0.0;
  for (auto _ : state) {
    const double raw = ripple(k);
    const double p = filter.step(raw);
    const auto& d = supervisor.step(healthy(k * 1'000'000, p));
    const auto out = law.step({1e-3, 3.2, p, raw, u, 12});
    u = d.allow_control ? out.u : 0.0;
    benchmark::DoNotOptimize(u);
    ++k;
  }
}

void BM_ControlStep_smc2(benchmark::State& s) {
  control::SlidingModeParams p{};
  p.observer.follow_direction = true;
  control_step<control::SlidingModeLaw2>(s, p);
}
void BM_ControlStep_smc1(benchmark::State& s) {
  control_step<control::SlidingModeLaw1>(s, control::SlidingModeParams{});
}
void BM_ControlStep_pi(benchmark::State& s) {
  control_step<control::PiController>(s, control::PiControllerParams{});
}
void BM_ControlStep_pid(benchmark::State& s) {
  control_step<control::PidController>(s, control::PidControllerParams{});
}

}  // namespace

BENCHMARK(BM_ControlStep_smc2);
BENCHMARK(BM_ControlStep_smc1);
BENCHMARK(BM_ControlStep_pi);
BENCHMARK(BM_ControlStep_pid);
BENCHMARK_MAIN();
