#pragma once
// Every pressure law the rig can run, built once at start-up so that switching laws at run time
// (DDS Command) never allocates. Laws whose output does not fit the rig's actuator are not built,
// and selecting one is refused with a reason.
#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "spray/control/classic_controllers.hpp"
#include "spray/control/fuzzy_pid.hpp"
#include "spray/control/pressure_controller.hpp"
#include "spray/control/sliding_mode.hpp"

namespace spray::daemon {

inline constexpr std::array<std::string_view, 7> kControllerNames = {
    "pi", "pi-split", "gain-scheduled", "fuzzy-pid", "pid", "smc1", "smc2"};

struct ControllersConfig {
  std::string active = "smc2";
  control::PiControllerParams pi{};
  control::SplitPiControllerParams pi_split{};
  control::GainScheduledControllerParams gain_scheduled{};
  control::FuzzyPidParams fuzzy_pid{};
  control::PidControllerParams pid{};
  control::SlidingModeParams smc1{};
  control::SlidingModeParams smc2{};
};

class ControllerBank {
 public:
  // Builds every law whose output kind matches `actuator`; throws std::invalid_argument when
  // the active one cannot be built for it.
  // The fuzzy PID's surfaces take seconds to compute with fuzzylite: it is built only when
  // build_fuzzy is set (it is, whenever it is the active law).
  ControllerBank(const ControllersConfig& config, control::OutputKind actuator,
                 bool build_fuzzy = true);

  control::PressureController& active() noexcept { return *laws_[active_]; }
  const control::PressureController& active() const noexcept { return *laws_[active_]; }
  std::size_t active_index() const noexcept { return active_; }
  // Empty string on success, else the reason (no allocation on success; the reason is static).
  std::string_view select(std::string_view name) noexcept;
  bool available(std::string_view name) const noexcept;
  std::vector<std::string> available_names() const;

 private:
  std::array<std::unique_ptr<control::PressureController>, kControllerNames.size()> laws_{};
  std::size_t active_ = 0;
};

}  // namespace spray::daemon
