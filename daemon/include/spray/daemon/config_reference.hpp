#pragma once
// The configuration reference (docs/configuration.md), generated from the code: every key that
// load_rig_config() reads from the shipped configs, with the type, default and allowed values
// the read itself declares (KeyUse), and the unit and one-line meaning of key_meanings().
// Regenerate with `cmake --build build --target config-reference`; the test
// config_reference.up_to_date fails when the committed page differs.
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "spray/daemon/config_document.hpp"

namespace spray::daemon {

struct KeyMeaning {
  std::string_view path;     // as KeyUse::path ("sections[].width_m")
  std::string_view meaning;  // one line: what the value is for
  std::string_view unit;     // empty: derived from the key's suffix (_ms, _bar, ...) or none
};

// config_key_meanings.cpp: one entry per key, in the order of the shipped rig-a.toml.
std::span<const KeyMeaning> key_meanings();

// "ms" for "stale_after_ms", "bar" for "p_min_bar", ... ; empty when the name carries no unit.
std::string unit_from_key_name(std::string_view path);

struct ConfigReference {
  std::vector<KeyUse> keys;            // union over the files, first file's defaults first
  std::vector<std::string> files;      // the configs it was read from (file names)
};

// Loads every rig-*.toml of `config_dir` (sorted) with load_rig_config and merges what was read.
ConfigReference collect_config_reference(const std::string& config_dir);

std::string config_reference_markdown(const ConfigReference& ref);

// Keys read but without a meaning, and meanings of keys nobody reads.
std::vector<std::string> keys_without_meaning(const ConfigReference& ref);
std::vector<std::string> meanings_without_key(const ConfigReference& ref);

}  // namespace spray::daemon
