// TOML text -> the configuration path of `spray-rigd --check-config` (daemon_app.cpp run_daemon:
// ConfigDocument, the --set overrides, load_rig_config, load_dbc_file, ControllerBank), through
// the public headers config_document.hpp and rig_config.hpp.
//
// The input is the config file. Comment lines "#set dotted.key=value" are also applied as
// --set overrides (they are TOML comments, so the document parses the same with or without
// them). The document is named <source>/config/fuzz-input.toml, so `dbc = "rig-a.dbc"` finds the
// shipped DBC files as it does for config/rig-a.toml.
//
// Expected (a configuration error, as documented): ConfigError from parse / apply_override /
// load_rig_config, DbcError from the DBC file, std::invalid_argument from ControllerBank.
// A finding: any other exception (load_rig_config promises ConfigError "file:line:column: key:
// message" for every problem), a ConfigError whose location is not "<file>:line:col" or
// "--set key", a crash or a sanitizer report.
//
// Two deliberate differences from the daemon, both to keep the fuzzer fast and safe:
//  - the DBC is read only if it is a regular file under 1 MB (a fuzzed `dbc = "/dev/zero"` would
//    read forever; that is the operator's choice of path, not a parser bug);
//  - fuzzy-pid (fuzzylite computes its surfaces for about 2 s) is built only when
//    SPRAY_FUZZ_BUILD_FUZZY=1; otherwise a config whose active law is fuzzy-pid stops after
//    load_rig_config and preload is ignored.
// With SPRAY_FUZZ_STRICT_START=1 the harness also builds what the daemon builds next at start-up
// (the device codecs of RigIo and the DDS CommandValidator) and reports a configuration that
// --check-config accepts but start-up refuses.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <toml++/toml.h>
#include <vector>

#include "fuzz_support.hpp"
#include "spray/can/dbc_parser.hpp"
#include "spray/can/devices/ground_speed.hpp"
#include "spray/can/devices/pressure_transducer.hpp"
#include "spray/can/devices/rig_status.hpp"
#include "spray/can/devices/section_valves.hpp"
#include "spray/can/devices/valve_node.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/controller_bank.hpp"
#include "spray/daemon/daemon_app.hpp"
#include "spray/daemon/rig_config.hpp"
#include "spray/dds/command_validator.hpp"

namespace {

using namespace spray;
using daemon::ConfigError;
using fuzz::finding;
constexpr const char* kHarness = "fuzz_rig_config";

bool env_on(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr && v[0] == '1';
}

const std::string& source_name() {
  static const std::string s = fuzz::source_dir() + "/config/fuzz-input.toml";
  return s;
}

// Every ConfigError names where: "file:line:col" (or the file alone when it cannot be read) or
// "--set key".
void check_location(const ConfigError& e) {
  const std::string& loc = e.location();
  const bool in_file = fuzz::starts_with(loc, source_name() + ":") &&
                       loc.find_first_not_of("0123456789:", source_name().size()) == std::string::npos &&
                       loc.size() > source_name().size() + 3;
  if (!in_file && !fuzz::starts_with(loc, "--set"))
    finding(kHarness, "ConfigError without a file:line:col or --set location: '" + loc + "': " + e.what());
}

// No key the daemon reads has a '.' or '[' in one segment, so an accepted document holding such a
// (quoted) key accepted a key nobody read: "unknown keys are errors" (config_document.hpp).
std::string odd_key(const toml::node& n) {
  if (const toml::table* t = n.as_table()) {
    for (auto&& [k, v] : *t) {
      if (k.str().find_first_of(".[]") != std::string_view::npos) return std::string(k.str());
      if (auto inner = odd_key(v); !inner.empty()) return inner;
    }
  } else if (const toml::array* a = n.as_array()) {
    for (const auto& e : *a)
      if (auto inner = odd_key(e); !inner.empty()) return inner;
  }
  return {};
}

// What the daemon builds from the configuration after --check-config's stage (rig_io.cpp and
// daemon_app.cpp's command_limits), to compare their verdict with --check-config's.
void start_up(const daemon::RigConfig& cfg, const can::DbcDatabase& db, const daemon::ControllerBank& bank) {
  can::PressureTransducer p(db, cfg.io.pressure);
  can::GroundSpeed s(db, cfg.io.speed);
  can::ValveNode v(db, cfg.io.valve);
  can::SectionValves sv(db, cfg.io.sections);
  if (cfg.io.send_status) can::RigStatusCodec st(db, cfg.io.status);
  if (cfg.dds.enabled) {
    daemon::CommandValidator validator(daemon::command_limits(cfg, bank));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size > 256 * 1024) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> sets;
  for (std::size_t pos = 0; pos < text.size();) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    if (fuzz::starts_with(line, "#set ")) sets.emplace_back(line.substr(5));
    pos = end + 1;
  }

