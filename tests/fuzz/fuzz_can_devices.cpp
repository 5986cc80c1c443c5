// Raw CAN frames -> every device codec's on_frame (drivers/include/spray/can/devices/*.hpp), the
// error-frame decoder and the signal codec on every signal of the shipped config/rig-a.dbc and
// rig-b.dbc, configured the way spray-rigd configures them (load_rig_config of the shipped
// config/rig-*.toml), plus two variants (re-based CANopen node ids, require_direction, error
// codes, library defaults). The devices keep state across the frames of one input.
//
// Input: byte 0 picks the variant, then 14-byte records:
//   [0] bits 0-3 DLC code (9..15 mean 8, as on the wire), bit 4 extended, bit 5 remote,
//       bit 6 error frame, bit 7 "transmit": the record drives an encoder instead (below)
//   [1..4] identifier, little endian (masked to 11 or 29 bits)
//   [5..12] data bytes
//   [13] milliseconds since the previous record
// Transmit records: id bits 0-1 choose valve command / section command / transducer PDO /
// speed PGN, the data is the value (a double, or a mask); the encoded frame goes to the decoder
// on the other side of the link, which must accept it and return the value.
//
// Contracts checked beyond "no crash, no sanitizer report" (each stated in the headers):
// accepted values are finite and within the configured/DBC ranges, masks within the valid
// sections, ages never negative, latest(now) only while fresh, a non-error frame leaves the bus
// state alone, and every encoder's frame decodes back to what was encoded.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "spray/can/can_error_frame.hpp"
#include "spray/can/dbc_parser.hpp"
#include "spray/can/devices/canopen.hpp"
#include "spray/can/devices/ground_speed.hpp"
#include "spray/can/devices/pressure_transducer.hpp"
#include "spray/can/devices/rig_status.hpp"
#include "spray/can/devices/section_valves.hpp"
#include "spray/can/devices/valve_node.hpp"
#include "spray/can/signal_codec.hpp"
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/rig_config.hpp"

namespace {

using namespace spray::can;
using spray::daemon::RigIoConfig;
using spray::fuzz::finding;
constexpr const char* kHarness = "fuzz_can_devices";
constexpr std::size_t kRecord = 14;

struct CodecSignal {
  std::string name;
  uint32_t id = 0;
  bool extended = false;
  SignalRef ref;
};

// One rig's devices as the daemon builds them, and the far side of each link (the emulators).
struct Rig {
  std::string name;
  std::shared_ptr<const DbcDatabase> db;  // the codecs keep no pointer into it; kept for messages
  RigIoConfig io;
  PressureTransducer pressure;
  GroundSpeed speed;
  ValveNode valve;
  SectionValves sections;
  std::optional<RigStatusCodec> status;
  ValveNodeEmulator valve_node;
  SectionValvesEmulator section_node;
  PressureTransducerEmulator transducer;
  GroundSpeedEmulator tractor;
  SignalRef valve_output, valve_command, pdo_signal;  // their DBC ranges and scaling
  std::vector<CodecSignal> signals;                   // every signal of the DBC
  BusState bus = BusState::Active;
  CanBusStats stats;
  uint64_t frames = 0;

