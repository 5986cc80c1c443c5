#include "spray/rig_sim/rig_faults.hpp"

#include <fmt/format.h>

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "spray/can/signal_codec.hpp"

namespace spray::rigsim {
namespace {

constexpr std::array<std::string_view, static_cast<std::size_t>(RigFaultKind::Count)> kNames{
    "pressure_silent", "pressure_nan",       "pressure_range",  "pressure_dlc",
    "speed_silent",    "speed_not_available", "speed_error",    "speed_wrong_source",
    "valve_heartbeat_lost", "valve_stuck",   "section_mismatch"};

constexpr int kWrongSourceAddress = 0x42;
constexpr uint32_t kSectionMismatchMask = 0x7;  // section 4 reports closed

double parse_number(std::string_view s, std::string_view what, std::string_view text) {
  double v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || p != s.data() + s.size() || !std::isfinite(v) || v < 0)
    throw std::invalid_argument(
        fmt::format("--fault {}: {} '{}' is not a number of seconds >= 0", text, what, s));
  return v;
}

}  // namespace

std::string_view to_string(RigFaultKind k) noexcept {
  const auto i = static_cast<std::size_t>(k);
  return i < kNames.size() ? kNames[i] : "?";
}

RigFaultSpec parse_rig_fault(std::string_view text) {
  const auto at = text.find('@');
  if (at == std::string_view::npos)
    throw std::invalid_argument(fmt::format("--fault {}: expected KIND@AT or KIND@AT:FOR", text));
  const std::string_view name = text.substr(0, at);
  RigFaultSpec s;
  bool found = false;
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (kNames[i] == name) {
      s.kind = static_cast<RigFaultKind>(i);
      found = true;
    }
  }
  if (!found) {
    std::string known;
    for (auto n : kNames) known += fmt::format("{}{}", known.empty() ? "" : ", ", n);
    throw std::invalid_argument(
        fmt::format("--fault {}: unknown fault '{}' (known: {})", text, name, known));
  }
  const std::string_view times = text.substr(at + 1);
  const auto colon = times.find(':');
  s.at_s = parse_number(times.substr(0, colon), "time", text);
  if (colon != std::string_view::npos) s.for_s = parse_number(times.substr(colon + 1), "duration", text);
  return s;
}

FaultBus::FaultBus(can::CanBus& inner, const can::DbcDatabase& db) : inner_(inner) {
  // Names of the shipped DBC files (rig-a.dbc, rig-b.dbc): the HIL suite's message set.
  const can::MessageRef p = can::resolve_message(db, "PressureTransducerTPDO1");
  pressure_id_ = p.id;
  for (const char* n : {"WheelBasedSpeedDist", "GroundBasedSpeedDist", "MachineSelectedSpeed"}) {
    if (const can::DbcMessage* m = db.find_message(n)) speed_ids_.push_back(m->id & ~0xFFu);
  }
  pressure_signal_ = can::resolve_signal(db, "PressureTransducerTPDO1", "PressureValue");
}

can::SendResult FaultBus::send(const can::CanFrame& frame) {
  if (frame.error) return inner_.send(frame);
  can::CanFrame f = frame;
  if (!f.extended && f.id == pressure_id_) {
    if (pressure_range) {
      // 15 bar beyond the DBC's maximum, in the signal's own encoding (REAL32 or scaled int).
      const double phys = pressure_signal_.maximum + 15.0;
      const uint64_t bits =
          pressure_signal_.value_type == can::ValueType::Float32
              ? std::bit_cast<uint32_t>(static_cast<float>(phys))
              : static_cast<uint64_t>(std::llround((phys - pressure_signal_.offset) /
                                                   pressure_signal_.factor));
      can::insert_bits(pressure_signal_.field, bits, f.data);
    }
    if (pressure_dlc) f.dlc = 2;
  }
  if (speed_error && f.extended) {
    for (uint32_t id : speed_ids_) {
      if ((f.id & ~0xFFu) == id) {
        f.data[0] = 0x00;  // speed field (bytes 0-1, Intel) = 0xFE00: J1939 "error"
        f.data[1] = 0xFE;
      }
    }
  }
  return inner_.send(f);
}

std::size_t FaultBus::receive(std::span<can::CanFrame> out) { return inner_.receive(out); }

void RigFaultSchedule::apply(double t_s, sim::SimulatedRigFaults& nf, FaultBus& bus,
                             can::CanBus& marker_bus) noexcept {
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    const RigFaultSpec& s = specs_[i];
    const bool on = t_s >= s.at_s && (s.for_s < 0 || t_s < s.at_s + s.for_s);
    if (on == active_[i]) continue;
    active_[i] = on;
    ++transitions_;
    switch (s.kind) {
      case RigFaultKind::PressureSilent: nf.pressure_silent = on; break;
      case RigFaultKind::PressureNan: nf.pressure_nan = on; break;
      case RigFaultKind::PressureRange: bus.pressure_range = on; break;
      case RigFaultKind::PressureDlc: bus.pressure_dlc = on; break;
      case RigFaultKind::SpeedSilent: nf.speed_silent = on; break;
      case RigFaultKind::SpeedNotAvailable: nf.speed_not_available = on; break;
      case RigFaultKind::SpeedError: bus.speed_error = on; break;
      case RigFaultKind::SpeedWrongSource: nf.speed_source_address = on ? kWrongSourceAddress : -1; break;
      case RigFaultKind::ValveHeartbeatLost: nf.valve_heartbeat_silent = on; break;
      case RigFaultKind::ValveStuck: nf.valve_stuck = on; break;
      case RigFaultKind::SectionMismatch:
        nf.section_stuck_mask = on ? static_cast<int64_t>(kSectionMismatchMask) : -1;
        break;
      case RigFaultKind::Count: break;
    }
    pending_[i] = on ? 1 : 0;
  }
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    if (pending_[i] < 0) continue;
    can::CanFrame m{};
    m.id = kMarkerId;
    m.dlc = 2;
    m.data[0] = static_cast<uint8_t>(static_cast<uint8_t>(specs_[i].kind) + 1);
    m.data[1] = static_cast<uint8_t>(pending_[i]);
    if (marker_bus.send(m) == can::SendResult::Ok) pending_[i] = -1;
  }
}

}  // namespace spray::rigsim