  // --- ConfigDocument::load_file + --set, as run_daemon does ---------------------------------
  std::optional<daemon::ConfigDocument> doc;
  try {
    doc.emplace(daemon::ConfigDocument::parse(text, source_name()));
    for (const auto& s : sets) doc->apply_override(s);
  } catch (const ConfigError& e) {
    check_location(e);
    if (fuzz::verbose()) std::fprintf(stderr, "  document: %s\n", e.what());
    return 0;
  } catch (const std::exception& e) {
    fuzz::undocumented(kHarness, "ConfigDocument::parse/apply_override", e);
  }

  // --- load_rig_config: every key bound, unknown keys rejected ---------------------------------
  daemon::RigConfig cfg;
  try {
    cfg = daemon::load_rig_config(*doc);
  } catch (const ConfigError& e) {
    check_location(e);
    if (fuzz::verbose()) std::fprintf(stderr, "  load_rig_config: %s\n", e.what());
    return 0;
  } catch (const std::exception& e) {
    fuzz::undocumented(kHarness, "load_rig_config", e);
  }
  if (cfg.source != source_name()) finding(kHarness, "RigConfig::source is not the document's name");
  try {
    if (const std::string k = odd_key(toml::parse(text)); !k.empty())
      finding(kHarness, "load_rig_config accepted the quoted key \"" + k + "\", which no code reads");
  } catch (const toml::parse_error&) {
    finding(kHarness, "toml++ refuses a document ConfigDocument parsed");
  }

  // --- load_dbc_file(cfg.dbc_path) -------------------------------------------------------------
  std::error_code ec;
  const auto dbc_size = std::filesystem::file_size(cfg.dbc_path, ec);
  if (ec || !std::filesystem::is_regular_file(cfg.dbc_path, ec) || dbc_size > (1U << 20)) return 0;
  can::DbcDatabase db;
  try {
    db = can::load_dbc_file(cfg.dbc_path);
  } catch (const can::DbcError& e) {
    if (fuzz::verbose()) std::fprintf(stderr, "  dbc: %s\n", e.what());
    return 0;
  } catch (const std::exception& e) {
    fuzz::undocumented(kHarness, "load_dbc_file", e);
  }

  // --- ControllerBank, as run_daemon builds it ---------------------------------------------------
  const bool fuzzy = env_on("SPRAY_FUZZ_BUILD_FUZZY");
  if (!fuzzy && cfg.controllers.active == "fuzzy-pid") return 0;
  const control::OutputKind actuator = cfg.loop.actuator == daemon::ActuatorKind::TimeProportioning
                                           ? control::OutputKind::AperturePercent
                                           : control::OutputKind::MotorVoltage;
  std::optional<daemon::ControllerBank> bank;
  try {
    bank.emplace(cfg.controllers, actuator, fuzzy && cfg.fuzzy_preload);
  } catch (const std::invalid_argument& e) {
    if (fuzz::verbose()) std::fprintf(stderr, "  ControllerBank: %s\n", e.what());
    return 0;  // documented: the active law cannot be built for this actuator
  } catch (const std::exception& e) {
    fuzz::undocumented(kHarness, "ControllerBank", e);
  }
  // Here spray-rigd --check-config prints "OK".
  if (fuzz::verbose()) std::fprintf(stderr, "  OK: rig %s, controller %s\n", cfg.rig_name.c_str(), cfg.controllers.active.c_str());
  if (bank->active().name() != cfg.controllers.active || bank->active().output_kind() != actuator)
    finding(kHarness, "the active law is not the configured one, or does not fit the actuator");

  if (!env_on("SPRAY_FUZZ_STRICT_START")) return 0;
  try {
    start_up(cfg, db, *bank);
  } catch (const std::invalid_argument& e) {
    finding(kHarness, std::string("--check-config accepts this configuration, start-up refuses it: ") + e.what());
  } catch (const std::exception& e) {
    fuzz::undocumented(kHarness, "start-up (devices, CommandValidator)", e);
  }
  return 0;
}
