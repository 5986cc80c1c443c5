#pragma once
// Ziegler–Nichols tuning rules. Pure functions, configuration time: throw std::invalid_argument
// naming the parameter.
#include "spray/control/fopdt_identification.hpp"
#include "spray/control/pid.hpp"

namespace spray::control {

enum class ControllerType { P, PI, PID };

// Open-loop (reaction-curve) rules, 000 Table 1, from the FOPDT k, τ, t_r:
//   P:  Kp = τ/(k·t_r);    PI: Kp = 0.9·τ/(k·t_r), Ti = 3.33·t_r;
//   PID: Kp = 1.2·τ/(k·t_r), Ti = 2·t_r, Td = 0.5·t_r.   A negative k gives a negative Kp.
PidGains ziegler_nichols_open_loop(const FopdtModel& model, ControllerType type);

// Closed-loop (ultimate-gain) rules used by 001 §3.2, from the critical gain Kcr and period Tcr:
//   P: 0.5·Kcr;  PI: 0.45·Kcr, Tcr/1.2;  PID: 0.6·Kcr, Tcr/2, Tcr/8.
PidGains ziegler_nichols_closed_loop(double k_critical, double t_critical_s, ControllerType type);

}  // namespace spray::control
