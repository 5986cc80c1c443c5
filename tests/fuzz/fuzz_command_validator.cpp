// Bytes -> operator commands -> CommandValidator::validate (daemon/dds/include/spray/dds/
// command_validator.hpp), the gate between the DDS Command topic and the loop. Commands come
// either as the IDL sample the DDS reader delivers (spray_rig_Command through from_dds, as
// dds_bridge.cpp does) or as the plain OperatorCommand (the scenario player's path).
//
// Input: byte 0 picks the limits: 0 rig-a, 1 rig-b (built as run_daemon builds them from the
// shipped config/rig-*.toml), otherwise fuzzed limits (5 doubles, the section count, up to 8
// controller names; the constructor's std::invalid_argument for inconsistent limits is
// documented and ends the input). Then 45-byte commands:
//   [0..3] kind (int32: the IDL enum's wire value; its low byte for the plain struct)
//   [4] bit 0: as a DDS sample  [5..8] sequence  [9..16] value (a double, any bits)
//   [17..20] sections mask  [21..44] controller name (24 chars, not necessarily terminated)
// Contracts checked beyond "no crash, no sanitizer report": validate never throws (noexcept:
// a throw would terminate), echoes the sequence, the reason is a terminated string, "ok" iff
// accepted, and an accepted command is within the limits; from_dds/to_dds keep every field.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/controller_bank.hpp"
#include "spray/daemon/daemon_app.hpp"
#include "spray/daemon/rig_config.hpp"
#include "spray/dds/command_validator.hpp"
#include "spray/dds/sample_conversion.hpp"

