#pragma once
// Files of the source tree for tests that run spray-rigd as a process.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace spray::test {

// $SPRAY_SOURCE_DIR (set by ctest) or the tree the test was built from.
inline std::filesystem::path source_dir() {
  if (const char* s = std::getenv("SPRAY_SOURCE_DIR")) return s;
  return SPRAY_TEST_SOURCE_DIR;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace spray::test