  Rig(std::string n, std::shared_ptr<const DbcDatabase> d, const RigIoConfig& c)
      : name(std::move(n)), db(std::move(d)), io(c), pressure(*db, c.pressure), speed(*db, c.speed),
        valve(*db, c.valve), sections(*db, c.sections), valve_node(*db, c.valve),
        section_node(*db, c.sections), transducer(*db, c.pressure), tractor(*db, c.speed) {
    if (c.send_status) status.emplace(*db, c.status);
    const ValveNodeLayout l = ValveNodeLayout::resolve(*db, c.valve);
    valve_output = l.output;
    valve_command = l.command;
    pdo_signal = resolve_signal(*db, c.pressure.pdo_message, c.pressure.pressure_signal);
    for (const auto& m : db->messages) {
      if (m.dlc > 8) continue;
      for (const auto& s : m.signals) signals.push_back({m.name + "." + s.name, m.id, m.extended, resolve_signal(m, s.name)});
    }
  }
};

std::shared_ptr<const DbcDatabase> load_db(const std::string& path) {
  return std::make_shared<const DbcDatabase>(load_dbc_file(path));
}

// The shipped config, bound exactly as spray-rigd binds it.
std::pair<RigIoConfig, std::string> shipped(const std::string& file) {
  const auto doc = spray::daemon::ConfigDocument::load_file(spray::fuzz::source_dir() + "/config/" + file);
  const auto cfg = spray::daemon::load_rig_config(doc);
  return {cfg.io, cfg.dbc_path};
}

std::vector<Rig>& rigs() {
  static std::vector<Rig> r = [] {
    std::vector<Rig> v;
    try {
      const auto [a, a_dbc] = shipped("rig-a.toml");
      const auto [b, b_dbc] = shipped("rig-b.toml");
      const auto db_a = load_db(a_dbc);
      const auto db_b = load_db(b_dbc);
      v.emplace_back("rig-a", db_a, a);
      v.emplace_back("rig-b", db_b, b);
      // Rig B's INT32 transducer with error codes, every node re-based, stricter speed.
      RigIoConfig c = b;
      c.pressure.node_id = 0x11;
      c.pressure.error_raw_values = {0x7FFFFFFF, -0x7FFFFFFF - 1, -1, 0x7FFFFF00};
      c.pressure.unit = PressureUnit::KPa;
      c.pressure.min_valid_bar = -1.0;
      c.pressure.max_valid_bar = 0.4;  // 40 kPa, the DBC's top, in bar
      c.valve.node_id = 0x05;
      c.sections.node_id = 0x7F;
      c.sections.section_count = 5;
      c.speed.require_direction = true;
      c.speed.sources = {c.speed.sources.back(), c.speed.sources.front()};
      c.speed.sources[0].accept_any_source = true;
      c.speed.sources[1].source_address = 0x26;
      v.emplace_back("rig-b-rebased", db_b, c);
      // The libraries' defaults on Rig A's message set.
      v.emplace_back("rig-a-defaults", db_a, RigIoConfig{});
    } catch (const std::exception& e) {
      finding(kHarness, std::string("cannot build the devices from the shipped config: ") + e.what());
    }
    return v;
  }();
  return r;
}

bool is_result(DecodeResult r) { return static_cast<std::size_t>(r) < kDecodeResultCount; }

uint64_t total(const DecodeCounters& c) {
  uint64_t n = 0;
  for (std::size_t i = 0; i < kDecodeResultCount; ++i) n += c.get(static_cast<DecodeResult>(i));
  return n;
}

bool in_range(const SignalRef& s, double v) { return !s.has_range || (v >= s.minimum && v <= s.maximum); }

double clamp_to(const SignalRef& s, double v) {
  if (!s.has_range) return v;
  return v < s.minimum ? s.minimum : (v > s.maximum ? s.maximum : v);
}

void fail(const Rig& rig, const std::string& what) { finding(kHarness, rig.name + ": " + what); }

void check_state(Rig& rig, int64_t now) {
  // Speed: served only while fresh, ages never negative, is_stale the negation of latest.
  const auto s = rig.speed.latest(now);
  const int64_t age = rig.speed.age_ns(now);
  if (s.has_value() == rig.speed.is_stale(now)) fail(rig, "GroundSpeed::is_stale disagrees with latest");
  if (s) {
    if (age < 0 || age > ms_to_ns(rig.io.speed.stale_after_ms)) fail(rig, "served speed older than stale_after_ms");
    if (!std::isfinite(s->speed_mps) || std::fabs(s->speed_mps) > 64.255 + 1e-9)
      fail(rig, "speed outside the J1939 valid range: " + std::to_string(s->speed_mps));
    if (s->direction == TravelDirection::Reverse ? s->speed_mps > 0 : s->speed_mps < 0)
      fail(rig, "speed sign disagrees with the direction");
  } else if (age != kNeverNs) {
    fail(rig, "age_ns of a stale speed is not kNeverNs");
  }
  if (rig.pressure.age_ns(now) < 0 || rig.valve.age_ns(now) < 0 || rig.sections.age_ns(now) < 0 ||
      rig.valve.heartbeat_age_ns(now) < 0 || rig.section_node.command_age_ns(now) < 0)
    fail(rig, "negative age");
  // Sections: feedback and mismatch only on configured sections; a mismatch has a start time.
  const SectionBits valid = rig.sections.valid_mask();
  if (const auto fb = rig.sections.feedback(); fb && (*fb & ~valid) != 0) fail(rig, "feedback beyond the sections");
  if ((rig.sections.mismatch_mask() & ~valid) != 0) fail(rig, "mismatch beyond the sections");
  if (rig.sections.mismatch_since_ns().has_value() != (rig.sections.mismatch_mask() != 0))
    fail(rig, "mismatch_since_ns set without a mismatch, or missing with one");
  if (rig.sections.mismatch_duration_ns(now) < 0) fail(rig, "negative mismatch duration");
  if (rig.sections.commanded() & ~valid) fail(rig, "commanded mask beyond the sections");
}

void received(Rig& rig, const CanFrame& f) {
  ++rig.frames;
  // Error frames: the bus driver's decoder.
  CanBusStats before = rig.stats;
  const BusState next = apply_error_frame(f, rig.bus, rig.stats);
  if (!f.error && (next != rig.bus || before.error_frames != rig.stats.error_frames))
    fail(rig, "a data frame changed the bus state or error counters");
  if (f.error) {
    if (rig.stats.error_frames != before.error_frames + 1) fail(rig, "error frame not counted");
    if ((f.id & can_err::kBusOff) != 0 && next != BusState::BusOff) fail(rig, "bus-off class without BusOff");
    if (static_cast<uint8_t>(next) > static_cast<uint8_t>(BusState::Down)) fail(rig, "bus state out of range");
  }
  rig.bus = next;

  // Transducer.
  const DecodeResult p = rig.pressure.on_frame(f);
  if (!is_result(p)) fail(rig, "transducer result out of range");
  const bool pdo = rig.pressure.pdo_message().matches(f);
  const bool hb = rig.pressure.heartbeat().enabled() && rig.pressure.heartbeat().message().matches(f);
  if ((p == DecodeResult::NotMine) != (!pdo && !hb)) fail(rig, "transducer claimed a frame not its own, or not one of its own");
  if (p == DecodeResult::Accepted && pdo) {
    const auto s = rig.pressure.latest();
    if (!s || !std::isfinite(s->pressure_bar) || s->pressure_bar < rig.io.pressure.min_valid_bar ||
        s->pressure_bar > rig.io.pressure.max_valid_bar || s->timestamp_ns != f.timestamp_ns)
      fail(rig, "accepted pressure outside [min_valid_bar, max_valid_bar] or not finite");
  }

  // Ground speed: only extended data frames can be its own.
  const DecodeResult v = rig.speed.on_frame(f);
  if (!is_result(v)) fail(rig, "speed result out of range");
  if (v != DecodeResult::NotMine && (!f.extended || f.error || f.remote)) fail(rig, "speed decoder claimed a non-J1939 frame");
  if (v == DecodeResult::Accepted) {
    bool found = false;
    for (const auto& sc : rig.io.speed.sources) {
      const auto s = rig.speed.latest_from(sc.source);
      if (s && s->timestamp_ns == f.timestamp_ns) found = true;
      if (s && (!std::isfinite(s->speed_mps) || std::fabs(s->speed_mps) > 64.255 + 1e-9))
        fail(rig, "accepted speed beyond 64.255 m/s");
    }
    if (!found) fail(rig, "accepted speed frame stored nowhere");
  }

  // Valve node and section node (the daemon's side), their heartbeats.
  const DecodeResult vn = rig.valve.on_frame(f);
  if (!is_result(vn)) fail(rig, "valve result out of range");
  if (vn == DecodeResult::Accepted && !rig.valve.heartbeat().message().matches(f)) {
    const auto s = rig.valve.latest();
    if (!s || !std::isfinite(s->output) || !in_range(rig.valve_output, s->output) || s->timestamp_ns != f.timestamp_ns)
      fail(rig, "accepted valve status outside the DBC range");
  }
  const NmtState st = rig.valve.heartbeat().state();
  if (st != NmtState::BootUp && st != NmtState::Stopped && st != NmtState::Operational &&
      st != NmtState::PreOperational && st != NmtState::Unknown)
    fail(rig, "heartbeat state outside NmtState");
  const DecodeResult sn = rig.sections.on_frame(f);
  if (!is_result(sn)) fail(rig, "sections result out of range");

  // The far side of the links (the simulated nodes decode the daemon's commands).
  const DecodeResult ve = rig.valve_node.on_frame(f);
  if (ve == DecodeResult::Accepted) {
    const auto c = rig.valve_node.latest_command();
    if (!c || !std::isfinite(c->output) || !in_range(rig.valve_command, c->output)) fail(rig, "accepted valve command outside the DBC range");
  }
  const DecodeResult se = rig.section_node.on_frame(f);
  if (se == DecodeResult::Accepted && (*rig.section_node.latest_command() & ~rig.sections.valid_mask()) != 0)
    fail(rig, "accepted section command beyond the sections");

  // The daemon's own status broadcast, read back from a log.
  if (rig.status) {
    RigStatus out;
    const DecodeResult r = rig.status->decode(f, out);
    if (r == DecodeResult::Accepted) {
      // ControllerState has 4 bits; FaultBits 16, all of RigStatus::fault_bits.
      if (out.controller_state > 15) fail(rig, "status field beyond its bits");
      for (const double x : {out.set_point_bar, out.measured_bar, out.target_rate_lpha})
        if (!(std::isnan(x) || (std::isfinite(x) && x >= 0))) fail(rig, "status value neither NaN nor a finite value >= 0");
    } else if (r != DecodeResult::NotMine && r != DecodeResult::WrongDlc) {
      fail(rig, std::string("RigStatusCodec::decode returned ") + to_string(r));
    }
  }

  // Every signal of the DBC, whatever the id (the codec does not look at it).
  for (const auto& s : rig.signals) {
    const Decoded d = decode(s.ref, f);
    const bool short_frame = f.dlc < s.ref.field.bytes_needed || (s.ref.multiplexed && f.dlc < s.ref.mux_field.bytes_needed);
    if ((d.status == CodecStatus::ShortFrame) != short_frame) fail(rig, "decode ShortFrame wrong for " + s.name);
    if (d.status == CodecStatus::Ok && !std::isfinite(d.value)) fail(rig, "decode Ok but not finite: " + s.name);
    if (s.ref.field.length < 64 && (d.bits >> s.ref.field.length) != 0) fail(rig, "decoded bits beyond the field: " + s.name);
  }

  if (total(rig.pressure.counters()) != rig.frames || total(rig.speed.counters()) != rig.frames ||
      total(rig.valve.counters()) != rig.frames || total(rig.sections.counters()) != rig.frames)
    fail(rig, "a device did not count every frame exactly once");
}

void transmitted(Rig& rig, uint32_t id, const std::array<uint8_t, 8>& data, int64_t t) {
  double x = 0;
  std::memcpy(&x, data.data(), sizeof x);
  CanFrame f;
  switch (id & 3U) {
    case 0: {  // valve command -> valve node
      const bool enable = (id & 4U) != 0;
      if (rig.valve.encode_command(x, enable, f) == CodecStatus::ShortFrame) fail(rig, "valve command ShortFrame");
      f.timestamp_ns = t;
      if (rig.valve_node.on_frame(f) != DecodeResult::Accepted) fail(rig, "the valve node refused a command frame");
      const auto c = rig.valve_node.latest_command();
      const double want = std::isfinite(x) ? clamp_to(rig.valve_command, x) : 0.0;
      if (!c || std::fabs(c->output - want) > std::fabs(rig.valve_command.factor) / 2 + 1e-9 * std::fabs(want) + 1e-12 ||
          c->enable != (enable && std::isfinite(x)))
        fail(rig, "valve command " + std::to_string(x) + " arrived as " + (c ? std::to_string(c->output) : "nothing"));
      break;
    }
    case 1: {  // section command -> section node
      SectionBits mask = 0;
      std::memcpy(&mask, data.data(), sizeof mask);  // all 64 bits: the mask frame carries up to 64 sections
      const CodecStatus st = rig.sections.encode_command(mask, t, f);
      const SectionBits valid = rig.sections.valid_mask();
      if ((st == CodecStatus::Clamped) != ((mask & ~valid) != 0)) fail(rig, "section command Clamped wrong");
      f.timestamp_ns = t;
      if (rig.section_node.on_frame(f) != DecodeResult::Accepted || rig.section_node.latest_command() != (mask & valid))
        fail(rig, "section command did not arrive as sent");
      break;
    }
    case 2: {  // transducer PDO -> daemon
      const CodecStatus st = rig.transducer.encode_pdo(x, f);
      if (st != CodecStatus::Ok) break;  // clamped or NaN: not the value any more
      f.timestamp_ns = t;
      ++rig.frames;
      (void)rig.speed.on_frame(f);
      (void)rig.valve.on_frame(f);
      (void)rig.sections.on_frame(f);
      const DecodeResult r = rig.pressure.on_frame(f);
      const double unit = rig.io.pressure.unit == PressureUnit::FromDbc ? 1.0 : to_bar_factor(rig.io.pressure.unit);
      // Half a raw step for an integer field, float32's rounding for a REAL32 one.
      const double tol = (rig.pdo_signal.value_type == ValueType::Integer ? std::fabs(rig.pdo_signal.factor) * unit / 2 : 0.0) +
                         std::fabs(x) * 1.2e-7 + 1e-12;
      const double lo = rig.io.pressure.min_valid_bar, hi = rig.io.pressure.max_valid_bar;
      const auto& codes = rig.io.pressure.error_raw_values;
      const bool error_code = rig.pdo_signal.value_type == ValueType::Integer &&
                              std::find(codes.begin(), codes.end(),
                                        bits_to_integer(rig.pdo_signal, decode(rig.pdo_signal, f).bits)) != codes.end();
      if (error_code && r != DecodeResult::ErrorIndicator) fail(rig, "a configured error code was not flagged");
      if (!error_code && x > lo + tol && x < hi - tol) {
        const auto s = rig.pressure.latest();
        if (r != DecodeResult::Accepted || !s || std::fabs(s->pressure_bar - x) > tol)
          fail(rig, "transducer PDO of " + std::to_string(x) + " bar decoded as " + to_string(r) +
                        (s ? " " + std::to_string(s->pressure_bar) : ""));
      }
      break;
    }
    default: {  // tractor speed -> daemon
      const auto& srcs = rig.io.speed.sources;
      const SpeedSource which = srcs[(id >> 2) % srcs.size()].source;
      if (rig.tractor.encode(which, x, f) != CodecStatus::Ok) break;
      f.timestamp_ns = t;
      ++rig.frames;
      (void)rig.pressure.on_frame(f);
      (void)rig.valve.on_frame(f);
      (void)rig.sections.on_frame(f);
      const DecodeResult r = rig.speed.on_frame(f);
      const auto s = rig.speed.latest_from(which);
      if (r != DecodeResult::Accepted || !s || std::fabs(s->speed_mps - x) > 0.0005 + 1e-9)
        fail(rig, "speed " + std::to_string(x) + " m/s from " + to_string(which) + " decoded as " + to_string(r) +
                      (s ? " " + std::to_string(s->speed_mps) : ""));
      break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size < 1 || size > 1 + 4096 * kRecord) return 0;
  spray::fuzz::ByteReader in(data, size);
  auto& all = rigs();
  Rig rig = all[in.u8() % all.size()];  // a fresh copy: state lives for one input only
  int64_t t = 1'000'000'000;            // CLOCK_MONOTONIC-like, never wraps in one input
  while (in.remaining() >= kRecord) {
    const uint8_t flags = in.u8();
    const uint32_t id = in.u32();
    std::array<uint8_t, 8> payload{};
    in.bytes(payload.data(), payload.size());
    t += ms_to_ns(in.u8());
    if ((flags & 0x80U) != 0) {
      transmitted(rig, id, payload, t);
    } else {
      CanFrame f;
      f.extended = (flags & 0x10U) != 0;
      f.remote = (flags & 0x20U) != 0;
      f.error = (flags & 0x40U) != 0;
      f.id = f.extended || f.error ? id & 0x1FFFFFFFU : id & 0x7FFU;
      if (f.error) f.extended = false;  // SocketCAN error frames carry CAN_ERR_FLAG, not EFF
      f.dlc = static_cast<uint8_t>((flags & 0x0FU) > 8 ? 8 : (flags & 0x0FU));
      if (!f.remote) {
        for (std::size_t i = 0; i < f.dlc; ++i) f.data[i] = payload[i];  // bytes past the DLC read as 0
      }
      f.timestamp_ns = t;
      received(rig, f);
    }
    check_state(rig, t);
    check_state(rig, t + ms_to_ns(350));  // past every stale_after of the shipped configs
  }
  if (spray::fuzz::verbose()) {
    const auto line = [](const char* what, const DecodeCounters& c) {
      std::fprintf(stderr, "  %-10s", what);
      for (std::size_t i = 0; i < kDecodeResultCount; ++i)
        if (const auto n = c.get(static_cast<DecodeResult>(i)))
          std::fprintf(stderr, " %s=%llu", to_string(static_cast<DecodeResult>(i)), static_cast<unsigned long long>(n));
      std::fprintf(stderr, "\n");
    };
    std::fprintf(stderr, "  %s, %llu frames, bus state %u, %llu error frames\n", rig.name.c_str(),
                 static_cast<unsigned long long>(rig.frames), static_cast<unsigned>(rig.bus),
                 static_cast<unsigned long long>(rig.stats.error_frames));
    line("pressure", rig.pressure.counters());
    line("speed", rig.speed.counters());
    line("valve", rig.valve.counters());
    line("sections", rig.sections.counters());
    line("valve node", rig.valve_node.counters());
    line("sect. node", rig.section_node.counters());
  }
  return 0;
}