namespace {

using namespace spray::daemon;
using spray::fuzz::finding;
using Kind = OperatorCommand::Kind;
constexpr const char* kHarness = "fuzz_command_validator";
constexpr std::size_t kRecord = 45;

// The daemon's command_limits() for a shipped configuration.
CommandLimits shipped_limits(const std::string& file) {
  const auto doc = ConfigDocument::load_file(spray::fuzz::source_dir() + "/config/" + file);
  const RigConfig c = load_rig_config(doc);
  const ControllerBank bank(c.controllers,
                            c.loop.actuator == ActuatorKind::TimeProportioning ? spray::control::OutputKind::AperturePercent
                                                                               : spray::control::OutputKind::MotorVoltage,
                            false);
  return command_limits(c, bank);
}

const std::array<CommandValidator, 2>& shipped() {
  static const std::array<CommandValidator, 2> v = [] {
    try {
      return std::array<CommandValidator, 2>{CommandValidator(shipped_limits("rig-a.toml")),
                                             CommandValidator(shipped_limits("rig-b.toml"))};
    } catch (const std::exception& e) {
      finding(kHarness, std::string("cannot build the shipped limits: ") + e.what());
    }
  }();
  return v;
}

std::string_view reason_of(const CommandResult& r) {
  const auto* end = static_cast<const char*>(std::memchr(r.reason.data(), '\0', r.reason.size()));
  if (end == nullptr) finding(kHarness, "CommandResult::reason is not NUL-terminated");
  return {r.reason.data(), static_cast<std::size_t>(end - r.reason.data())};
}

void check(const CommandValidator& v, const OperatorCommand& c) {
  const CommandResult r = v.validate(c);
  const std::string_view why = reason_of(r);
  if (r.sequence != c.sequence) finding(kHarness, "the result does not echo the sequence");
  if (r.accepted != (why == "ok")) finding(kHarness, "accepted=" + std::to_string(r.accepted) + " with reason '" + std::string(why) + "'");
  if (!r.accepted && why.empty()) finding(kHarness, "rejected without a reason");
  if (!r.accepted) return;
  const CommandLimits& l = v.limits();
  const auto bad = [&](const char* what) {
    finding(kHarness, std::string("accepted ") + what + ": kind " + std::to_string(static_cast<unsigned>(c.kind)) +
                          " value " + std::to_string(c.value) + " mask " + std::to_string(c.sections_mask));
  };
  switch (c.kind) {
    case Kind::TargetRate:
      if (!(c.value >= l.target_rate_min_lpha && c.value <= l.target_rate_max_lpha)) bad("a target rate outside the limits");
      break;
    case Kind::ManualPressure:
      if (!(c.value >= l.nozzle_pressure_min_bar && c.value <= l.nozzle_pressure_max_bar &&
            c.value <= l.pressure_hard_limit_bar))
        bad("a manual pressure outside the nozzle window");
      break;
    case Kind::SprayOnOff:
    case Kind::AutoRate:
      if (c.value != 0.0 && c.value != 1.0) bad("an on/off value that is neither 0 nor 1");
      break;
    case Kind::Sections:
      if (l.section_count < 32 && (c.sections_mask >> l.section_count) != 0) bad("a sections mask beyond the sections");
      break;
    case Kind::SelectController: {
      const std::string_view name = view(c.controller);
      bool known = false;
      for (const auto& k : l.controllers) known = known || k == name;
      if (!known || c.controller.back() != '\0') bad("an unknown controller");
      break;
    }
    case Kind::TargetRateAt:  // field job: as TargetRate, at a time
      if (!(c.value >= l.target_rate_min_lpha && c.value <= l.target_rate_max_lpha)) bad("a timed target rate outside the limits");
      break;
    case Kind::SectionsAt:
      if (l.section_count < 32 && (c.sections_mask >> l.section_count) != 0) bad("a timed sections mask beyond the sections");
      break;
    default:
      bad("an unknown command kind");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size < 1 || size > 64 * 1024) return 0;
  spray::fuzz::ByteReader in(data, size);
  const uint8_t mode = in.u8();
  std::optional<CommandValidator> own;
  const CommandValidator* v = nullptr;
  if (mode < 2) {
    v = &shipped()[mode];
  } else {
    CommandLimits l{};
    l.target_rate_min_lpha = in.f64();
    l.target_rate_max_lpha = in.f64();
    l.nozzle_pressure_min_bar = in.f64();
    l.nozzle_pressure_max_bar = in.f64();
    l.pressure_hard_limit_bar = in.f64();
    l.section_count = in.u8();
    const unsigned n = in.u8() % 9;
    for (unsigned i = 0; i < n; ++i) {
      std::string name(in.u8() % 32, '\0');
      in.bytes(name.data(), name.size());
      l.controllers.push_back(std::move(name));
    }
    try {
      own.emplace(l);
    } catch (const std::invalid_argument&) {
      return 0;  // documented: inconsistent limits
    } catch (const std::exception& e) {
      spray::fuzz::undocumented(kHarness, "CommandValidator", e);
    }
    v = &*own;
  }

  while (in.remaining() >= kRecord) {
    const auto wire_kind = static_cast<int32_t>(in.u32());
    const bool as_sample = (in.u8() & 1U) != 0;
    OperatorCommand c;
    c.sequence = in.u32();
    c.value = in.f64();
    c.sections_mask = in.u32();
    ShortName name{};
    in.bytes(name.data(), name.size());
    if (as_sample) {
      // What the DDS reader hands over: any int32 in the enum field (a peer with another IDL;
      // written as bytes, since a C enum holding a value beyond its enumerators' range is UB to
      // load in C++), a name that may fill all 24 chars without a terminator (char[24]).
      spray_rig_Command s{};
      static_assert(sizeof s.kind == sizeof wire_kind);
      std::memcpy(&s.kind, &wire_kind, sizeof wire_kind);
      s.sequence_no = c.sequence;
      s.value = c.value;
      s.sections_mask = c.sections_mask;
      std::memcpy(s.controller, name.data(), sizeof s.controller);
      OperatorCommand from{};
      spray::daemon::from_dds(s, from);
      const std::string_view sent = spray::daemon::bounded_view(s.controller, sizeof s.controller);
      const int32_t want_kind = wire_kind >= 0 && wire_kind <= 255 ? wire_kind : 255;
      if (static_cast<int32_t>(from.kind) != want_kind || from.sequence != c.sequence ||
          std::memcmp(&from.value, &c.value, sizeof c.value) != 0 || from.sections_mask != c.sections_mask ||
          from.controller.back() != '\0' || view(from.controller) != sent.substr(0, kNameLen - 1))
        finding(kHarness, "from_dds changed a field of the command");
      check(*v, from);
      // And back, for the kinds the IDL lists: what spray-telemetry --send publishes.
      if (wire_kind >= 0 && wire_kind <= static_cast<int32_t>(spray_rig_SECTIONS)) {
        spray_rig_Command again{};
        spray::daemon::to_dds(from, "rig", again);
        int32_t back = -1;
        std::memcpy(&back, &again.kind, sizeof back);
        if (back != wire_kind || again.sequence_no != s.sequence_no || again.sections_mask != s.sections_mask ||
            std::memcmp(&again.value, &s.value, sizeof s.value) != 0 ||
            spray::daemon::bounded_view(again.controller, sizeof again.controller) != view(from.controller))
          finding(kHarness, "to_dds(from_dds(sample)) differs");
      }
    } else {
      c.kind = static_cast<Kind>(wire_kind & 0xFF);  // uint8_t underlying type: every value is a Kind
      c.controller = name;
      check(*v, c);
    }
  }
  return 0;
}
