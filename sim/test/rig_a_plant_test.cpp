#include "spray/sim/rig_a_plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "spray/sim/rig_a_hydraulics.hpp"

namespace spray::sim {
namespace {

constexpr double kDt = 1e-3;

RigAParams quiet_params() {
  RigAParams p;
  p.noise = {};  // no pulsation or sensor noise
  return p;
}

void run(RigAPlant& plant, double u_v, double duration_s) {
  const int n = static_cast<int>(std::lround(duration_s / kDt));
  for (int i = 0; i < n; ++i) plant.step(u_v, kDt);
}

TEST(RigAHydraulics, MapMatchesThePapersWorkingRange) {
  const RigAParams p;
  // rigs.md: 0 bar at x ≈ 65.4°, 7 bar at x ≈ 78.2°
  EXPECT_NEAR(rig_a_map_pressure_bar(p, 65.41), 0.0, 0.01);
  EXPECT_NEAR(rig_a_map_pressure_bar(p, 78.2), 7.0, 0.05);
  EXPECT_DOUBLE_EQ(rig_a_map_pressure_bar(p, 62.0), 0.0);  // below the map's zero: no pressure
  // Rising with the angle (u > 0 raises the pressure)
  EXPECT_LT(rig_a_map_pressure_bar(p, 70.0), rig_a_map_pressure_bar(p, 71.0));
}

TEST(RigAHydraulics, InverseMapRoundTrips) {
  const RigAParams p;
  for (double bar : {0.5, 1.0, 2.0, 3.0, 5.0, 6.9}) {
    const double x = rig_a_angle_for_pressure_deg(p, bar);
    EXPECT_NEAR(rig_a_map_pressure_bar(p, x), bar, 1e-9) << bar;
  }
}

TEST(RigAHydraulics, NominalNozzleCountReproducesTheMap) {
  const RigAParams p;
  for (double x : {66.0, 68.0, 70.0, 74.0, 77.0}) {
    EXPECT_NEAR(rig_a_section_pressure_bar(p, x, p.nominal_nozzles), rig_a_map_pressure_bar(p, x), 1e-9);
  }
}

TEST(RigAHydraulics, ClosingSectionsAtFixedAngleRaisesPressure) {
  const RigAParams p;
  const double x = rig_a_angle_for_pressure_deg(p, 3.0);
  const double p12 = rig_a_section_pressure_bar(p, x, 12);
  const double p9 = rig_a_section_pressure_bar(p, x, 9);
  const double p6 = rig_a_section_pressure_bar(p, x, 6);
  EXPECT_NEAR(p12, 3.0, 1e-9);
  EXPECT_GT(p9, p12);
  EXPECT_GT(p6, p9);
  // The balance by hand: K_n = 1.2/√3e5, C_v = 40/√3e5 − 12·K_n, √p = 40/(C_v + 6·K_n)
  const double kn = 1.2 / std::sqrt(3e5);
  const double cv = 40.0 / std::sqrt(3e5) - 12 * kn;
  const double s = 40.0 / (cv + 6 * kn);
  EXPECT_NEAR(p6, s * s / 1e5, 1e-9);
  // Opening more nozzles lowers it
  EXPECT_LT(rig_a_section_pressure_bar(p, x, 16), p12);
}

TEST(RigAHydraulics, SafeAtNoNozzlesAndAtTheCheckValve) {
  const RigAParams p;
  const double x3 = rig_a_angle_for_pressure_deg(p, 3.0);
  const double p0 = rig_a_section_pressure_bar(p, x3, 0);
  EXPECT_TRUE(std::isfinite(p0));
  EXPECT_LE(p0, p.p_max_bar);
  EXPECT_GT(p0, 3.0);
  // Return nearly closed and no nozzles: C_v + n·K_n ≤ 0 or huge pressure → check valve
  EXPECT_DOUBLE_EQ(rig_a_section_pressure_bar(p, 90.0, 0), p.p_max_bar);
  EXPECT_DOUBLE_EQ(rig_a_section_pressure_bar(p, 90.0, 12), p.p_max_bar);
  // Return wide open: 0 bar for any n
  EXPECT_DOUBLE_EQ(rig_a_section_pressure_bar(p, 62.0, 0), 0.0);
  EXPECT_DOUBLE_EQ(rig_a_section_pressure_bar(p, -p.gamma_deg, 12), p.p_max_bar);  // the pole
}

TEST(RigAPlant, DeadZoneBlocksSmallVoltages) {
  RigAPlant plant(quiet_params());
  plant.reset_to_angle(70.0);
  run(plant, 2.99, 1.0);
  EXPECT_DOUBLE_EQ(plant.valve_angle_deg(), 70.0);
  run(plant, -2.99, 1.0);
  EXPECT_DOUBLE_EQ(plant.valve_angle_deg(), 70.0);
  // At c1 the valve moves at K_m (u − c0): 002 eq. (2)
  run(plant, 3.0, 1.0);
  EXPECT_NEAR(plant.valve_angle_deg(), 70.0 + 1.71 * (3.0 - 2.72), 1e-9);
}

TEST(RigAPlant, FullVoltageSlewAndMotorLimit) {
  RigAPlant plant(quiet_params());
  plant.reset_to_angle(66.0);
  run(plant, 24.0, 0.5);  // clamped to 12 V
  EXPECT_NEAR(plant.valve_angle_deg(), 66.0 + 0.5 * 1.71 * (12.0 - 2.72), 1e-9);
  run(plant, 12.0, 10.0);
  EXPECT_DOUBLE_EQ(plant.valve_angle_deg(), 90.0);  // mechanical stop
  EXPECT_DOUBLE_EQ(plant.true_pressure_bar(), 7.0);  // check valve
  run(plant, -12.0, 10.0);
  EXPECT_DOUBLE_EQ(plant.valve_angle_deg(), 60.0);
  EXPECT_DOUBLE_EQ(plant.true_pressure_bar(), 0.0);
}

// Time at which the delayed angle seen by the output peaks (or bottoms).
double extremum_time(const std::vector<double>& t, const std::vector<double>& v, bool max) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < v.size(); ++i) {
    if (max ? v[i] > v[best] : v[i] < v[best]) best = i;
  }
  return t[best];
}

