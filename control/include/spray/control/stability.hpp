#pragma once
// Stability conditions of paper 002 that are cheap to check at configuration time.
// Theorem 1 only: the LMI test of Lemma 2 / Theorem 2 needs an SDP solver and Debian ships no
// convenient C++ one, so it is not checked here (the paper reports it allows E ≈ 5.6 for law 1).
#include <optional>
#include <string>

namespace spray::control {

// 002 Theorem 1, eq. (7): the reduced dynamics ẋ = −E x(t−h) is stable for E < π/(2 h_max).
// Throws std::invalid_argument if h_max_s ≤ 0 or is not finite.
double max_stable_observer_gain(double h_max_s);

// nullopt when 0 ≤ E < π/(2 h_max); otherwise a message naming both values and the bound,
// e.g. "observer gain E = 12 violates 002 Theorem 1: E < pi/(2 h_max) = 7.854 for h_max = 0.2 s".
// Sufficient condition only: law 2 was stable up to E = 30 on the real rig (002 §6), so config
// validation may choose to warn rather than refuse.
std::optional<std::string> check_observer_gain(double e_per_s, double h_max_s);

}  // namespace spray::control
