#pragma once
// First-order-plus-dead-time model G(s) = k·e^(−t_r·s)/(τ·s + 1) identified from a recorded
// open-loop step (000 "reaction curve method", Fig. 4). Pure functions over spans, for the
// tuning tool: configuration-time code (allocates, throws std::invalid_argument on bad data).
#include <limits>
#include <span>

namespace spray::control {

struct FopdtModel {
  double k = std::numeric_limits<double>::quiet_NaN();        // static gain [output / input], e.g. bar/%
  double tau_s = std::numeric_limits<double>::quiet_NaN();    // time constant τ
  double delay_s = std::numeric_limits<double>::quiet_NaN();  // dead time t_r
};

enum class FopdtMethod {
  TangentAnd63,  // t_r where the steepest tangent leaves the initial value; τ from the 63 % time (000 Fig. 4)
  TwoPoint28And63  // Smith: t28 = t_r + τ/3, t63 = t_r + τ → τ = 1.5·(t63 − t28)
};

struct FopdtIdentificationParams {
  FopdtMethod method = FopdtMethod::TangentAnd63;
  // Zero-phase (forward–backward) first-order pre-filter of y; 0 = none. Zero-phase, so it
  // smooths the pump noise without shifting the crossing times. Keep it ≪ τ.
  double prefilter_time_constant_s = 0.05;
  double final_window_fraction = 0.1;  // tail share of the record averaged for the final values
  // Tangent method: the slope is a secant over ±this; 0 = min(2·pre-filter τ, 5 % of t63 − t_step).
  double tangent_half_window_s = 0.0;
};

struct FopdtIdentification {
  FopdtModel model;
  double t_step_s = 0.0;            // time of the input step
  double u_initial = 0.0, u_final = 0.0;
  double y_initial = 0.0, y_final = 0.0;
  double t28_s = 0.0, t63_s = 0.0;  // crossing times after the step
};

// t strictly increasing, u and y the same length (≥ 10 samples), one step in u, y settled at
// the end. Throws std::invalid_argument naming what is wrong with the data.
FopdtIdentification identify_fopdt(std::span<const double> t_s, std::span<const double> u,
                                   std::span<const double> y, const FopdtIdentificationParams& params = {});

// Step response of the model (for tests and for plotting the fit): y0 + k·Δu·(1 − e^(−(t−t_r)/τ)).
double fopdt_step_response(const FopdtModel& m, double t_since_step_s, double du, double y0) noexcept;

}  // namespace spray::control