TEST(RigAPlant, DelaySwitchesWithMotorDirection) {
  RigAPlant plant(quiet_params());
  plant.reset_to_angle(68.0);
  std::vector<double> t, xd;
  auto record = [&](double u, double d) {
    const int n = static_cast<int>(std::lround(d / kDt));
    for (int i = 0; i < n; ++i) {
      plant.step(u, kDt);
      t.push_back(plant.time_s());
      xd.push_back(plant.delayed_angle_deg());
    }
  };
  // Up for 0.5 s, then reverse: the output's peak shows 0.2 s (down delay) after the reversal.
  record(12.0, 0.5);
  EXPECT_EQ(plant.motor_direction(), 1);
  EXPECT_DOUBLE_EQ(plant.current_delay_s(), 0.1);
  const double t_rev_down = plant.time_s();
  const std::size_t mark = t.size();
  record(-12.0, 0.6);
  EXPECT_EQ(plant.motor_direction(), -1);
  EXPECT_DOUBLE_EQ(plant.current_delay_s(), 0.2);
  const std::vector<double> t1(t.begin() + static_cast<long>(mark), t.end());
  const std::vector<double> x1(xd.begin() + static_cast<long>(mark), xd.end());
  EXPECT_NEAR(extremum_time(t1, x1, true) - t_rev_down, 0.2, 1.5 * kDt);
  // Reverse again: the trough shows 0.1 s (up delay) after the reversal.
  const double t_rev_up = plant.time_s();
  const std::size_t mark2 = t.size();
  record(12.0, 0.6);
  const std::vector<double> t2(t.begin() + static_cast<long>(mark2), t.end());
  const std::vector<double> x2(xd.begin() + static_cast<long>(mark2), xd.end());
  EXPECT_NEAR(extremum_time(t2, x2, false) - t_rev_up, 0.1, 1.5 * kDt);
}

