#include "spray/dds/command_validator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "spray/dds/sample_conversion.hpp"

namespace spray::daemon {
namespace {

using Kind = OperatorCommand::Kind;

template <typename... Args>
CommandResult result(const OperatorCommand& c, bool accepted, fmt::format_string<Args...> f,
                     Args&&... args) noexcept {
  CommandResult r;
  r.sequence = c.sequence;
  r.accepted = accepted;
  try {  // format_to_n into the fixed array: no allocation; truncates long reasons
    const auto out = fmt::format_to_n(r.reason.data(), r.reason.size() - 1, f,
                                      std::forward<Args>(args)...);
    r.reason[std::min(out.size, r.reason.size() - 1)] = '\0';
  } catch (...) {
    r.reason = {};
  }
  return r;
}

bool is_bool_value(double v) { return v == 0.0 || v == 1.0; }

}  // namespace

CommandValidator::CommandValidator(CommandLimits limits) : limits_(std::move(limits)) {
  const auto& l = limits_;
  if (!(std::isfinite(l.target_rate_min_lpha) && l.target_rate_min_lpha > 0.0))
    throw std::invalid_argument("limits.target_rate_min_lpha: must be finite and > 0");
  if (!(std::isfinite(l.target_rate_max_lpha) && l.target_rate_max_lpha > l.target_rate_min_lpha))
    throw std::invalid_argument(
        "limits.target_rate_max_lpha: must be finite and > target_rate_min_lpha");
  if (!(std::isfinite(l.nozzle_pressure_min_bar) && l.nozzle_pressure_min_bar >= 0.0))
    throw std::invalid_argument("limits.nozzle_pressure_min_bar: must be finite and >= 0");
  if (!(std::isfinite(l.nozzle_pressure_max_bar) &&
        l.nozzle_pressure_max_bar > l.nozzle_pressure_min_bar))
    throw std::invalid_argument(
        "limits.nozzle_pressure_max_bar: must be finite and > nozzle_pressure_min_bar");
  if (!(std::isfinite(l.pressure_hard_limit_bar) &&
        l.pressure_hard_limit_bar >= l.nozzle_pressure_max_bar))
    throw std::invalid_argument(
        "limits.pressure_hard_limit_bar: must be finite and >= nozzle_pressure_max_bar");
  if (l.section_count > static_cast<unsigned>(kMaxSections))
    throw std::invalid_argument("limits.section_count: must be in [0, 64]");
  if (l.controllers.empty()) throw std::invalid_argument("limits.controllers: must not be empty");
  for (const auto& name : l.controllers)
    if (name.empty() || name.size() >= kNameLen)
      throw std::invalid_argument(
          fmt::format("limits.controllers: '{}' must be 1-{} characters", name, kNameLen - 1));
}

CommandResult CommandValidator::validate(const OperatorCommand& c) const noexcept {
  const auto& l = limits_;
  switch (c.kind) {
    case Kind::TargetRate:
      if (!std::isfinite(c.value)) return result(c, false, "target_rate {} L/ha is not finite", c.value);
      if (c.value < l.target_rate_min_lpha || c.value > l.target_rate_max_lpha)
        return result(c, false, "target_rate {:g} L/ha outside [{:g}, {:g}]", c.value,
                      l.target_rate_min_lpha, l.target_rate_max_lpha);
      break;
    case Kind::SprayOnOff:
      if (!is_bool_value(c.value))
        return result(c, false, "spray value {:g} must be 0 (off) or 1 (on)", c.value);
      break;
    case Kind::AutoRate:
      if (!is_bool_value(c.value))
        return result(c, false, "auto_rate value {:g} must be 0 (off) or 1 (on)", c.value);
      break;
    case Kind::ManualPressure:
      if (!std::isfinite(c.value))
        return result(c, false, "manual_pressure {} bar is not finite", c.value);
      if (c.value > l.pressure_hard_limit_bar)
        return result(c, false, "manual_pressure {:g} bar above hard limit {:g} bar", c.value,
                      l.pressure_hard_limit_bar);
      if (c.value < l.nozzle_pressure_min_bar || c.value > l.nozzle_pressure_max_bar)
        return result(c, false, "manual_pressure {:g} bar outside nozzle window [{:g}, {:g}]",
                      c.value, l.nozzle_pressure_min_bar, l.nozzle_pressure_max_bar);
      break;
    case Kind::SelectController: {
      if (c.controller[0] == '\0') return result(c, false, "controller name empty");
      if (c.controller.back() != '\0')
        return result(c, false, "controller name longer than {} characters", kNameLen - 1);
      const std::string_view name = view(c.controller);
      bool known = false;
      for (const auto& k : l.controllers) known = known || k == name;
      if (!known)
        return result(c, false, "controller '{}' unknown (known: {})", name,
                      fmt::join(l.controllers, ", "));
      break;
    }
    case Kind::Sections: {
      const SectionMask allowed = all_sections_mask(static_cast<int>(l.section_count));
      if (c.sections_mask & ~allowed)
        return result(c, false, "sections mask 0x{:x} has bits beyond {} sections",
                      c.sections_mask, l.section_count);
      break;
    }
    case Kind::SectionsAt: {  // field job: as Sections, at a time
      const SectionMask allowed = all_sections_mask(static_cast<int>(l.section_count));
      if (c.sections_mask & ~allowed)
        return result(c, false, "sections mask 0x{:x} has bits beyond {} sections",
                      c.sections_mask, l.section_count);
      break;
    }
    case Kind::TargetRateAt:
      if (!std::isfinite(c.value) || c.value < l.target_rate_min_lpha || c.value > l.target_rate_max_lpha)
        return result(c, false, "target_rate_at {:g} L/ha outside [{:g}, {:g}]", c.value,
                      l.target_rate_min_lpha, l.target_rate_max_lpha);
      break;
    default:
      return result(c, false, "command kind {} unknown", static_cast<unsigned>(c.kind));
  }
  return result(c, true, "ok");
}

}  // namespace spray::daemon
