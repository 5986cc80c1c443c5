// The real-time rule, checked: the per-cycle calls of the sim never touch the heap.
#include <gtest/gtest.h>

#include <cstdint>

#include "spray/alloc/heap_allocation_counter.hpp"
#include "spray/sim/metrics_recorder.hpp"
#include "spray/sim/rig_a_plant.hpp"
#include "spray/sim/rig_b_plant.hpp"
#include "spray/sim/scenario_player.hpp"
#include "spray/sim/vehicle.hpp"

namespace spray::sim {
namespace {

TEST(NoAllocation, PerCycleCallsDoNotAllocate) {
  RigAParams ap;
  ap.boom.section_switch_s = 0.5;  // the ramping section valves too
  RigAPlant a(ap, 1);
  RigBPlant b(RigBParams{}, 1);
  VehicleParams vp;
  vp.soil_noise_mps = 0.1;
  Vehicle v({{0.0, 0.0}, {3.0, 2.0}}, vp);
  Scenario s;
  s.name = "x";
  s.duration_s = 10.0;
  s.speed = {{0.0, 2.0}};
  s.pressure_set = {{0.0, 2.0}, {5.0, 4.0}};
  s.sections = {{0.0, 0b1111}, {2.0, 0b0011}};
  const ScenarioPlayer player(s);
  MetricsOptions mo;
  mo.actuator_driven_threshold_v = 2.72;
  mo.section_requests = {{0.0, 0b1111}, {2.0, 0b0011}};
  MetricsRecorder rec(10.0, 1e-3, mo);

  using spray::alloc::HeapAllocationCounter;
  ASSERT_TRUE(HeapAllocationCounter::hooks_linked());
  HeapAllocationCounter::track_this_thread();
  const uint64_t before = HeapAllocationCounter::this_thread_allocations();
  for (int i = 1; i <= 10000; ++i) {
    const double t = i * 1e-3;
    const auto sample = player.at(t);
    a.set_sections(sample.sections);
    a.step(12.0 * ((i / 700) % 2 ? 1.0 : -1.0), 1e-3);
    b.step((i / 900) % 2 ? 12.0 : -12.0, 1e-3);
    v.step(1e-3);
    MetricsSample m;
    m.t_s = t;
    m.p_set_bar = sample.p_set_bar;
    m.p_true_bar = a.true_pressure_bar();
    m.spraying = true;
    m.open_nozzles = a.effective_open_nozzles();
    m.actuator_u_v = 12.0 * ((i / 700) % 2 ? 1.0 : -1.0);
    m.actuator_position = a.actuator_position();
    m.sections_commanded = a.sections();
    m.nozzle_flow_lpm = a.nozzle_flow_lpm();
    m.speed_mps = v.true_speed_mps();
    m.target_rate_l_per_ha = 200.0;
    rec.record(m);
  }
  EXPECT_EQ(HeapAllocationCounter::this_thread_allocations() - before, 0u);
  // The counter does count: a report allocates.
  const uint64_t mark = HeapAllocationCounter::this_thread_allocations();
  const auto report = rec.report();
  EXPECT_GT(HeapAllocationCounter::this_thread_allocations(), mark);
  HeapAllocationCounter::untrack_this_thread();
  EXPECT_EQ(report.samples, 10000U);
  EXPECT_EQ(report.sections.size(), 1U);
  EXPECT_GT(report.actuator.reversals, 0U);
}

}  // namespace
}  // namespace spray::sim
