#include "spray/dashboard/command_request.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace spray::dashboard {
namespace {

using Kind = daemon::OperatorCommand::Kind;
constexpr const char* kKeys =
    "target_rate_lpha, spray_on, sections_mask, manual_pressure_bar, auto_rate, controller";

[[noreturn]] void fail(const std::string& msg) { throw std::invalid_argument(msg); }

// 64 sections do not fit a JavaScript number (53 bits), so the page sends a hex string.
daemon::SectionMask section_mask(const nlohmann::json& v) {
  constexpr const char* kMsg = "sections_mask: must be an integer in [0, 18446744073709551615] or a \"0x\" hex string";
  if (v.is_number_unsigned()) return v.get<uint64_t>();
  if (v.is_number_integer() && v.get<int64_t>() >= 0) return static_cast<uint64_t>(v.get<int64_t>());
  if (!v.is_string()) fail(kMsg);
  const std::string& s = v.get_ref<const std::string&>();
  if (s.size() < 3 || s.size() > 18 || s[0] != '0' || (s[1] != 'x' && s[1] != 'X')) fail(kMsg);
  uint64_t m = 0;
  const char* end = s.data() + s.size();
  const auto [p, ec] = std::from_chars(s.data() + 2, end, m, 16);
  if (ec != std::errc{} || p != end) fail(kMsg);
  return m;
}

double number(const nlohmann::json& v, const char* key) {
  if (!v.is_number()) fail(fmt::format("{}: must be a number", key));
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(fmt::format("{}: must be finite", key));
  return x;
}

double flag(const nlohmann::json& v, const char* key) {
  if (!v.is_boolean()) fail(fmt::format("{}: must be true or false", key));
  return v.get<bool>() ? 1.0 : 0.0;
}

}  // namespace

daemon::OperatorCommand parse_command_request(std::string_view body) {
  const nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  if (j.is_discarded()) fail("body: not valid JSON");
  if (!j.is_object()) fail("body: must be a JSON object");
  if (j.size() != 1) fail(fmt::format("body: must have exactly one of {}", kKeys));
  // Not a structured binding over j.items(): its proxy is a temporary (ASan: use after scope).
  const auto it = j.begin();
  const std::string& key = it.key();
  const nlohmann::json& v = it.value();
  daemon::OperatorCommand c;
  if (key == "target_rate_lpha") {
    c.kind = Kind::TargetRate;
    c.value = number(v, "target_rate_lpha");
  } else if (key == "spray_on") {
    c.kind = Kind::SprayOnOff;
    c.value = flag(v, "spray_on");
  } else if (key == "manual_pressure_bar") {
    c.kind = Kind::ManualPressure;
    c.value = number(v, "manual_pressure_bar");
  } else if (key == "auto_rate") {
    c.kind = Kind::AutoRate;
    c.value = flag(v, "auto_rate");
  } else if (key == "sections_mask") {
    c.kind = Kind::Sections;
    c.sections_mask = section_mask(v);
  } else if (key == "controller") {
    c.kind = Kind::SelectController;
    if (!v.is_string()) fail("controller: must be a string");
    const auto& name = v.get_ref<const std::string&>();
    if (name.empty() || name.size() >= c.controller.size())
      fail(fmt::format("controller: name must be 1-{} characters", c.controller.size() - 1));
    name.copy(c.controller.data(), name.size());
  } else {
    fail(fmt::format("body: unknown field '{}' (one of {})", key, kKeys));
  }
  return c;
}

}  // namespace spray::dashboard
