#pragma once
// Test support: the rig DBC files from the source tree (SPRAY_SOURCE_DIR, set by ctest).
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "spray/can/can_frame.hpp"
#include "spray/can/dbc_parser.hpp"

namespace spray::can::test {

inline DbcDatabase load_rig_dbc(const std::string& file) {
  const char* root = std::getenv("SPRAY_SOURCE_DIR");
  return load_dbc_file(std::string(root != nullptr ? root : ".") + "/config/" + file);
}

inline CanFrame frame(uint32_t id, bool extended, std::initializer_list<uint8_t> bytes, int64_t t_ns = 0) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.dlc = static_cast<uint8_t>(bytes.size());
  std::size_t i = 0;
  for (uint8_t b : bytes) f.data[i++] = b;
  f.timestamp_ns = t_ns;
  return f;
}

inline CanFrame at(CanFrame f, int64_t t_ns) {
  f.timestamp_ns = t_ns;
  return f;
}

constexpr int64_t kMs = 1'000'000;

}  // namespace spray::can::test
