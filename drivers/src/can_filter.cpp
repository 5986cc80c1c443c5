#include "spray/can/can_filter.hpp"

#include <stdexcept>
#include <string>

namespace spray::can {

void validate_filter(const CanFilter& filter, const char* what) {
  const uint32_t limit = filter.extended ? kExtIdMask : kStdIdMask;
  const char* kind = filter.extended ? "29-bit" : "11-bit";
  if ((filter.id & ~limit) != 0U) {
    throw std::invalid_argument(std::string(what) + ": id " + std::to_string(filter.id) +
                                " (decimal) does not fit a " + kind + " identifier");
  }
  if ((filter.mask & ~limit) != 0U) {
    throw std::invalid_argument(std::string(what) + ": mask " + std::to_string(filter.mask) +
                                " (decimal) has bits outside a " + kind + " identifier");
  }
}

bool passes_filters(std::span<const CanFilter> filters, const CanFrame& frame) {
  if (filters.empty()) {
    return true;
  }
  for (const auto& f : filters) {
    if (f.matches(frame)) {
      return true;
    }
  }
  return false;
}

}  // namespace spray::can
