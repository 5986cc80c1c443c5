// Control step cost (benchmarks.md): filter + observer + law + supervisor for one 1 kHz cycle,
// in ns, with Google Benchmark. Run: build/tools/bench/spray-bench-control-step
// Absolute times compare only on one machine in one run; quote ratios between laws.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include "spray/control/classic_controllers.hpp"
#include "spray/control/pressure_filters.hpp"
#include "spray/control/section_change_compensator.hpp"
#include "spray/control/section_timing_estimator.hpp"
#include "spray/control/sliding_mode.hpp"
#include "spray/control/speed_fusion.hpp"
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

// Section change compensation on a followed closing ramp (12 -> 6 nozzles at 5.9 bar, 0.6-s
// ramps planned, valves 50 ms late taking 0.65 s; the plant is the compensator's own model with
// the 0.2-s lowering delay), re-timed from the pressure, the onset sampled every cycle and fitted
// by SectionTimingEstimator::pressure_onset(). One iteration is one whole change; items are its
// 1-kHz cycles, so 1 / items_per_second is the mean cost of a cycle of the change. `onset_fit`
// counts the cycles that fed the fit. no_fit: the onsets not fitted; no_retime: fitted, the ramp
// not re-timed (the compensator still samples the onset: it has no switch for that alone).
void section_ramp_change(benchmark::State& state, bool feed_onsets, bool retime = true) {
  using namespace spray::control;
  const SectionBalanceParams balance{.pump_flow_lpm = 40.0, .nominal_nozzles = 12};
  const AngleMapModel m(ValveMapParams{}, balance);
  const double rate = 1.71 * (12.0 - 2.72), dt = 0.001, p_set = 5.9, x0 = m.position_for(p_set, 12);
  constexpr int kLag = 200, kCycles = 1500;
  std::array<double, kCycles + 1> est{};
  int64_t cycles = 0, fitted = 0;
  for (auto _ : state) {
    state.PauseTiming();
    SectionCompensationParams p{.max_lead_s = 0.6, .ceiling_bar = 6.4, .handback_s = 0.03};
    p.retime_from_pressure = retime;
    SectionChangeCompensator c(p, std::make_unique<AngleMapModel>(ValveMapParams{}, balance));
    const SectionRamp ramps[] = {{-3.0, 0.0, 0.6}, {-3.0, 0.0, 0.6}};
    c.set_section_ramps(ramps, 2);
    SectionTimingEstimator timing({}, 4);
    timing.observe(0.0, 0b1111, 0b1111);
    (void)c.begin(0.0, 12, 6, p_set, 0.0, rate, +1, 0.0, 0.6, 0.0, 0.0, 0.8);
    double x = 0.0, p_meas = p_set;
    bool commanded = false;
    est.fill(0.0);
    state.ResumeTiming();
    for (int k = 1; k < kCycles; ++k) {
      const double t = k * dt;
      const CompensationStep s = c.step(t, p_meas);
      if (!s.active) break;
      if (s.switch_sections && !commanded) timing.observe(t, 0b0011, 0b1111);
      commanded = commanded || s.switch_sections;
      if (const auto& o = c.onset_sample(); feed_onsets && o.valid) {
        timing.pressure_onset(o.since_command_s, o.frac_early, o.frac_late);
        ++fitted;
      }
      x += std::clamp(s.position_target - x, -rate * dt, rate * dt);
      est[static_cast<std::size_t>(k)] = x;
      const double since_cmd = t - c.plan().lead_s - 0.05;
      const double n = 12.0 - 6.0 * std::clamp(since_cmd / 0.65, 0.0, 1.0);
      p_meas = m.pressure_at(x0 + (k > kLag ? est[static_cast<std::size_t>(k - kLag)] : 0.0), n);
      benchmark::DoNotOptimize(p_meas);
      ++cycles;
    }
  }
  state.SetItemsProcessed(cycles);
  state.counters["cycles_per_change"] = benchmark::Counter(static_cast<double>(cycles), benchmark::Counter::kAvgIterations);
  state.counters["onset_fit_cycles"] = benchmark::Counter(static_cast<double>(fitted), benchmark::Counter::kAvgIterations);
}
void BM_SectionRampChange_onset_fit(benchmark::State& s) { section_ramp_change(s, true); }
void BM_SectionRampChange_no_fit(benchmark::State& s) { section_ramp_change(s, false); }
void BM_SectionRampChange_onset_fit_no_retime(benchmark::State& s) { section_ramp_change(s, true, false); }

// The speed fusion's 1 ms step, a wheel and a GNSS frame (0.15 s late, replayed at its instant)
// every 100 ms, on a steady pass with soil noise: the mean over 100 steps, and with the knot
// test (knot_llr, its replays from each wheel frame within knot_window_s at every GNSS frame).
void speed_fusion_100ms(benchmark::State& state, double knot_llr, double wandering_jerk_psd = 0.0) {
  spray::control::SpeedFusionParams p;
  p.wheel_sigma_mps = 0.05;
  p.wheel_noise_tau_s = 0.133;
  p.manoeuvre_nis = 0.0;
  p.jerk_psd = knot_llr > 0.0 ? 0.001 : 0.106;
  p.manoeuvre_accel_mps2 = 0.4;
  p.knot_llr = knot_llr;
  p.wandering_jerk_psd = wandering_jerk_psd;
  spray::control::SpeedFusionBank f(p);  // one model unless wandering_jerk_psd > 0
  int64_t t_ns = 0;
  uint32_t lcg = 1;
  const auto noise = [&lcg] {
    lcg = lcg * 1664525u + 1013904223u;
    return (static_cast<double>(lcg >> 8) / 16777216.0 - 0.5) * 0.2;
  };
  const auto hundred = [&] {
    for (int i = 0; i < 100; ++i) {
      t_ns += 1'000'000;
      const bool frame = i == 99;
      spray::control::WheelSpeedMeasurement w{2.12 + noise(), t_ns, true};
      spray::control::GroundSpeedMeasurement g{2.0 + 0.2 * noise(), t_ns, 0.15, 0.02,
                                               spray::control::GroundSpeedSourceKind::Gnss, true};
      benchmark::DoNotOptimize(f.update(1e-3, frame ? &w : nullptr, frame ? &g : nullptr));
    }
  };
  for (int k = 0; k < 50; ++k) hundred();  // 5 s: the histories full
  for (auto _ : state) hundred();
  state.SetItemsProcessed(state.iterations() * 100);
}
void BM_SpeedFusion100ms_knot_test(benchmark::State& s) { speed_fusion_100ms(s, 6.0); }
void BM_SpeedFusion100ms_no_knot_test(benchmark::State& s) { speed_fusion_100ms(s, 0.0); }
void BM_SpeedFusion100ms_two_models(benchmark::State& s) { speed_fusion_100ms(s, 6.0, 0.106); }

BENCHMARK(BM_SpeedFusion100ms_knot_test);
BENCHMARK(BM_SpeedFusion100ms_no_knot_test);
BENCHMARK(BM_SpeedFusion100ms_two_models);
BENCHMARK(BM_ControlStep_smc2);
BENCHMARK(BM_ControlStep_smc1);
BENCHMARK(BM_ControlStep_pi);
BENCHMARK(BM_ControlStep_pid);
BENCHMARK(BM_SectionRampChange_onset_fit);
BENCHMARK(BM_SectionRampChange_no_fit);
BENCHMARK(BM_SectionRampChange_onset_fit_no_retime);
BENCHMARK_MAIN();
