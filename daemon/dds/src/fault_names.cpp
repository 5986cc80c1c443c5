#include "spray/dds/fault_names.hpp"

#include <fmt/format.h>

namespace spray::daemon {

std::size_t format_fault_list(uint32_t active_faults, std::span<char> out) noexcept {
  if (out.empty()) return 0;
  const std::size_t cap = out.size() - 1;  // room for the NUL
  std::size_t n = 0;
  bool truncated = false;
  auto append = [&](std::string_view s) {
    if (n + s.size() > cap) {
      truncated = true;
      return;
    }
    for (char c : s) out[n++] = c;
  };
  if (active_faults == 0) append("none");
  for (unsigned bit = 0; bit < 32 && !truncated; ++bit) {
    if ((active_faults & (1u << bit)) == 0) continue;
    if (n > 0) append(",");
    if (bit < kFaultCount) {
      append(to_string(static_cast<FaultId>(bit)));
    } else {
      std::array<char, 16> tmp{};
      const auto r = fmt::format_to_n(tmp.data(), tmp.size(), "fault_{}", bit);
      append(std::string_view(tmp.data(), r.size));
    }
  }
  if (truncated) {
    n = cap >= 3 ? cap - 3 : 0;
    for (std::size_t i = 0; i < 3 && n < cap; ++i) out[n++] = '.';
  }
  out[n] = '\0';
  return n;
}

}  // namespace spray::daemon