TEST(RigAPlant, OutputLagsTheFirstMoveByTheUpDelay) {
  RigAPlant plant(quiet_params());
  plant.reset_to_pressure(3.0);
  const double p0 = plant.true_pressure_bar();
  EXPECT_NEAR(p0, 3.0, 1e-9);
  run(plant, 12.0, 0.099);
  EXPECT_DOUBLE_EQ(plant.true_pressure_bar(), p0);
  run(plant, 12.0, 0.01);
  EXPECT_GT(plant.true_pressure_bar(), p0);
}

TEST(RigAPlant, SectionsChangeNozzleCountFlowAndPressure) {
  RigAPlant plant(quiet_params());
  plant.reset_to_pressure(3.0);
  EXPECT_EQ(plant.open_nozzle_count(), 12);
  EXPECT_NEAR(plant.nozzle_flow_lpm(), 1.2, 1e-9);  // ISO 03 at 3 bar
  EXPECT_NEAR(plant.flow_lpm(), 14.4, 1e-9);
  plant.set_sections(0b0011);
  plant.step(0.0, kDt);
  EXPECT_EQ(plant.open_nozzle_count(), 6);
  EXPECT_GT(plant.true_pressure_bar(), 3.0);
  EXPECT_NEAR(plant.flow_lpm(), 6 * plant.nozzle_flow_lpm(), 1e-12);
  plant.set_sections(0xFFFFFFF0U);  // bits beyond the 4 sections are ignored
  plant.step(0.0, kDt);
  EXPECT_EQ(plant.open_nozzle_count(), 0);
  EXPECT_DOUBLE_EQ(plant.flow_lpm(), 0.0);
  EXPECT_LE(plant.true_pressure_bar(), 7.0);
}

// rigs.md: sim.section_switch_s ramps the open fraction linearly; the hydraulic balance sees
// Σ fraction × nozzles, and the end-position feedback changes only at the end of the travel.
TEST(RigAPlant, SectionValvesRampOverTheSwitchingTime) {
  RigAParams p = quiet_params();
  p.boom.section_switch_s = 0.5;
  RigAPlant plant(p);
  plant.reset_to_pressure(3.0);
  const double x = plant.valve_angle_deg();
  plant.set_sections(0b0001);  // 12 → 3 nozzles
  EXPECT_EQ(plant.sections(), 0b0001U);
  EXPECT_EQ(plant.section_feedback(), 0b1111U);
  run(plant, 0.0, 0.25);
  EXPECT_NEAR(plant.effective_open_nozzles(), 3.0 + 9.0 * 0.5, 1e-9);
  EXPECT_EQ(plant.open_nozzle_count(), 12);                // none fully closed yet
  EXPECT_EQ(plant.section_feedback(), 0b1111U);            // still reads the last end reached
  EXPECT_NEAR(plant.true_pressure_bar(), rig_a_section_pressure_bar(p, x, 7.5), 1e-9);
  EXPECT_NEAR(plant.flow_lpm(), 7.5 * plant.nozzle_flow_lpm(), 1e-12);
  run(plant, 0.0, 0.25 + 1e-6);
  EXPECT_NEAR(plant.effective_open_nozzles(), 3.0, 1e-9);
  EXPECT_EQ(plant.section_feedback(), 0b0001U);
  EXPECT_NEAR(plant.true_pressure_bar(), rig_a_section_pressure_bar(p, x, 3), 1e-9);
  // Reversed half-way: it goes back from where it is, and the feedback never said "open".
  plant.set_sections(0b1111);
  run(plant, 0.0, 0.1);
  plant.set_sections(0b0001);
  run(plant, 0.0, 0.05);
  EXPECT_NEAR(plant.effective_open_nozzles(), 3.0 + 9.0 * 0.1, 1e-6);
  EXPECT_EQ(plant.section_feedback(), 0b0001U);
}

TEST(RigAPlant, InstantSectionValvesByDefault) {
  RigAPlant plant(quiet_params());
  plant.reset_to_pressure(3.0);
  plant.set_sections(0b0001);
  plant.step(0.0, kDt);
  EXPECT_DOUBLE_EQ(plant.effective_open_nozzles(), 3.0);
  EXPECT_EQ(plant.section_feedback(), 0b0001U);
  RigAParams bad = quiet_params();
  bad.boom.section_switch_s = -0.1;
  EXPECT_THROW(RigAPlant{bad}, std::invalid_argument);
}

