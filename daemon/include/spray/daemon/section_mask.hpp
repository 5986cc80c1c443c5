#pragma once
// The boom's sections as one word, bit i = section i + 1. 64 is what one 8-byte CAN mask frame
// carries (SectionCommand / SectionFeedback in config/*.dbc).
#include <cstdint>

namespace spray::daemon {

using SectionMask = uint64_t;
inline constexpr int kMaxSections = 64;

constexpr SectionMask all_sections_mask(int count) noexcept {
  return count <= 0 ? 0 : count >= kMaxSections ? ~SectionMask{0} : (SectionMask{1} << count) - 1U;
}

}  // namespace spray::daemon
