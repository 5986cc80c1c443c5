#include "spray/daemon/controller_bank.hpp"

#include <stdexcept>

namespace spray::daemon {
namespace {

std::size_t index_of(std::string_view name) {
  for (std::size_t i = 0; i < kControllerNames.size(); ++i)
    if (kControllerNames[i] == name) return i;
  return kControllerNames.size();
}

std::unique_ptr<control::PressureController> build(std::size_t i, const ControllersConfig& c) {
  switch (i) {
    case 0: return std::make_unique<control::PiController>(c.pi);
    case 1: return std::make_unique<control::SplitPiController>(c.pi_split);
    case 2: return std::make_unique<control::GainScheduledController>(c.gain_scheduled);
    case 3: return std::make_unique<control::FuzzyPid>(c.fuzzy_pid);
    case 4: return std::make_unique<control::PidController>(c.pid);
    case 5: return std::make_unique<control::SlidingModeLaw1>(c.smc1);
    case 6: return std::make_unique<control::SlidingModeLaw2>(c.smc2);
    default: return nullptr;
  }
}

control::OutputKind declared_kind(std::size_t i, const ControllersConfig& c) {
  switch (i) {
    case 0: return c.pi.output_kind;
    case 1: return c.pi_split.output_kind;
    case 2: return c.gain_scheduled.output_kind;
    case 3: return c.fuzzy_pid.output_kind;
    case 4: return c.pid.output_kind;
    default: return control::OutputKind::MotorVoltage;  // the sliding-mode laws
  }
}

}  // namespace

ControllerBank::ControllerBank(const ControllersConfig& config, control::OutputKind actuator,
                               bool build_fuzzy) {
  const std::size_t want = index_of(config.active);
  if (want == kControllerNames.size())
    throw std::invalid_argument("controller.active: unknown controller '" + config.active + "'");
  for (std::size_t i = 0; i < kControllerNames.size(); ++i) {
    if (declared_kind(i, config) != actuator) {
      if (i == want)
        throw std::invalid_argument(
            "controller.active: '" + config.active + "' outputs " +
            (declared_kind(i, config) == control::OutputKind::MotorVoltage ? "a motor voltage"
                                                                           : "an aperture") +
            ", which does not fit this rig's actuator.kind");
      continue;
    }
    if (kControllerNames[i] == "fuzzy-pid" && !build_fuzzy && i != want) continue;
    laws_[i] = build(i, config);
  }
  active_ = want;
}

std::string_view ControllerBank::select(std::string_view name) noexcept {
  const std::size_t i = index_of(name);
  if (i == kControllerNames.size()) return "unknown controller";
  if (!laws_[i])
    return kControllerNames[i] == "fuzzy-pid"
               ? "fuzzy-pid not preloaded (set controller.fuzzy_pid.preload = true)"
               : "controller not available for this rig's actuator";
  active_ = i;
  return {};
}

bool ControllerBank::available(std::string_view name) const noexcept {
  const std::size_t i = index_of(name);
  return i < kControllerNames.size() && laws_[i] != nullptr;
}

std::vector<std::string> ControllerBank::available_names() const {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < kControllerNames.size(); ++i)
    if (laws_[i]) out.emplace_back(kControllerNames[i]);
  return out;
}

}  // namespace spray::daemon