TEST(RigAPlant, HoseLagSmoothsWhenEnabled) {
  RigAParams p = quiet_params();
  p.hose_tau_s = 0.05;
  RigAPlant plant(p);
  plant.reset_to_pressure(3.0);
  plant.set_sections(0b0011);
  plant.step(0.0, kDt);
  const double after_one = plant.true_pressure_bar();
  EXPECT_GT(after_one, 3.0);
  EXPECT_LT(after_one, rig_a_section_pressure_bar(p, plant.valve_angle_deg(), 6));
  run(plant, 0.0, 1.0);
  EXPECT_NEAR(plant.true_pressure_bar(), rig_a_section_pressure_bar(p, plant.valve_angle_deg(), 6), 1e-6);
}

TEST(RigAPlant, NoiseOnlyOnTheMeasuredPressure) {
  RigAPlant plant(RigAParams{}, 7);
  plant.reset_to_pressure(3.0);
  const double p_true = plant.true_pressure_bar();
  EXPECT_NEAR(p_true, 3.0, 1e-9);
  double sum = 0.0, sq = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    plant.step(0.0, kDt);
    ASSERT_EQ(plant.true_pressure_bar(), p_true);
    const double e = plant.measured_pressure_bar() - plant.true_pressure_bar();
    sum += e;
    sq += e * e;
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sq / n - mean * mean);
  // 0.3 and 0.1 bar sines plus σ = 0.05: σ_total = √(0.3²/2 + 0.1²/2 + 0.05²) ≈ 0.229 bar
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(sd, std::sqrt(0.045 + 0.005 + 0.0025), 0.01);
}

TEST(RigAPlant, DeterministicForASeed) {
  RigAPlant a(RigAParams{}, 42), b(RigAParams{}, 42), c(RigAParams{}, 43);
  bool differs = false;
  for (int i = 0; i < 2000; ++i) {
    const double u = 8.0 * std::sin(i * 0.01);
    a.step(u, kDt);
    b.step(u, kDt);
    c.step(u, kDt);
    ASSERT_EQ(a.measured_pressure_bar(), b.measured_pressure_bar());
    ASSERT_EQ(a.true_pressure_bar(), c.true_pressure_bar());  // the seed only drives the noise
    differs = differs || a.measured_pressure_bar() != c.measured_pressure_bar();
  }
  EXPECT_TRUE(differs);
}

TEST(RigAPlant, BadInputGivesADefinedResult) {
  RigAPlant plant(quiet_params());
  plant.reset_to_angle(70.0);
  EXPECT_EQ(plant.step(12.0, 0.0), StepStatus::InvalidInput);
  EXPECT_EQ(plant.step(12.0, -1.0), StepStatus::InvalidInput);
  EXPECT_EQ(plant.step(12.0, std::nan("")), StepStatus::InvalidInput);
  EXPECT_DOUBLE_EQ(plant.time_s(), 0.0);
  EXPECT_EQ(plant.step(std::nan(""), kDt), StepStatus::InvalidInput);  // motor stops
  EXPECT_DOUBLE_EQ(plant.valve_angle_deg(), 70.0);
  EXPECT_DOUBLE_EQ(plant.time_s(), kDt);
  EXPECT_EQ(plant.step(0.0, kDt), StepStatus::Ok);
}

TEST(RigAParams, RejectsInconsistentValuesNamingTheField) {
  RigAParams p;
  p.c1_v = 2.0;  // below c0
  try {
    RigAPlant plant(p);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("RigAParams.c1_v"), std::string::npos) << e.what();
  }
  RigAParams q;
  q.boom.nozzles_per_section.clear();
  EXPECT_THROW(RigAPlant{q}, std::invalid_argument);
  RigAParams r;
  r.noise.sensor_sigma_bar = -1.0;
  EXPECT_THROW(RigAPlant{r}, std::invalid_argument);
}

}  // namespace
}  // namespace spray::sim
