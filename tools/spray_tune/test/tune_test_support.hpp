#pragma once
// Shared by the end-to-end tests: the source tree, a scratch directory, and an independent
// reading of a TOML fragment (toml++'s own printing) into spray-rigd --set overrides.
#include <filesystem>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <toml++/toml.h>

#include "spray/daemon/config_document.hpp"
#include "spray/daemon/rig_config.hpp"

namespace spray::tune::test {

inline std::string source_path(const std::string& rel) {
  return (std::filesystem::path(SPRAY_TEST_SOURCE_DIR) / rel).string();
}

inline std::string scratch_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("spray_tune_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d.string();
}

inline void flatten(const toml::table& t, const std::string& prefix, std::vector<std::string>& out) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = v.as_table()) {
      flatten(*sub, key, out);
    } else {
      std::ostringstream o;
      if (const auto* a = v.as_array()) o << *a;
      else v.visit([&](const auto& n) { o << n; });
      out.push_back(key + "=" + o.str());
    }
  }
}

// The fragment file as --set overrides, read by toml++ (not by the tool's own writer).
inline std::vector<std::string> overrides_from_toml_file(const std::string& path) {
  const toml::table t = toml::parse_file(path);
  std::vector<std::string> out;
  flatten(t, "", out);
  return out;
}

inline daemon::RigConfig load_with(const std::string& config, const std::vector<std::string>& sets) {
  auto doc = daemon::ConfigDocument::load_file(config);
  for (const auto& s : sets) doc.apply_override(s);
  return daemon::load_rig_config(doc);
}

}  // namespace spray::tune::test
