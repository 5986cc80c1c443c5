#include "spray/telemetry_tool/command_parse.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::daemon {
namespace {

double parse_number(std::string_view kind, std::string_view v) {
  double x = 0;
  const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (ec != std::errc{} || p != v.data() + v.size() || !std::isfinite(x))
    throw std::invalid_argument(fmt::format("--send {}: '{}' is not a number", kind, v));
  return x;
}

double parse_on_off(std::string_view kind, std::string_view v) {
  if (v == "on" || v == "1" || v == "true") return 1.0;
  if (v == "off" || v == "0" || v == "false") return 0.0;
  throw std::invalid_argument(fmt::format("--send {}: '{}' must be on or off", kind, v));
}

uint64_t parse_mask(std::string_view kind, std::string_view v) {
  int base = 10;
  std::string_view digits = v;
  if (v.starts_with("0x") || v.starts_with("0X")) {
    base = 16;
    digits.remove_prefix(2);
  } else if (v.starts_with("0b") || v.starts_with("0B")) {
    base = 2;
    digits.remove_prefix(2);
  }
  uint64_t mask = 0;
  const auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), mask, base);
  if (digits.empty() || ec != std::errc{} || p != digits.data() + digits.size())
    throw std::invalid_argument(
        fmt::format("--send {}: '{}' is not a mask (decimal, 0x.. or 0b..)", kind, v));
  return mask;
}

}  // namespace

OperatorCommand parse_command(std::string_view kind, std::string_view value) {
  using Kind = OperatorCommand::Kind;
  OperatorCommand c;
  if (kind == "target-rate") {
    c.kind = Kind::TargetRate;
    c.value = parse_number(kind, value);
  } else if (kind == "spray") {
    c.kind = Kind::SprayOnOff;
    c.value = parse_on_off(kind, value);
  } else if (kind == "controller") {
    c.kind = Kind::SelectController;
    if (value.empty() || value.size() >= c.controller.size())
      throw std::invalid_argument(fmt::format("--send controller: name must be 1-{} characters",
                                              c.controller.size() - 1));
    value.copy(c.controller.data(), value.size());
  } else if (kind == "manual-pressure") {
    c.kind = Kind::ManualPressure;
    c.value = parse_number(kind, value);
  } else if (kind == "auto-rate") {
    c.kind = Kind::AutoRate;
    c.value = parse_on_off(kind, value);
  } else if (kind == "sections") {
    c.kind = Kind::Sections;
    c.sections_mask = parse_mask(kind, value);
  } else {
    throw std::invalid_argument(fmt::format(
        "--send: unknown kind '{}' (target-rate, spray, controller, manual-pressure, auto-rate, "
        "sections)",
        kind));
  }
  return c;
}

}  // namespace spray::daemon
